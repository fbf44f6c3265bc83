"""Triangulation configuration of a macro rig: layout, working distances, DOF, FOV.

Thesis section 3.1.3 (eqs. 8-16): the optical axes of camera and projector meet on the
part at height ``Zp``; from the layout inputs (camera-projector width ``W``, height ``H``,
length ``L``, camera horizontal tilt ``alpha``, projector vertical tilt ``beta``) follow
the camera projection ``M`` (eq. 8), projector projection ``P`` (eq. 9), projector
horizontal tilt ``tau`` (eq. 10), camera vertical tilt ``gamma`` (eq. 11) and the working
distances ``Wdp`` (eq. 12) and ``Wdc`` (eq. 13). Each component's depth of field comes
from the thin-lens near/far limits (eqs. 14-15) and its field of view from eq. 16.

Units: millimetres and degrees at the interface. All functions raise ``ValueError`` on
inputs that make the geometry impossible (a tilt that never reaches the part, an
aperture or pixel size that is not positive, a working distance beyond the hyperfocal
distance where the far limit is infinite).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

__all__ = ["Optics", "LayoutInputs", "ComponentDesign", "Configuration", "depth_of_field",
           "field_of_view", "configure", "THESIS_TABLE1", "THESIS_TABLE1_PROVENANCE",
           "THESIS_TABLE2"]


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


@dataclass(frozen=True)
class Optics:
    """One component (camera or projector): lens and sensor/DMD."""

    focal_mm: float            # f
    aperture: float            # AF, the f-number
    pixel_mm: float            # CoC, the pixel pitch used as circle of confusion
    pixels_h: int
    pixels_v: int

    def __post_init__(self):
        _positive("focal length", self.focal_mm)
        _positive("aperture (f-number)", self.aperture)
        _positive("pixel size", self.pixel_mm)
        if int(self.pixels_h) <= 0 or int(self.pixels_v) <= 0:
            raise ValueError(f"resolution must be positive, got {self.pixels_h}x{self.pixels_v}")


@dataclass(frozen=True)
class LayoutInputs:
    """Thesis Table 1: the layout and component inputs of the configuration."""

    zp_mm: float               # system Z distance to the part
    width_mm: float            # W, camera-projector width
    height_mm: float           # H, camera-projector height
    length_mm: float           # L, camera-projector length
    alpha_deg: float           # camera horizontal tilt
    beta_deg: float            # projector vertical tilt
    camera: Optics
    projector: Optics


@dataclass(frozen=True)
class ComponentDesign:
    """Outputs for one component."""

    working_distance_mm: float
    near_limit_mm: float       # DN, eq. 14
    far_limit_mm: float        # DF, eq. 15
    dof_mm: float              # DF - DN (near plus far depth of field)
    fov_h_mm: float            # eq. 16 with the horizontal resolution
    fov_v_mm: float            # eq. 16 with the vertical resolution


@dataclass(frozen=True)
class Configuration:
    """Thesis Table 2 and the intermediate layout quantities."""

    M_mm: float                # eq. 8
    P_mm: float                # eq. 9
    tau_deg: float             # eq. 10
    gamma_deg: float           # eq. 11
    camera: ComponentDesign    # Wdc eq. 13
    projector: ComponentDesign  # Wdp eq. 12
    volume_mm: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))

    def to_dict(self) -> dict:
        return asdict(self)


def depth_of_field(wd_mm: float, focal_mm: float, aperture: float, coc_mm: float
                   ) -> tuple[float, float, float]:
    """Near limit DN (eq. 14), far limit DF (eq. 15) and DOF = DF - DN, in mm.

    With the hyperfocal term ``h = f^2 / (AF * CoC)``:
    ``DN = Wd h / ((h + f) + Wd - 2f)`` and ``DF = |Wd h / ((h + f) - Wd)|``.
    """
    wd = _positive("working distance", wd_mm)
    f = _positive("focal length", focal_mm)
    n = _positive("aperture (f-number)", aperture)
    c = _positive("circle of confusion", coc_mm)
    h = f * f / (n * c)
    if wd >= h + f:
        raise ValueError(f"working distance {wd:g} mm is at or beyond the hyperfocal distance "
                         f"{h + f:g} mm: the far limit is infinite")
    if wd <= f:
        raise ValueError(f"working distance {wd:g} mm must exceed the focal length {f:g} mm")
    dn = wd * h / ((h + f) + wd - 2 * f)
    df = abs(wd * h / ((h + f) - wd))
    return dn, df, df - dn


def field_of_view(wd_mm: float, pixels: int, pixel_mm: float, focal_mm: float) -> float:
    """Eq. 16: ``FOV = Wd * pixels * CoC / f`` (mm) along one sensor axis."""
    return _positive("working distance", wd_mm) * int(pixels) * _positive(
        "pixel size", pixel_mm) / _positive("focal length", focal_mm)


def _component(wd: float, o: Optics) -> ComponentDesign:
    dn, df, dof = depth_of_field(wd, o.focal_mm, o.aperture, o.pixel_mm)
    return ComponentDesign(
        working_distance_mm=wd, near_limit_mm=dn, far_limit_mm=df, dof_mm=dof,
        fov_h_mm=field_of_view(wd, o.pixels_h, o.pixel_mm, o.focal_mm),
        fov_v_mm=field_of_view(wd, o.pixels_v, o.pixel_mm, o.focal_mm))


def configure(inp: LayoutInputs) -> Configuration:
    """Evaluate eqs. 8-16 for a layout; returns the Table 2 outputs and the layout.

    ``volume_mm`` is the overlap of the two components' coverage: the smaller FOV along
    each axis and the smaller DOF in depth (the thesis obtained its measurement volume
    from a CAD model of the two view frusta, which this first-order figure bounds).
    """
    zp = _positive("Zp (distance to part)", inp.zp_mm)
    a = math.radians(inp.alpha_deg)
    b = math.radians(inp.beta_deg)
    if not 0 < inp.alpha_deg < 180:
        raise ValueError(f"camera tilt alpha must lie in (0, 180) degrees, got {inp.alpha_deg}")
    if not -90 < inp.beta_deg < 90:
        raise ValueError(f"projector tilt beta must lie in (-90, 90) degrees, got {inp.beta_deg}")
    M = zp / math.sin(a)                                                    # eq. 8
    D = math.hypot(inp.width_mm, inp.length_mm)
    theta = math.atan2(inp.length_mm, inp.width_mm) if D > 0 else 0.0
    P2 = M * M + D * D - 2 * M * D * math.cos(a - theta)                   # eq. 9
    if P2 <= 0 or D <= 0:
        raise ValueError("camera and projector coincide: width W and length L give no "
                         "separation between the nodal points")
    P = math.sqrt(P2)
    c_tau = (D * D + P * P - M * M) / (2 * D * P)                           # eq. 10
    tau = math.degrees(math.acos(max(-1.0, min(1.0, c_tau))))
    gamma = math.atan((math.tan(b) * P - inp.height_mm) / M)                # eq. 11
    wdp = P / math.cos(b)                                                   # eq. 12
    wdc = M / math.cos(gamma)                                               # eq. 13
    cam = _component(wdc, inp.camera)
    proj = _component(wdp, inp.projector)
    vol = (min(cam.fov_h_mm, proj.fov_h_mm), min(cam.fov_v_mm, proj.fov_v_mm),
           min(cam.dof_mm, proj.dof_mm))
    return Configuration(M_mm=M, P_mm=P, tau_deg=tau, gamma_deg=math.degrees(gamma),
                         camera=cam, projector=proj, volume_mm=vol)


# Thesis Table 1. The extracted text keeps Zp, both apertures, both focal lengths and the
# camera resolution; the pixel sizes (7.4 um, 10.8 um) are given in section 3.2.3. The
# layout values W, H, L, alpha, beta and the projector resolution were lost with the
# table; the values below are reconstructed so that eqs. 8-16 reproduce the Table 2
# outputs the text does keep (working distances 370 mm and 522 mm). Note that the
# projector FOV and DOF of Table 2 only follow from eq. 16 with a 640 x 480 projector
# resolution (the DLP's native 1024 x 768 gives 206 x 155 mm at the same DOF).
THESIS_TABLE1 = LayoutInputs(
    zp_mm=356.0, width_mm=200.0, height_mm=45.0, length_mm=-154.5,
    alpha_deg=74.3, beta_deg=5.0,
    camera=Optics(focal_mm=16.0, aperture=4.0, pixel_mm=0.0074, pixels_h=640, pixels_v=480),
    projector=Optics(focal_mm=28.0, aperture=2.8, pixel_mm=0.0108, pixels_h=640, pixels_v=480),
)
THESIS_TABLE1_PROVENANCE = {
    "zp_mm": "thesis", "camera.focal_mm": "thesis", "projector.focal_mm": "thesis",
    "camera.aperture": "thesis", "projector.aperture": "thesis",
    "camera.pixels": "thesis", "camera.pixel_mm": "thesis (sec. 3.2.3)",
    "projector.pixel_mm": "thesis (sec. 3.2.3)", "projector.pixels": "reconstructed",
    "width_mm": "reconstructed", "height_mm": "reconstructed", "length_mm": "reconstructed",
    "alpha_deg": "reconstructed", "beta_deg": "reconstructed",
}
# Thesis Table 2 outputs that survive in the text (mm).
THESIS_TABLE2 = {"camera_fov": (109.0, 82.0), "projector_fov": (129.0, 96.0),
                 "camera_dof": 30.3, "projector_dof": 19.9}
