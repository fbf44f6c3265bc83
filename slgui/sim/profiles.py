"""Rig profiles of the twin: the thesis' macro (ch. 3-4) and micro (ch. 5-6) set-ups.

Every number is either a thesis value (table / section cited) or an assumption marked as
such (values the extracted text lost). ``describe()`` of a twin reports the derived
figures (fields of view, angles, baseline, depth of field).

Macro rig (thesis ch. 3, Tables 1, 2, 8; 3.2.3)
------------------------------------------------
* Projector: DLP LightCommander, 1024 x 768 DMD, 10.8 um pitch (5.2.1), 28 mm lens
  (Table 1 ``Fp``) at f/2.8 (``AFp``): ``fx = fy = 28 / 0.0108 = 2592.6 px``. Its image is
  projected off-axis: the thesis measured a 7 deg vertical offset angle (5.3.1) and a
  calibrated principal point near the bottom edge of the DMD (3.2.3), so
  ``cy = 383.5 + fy tan 7 deg = 701.8 px`` (``cx = 511.5``); no distortion by default
  (the thesis found the projector's non-linear distortion negligible, 3.2.3).
* Camera: Prosilica GE680 640 x 480, 7.4 um (Table 8), 16 mm lens (Table 1 ``Fc``) at
  f/4 (``AF``): ``fx = 2162.2 px``; small principal point offset and realistic
  Brown-Conrady distortion (k1 = -0.12, k2 = 0.15, p1 = 4e-4, p2 = -3e-4; assumed, the
  calibrated values were lost). Or Adimec Q-4A180 2048 x 2048, 5.5 um (Table 8, 14)
  with a 50 mm lens (assumed: 80 x 80 mm field at 356 mm, the GE680's vertical field).
* Placement: camera at the origin looking along +z; the part (where the optical axes
  meet, 4.1) at the stand-off ``Zp = 356 mm`` (Table 1). The projector's *image centre
  ray* passes through that point at 7 deg to the camera axis, in the horizontal plane
  (baseline along +x so vertical fringes, the thesis' default, triangulate), from
  327 mm away: the distance at which its 129 x 96 mm field of Table 2 is produced by a
  28 mm lens (129 / (1024 * 0.0108 / 28)). The projector centre is thus at
  ``(39.9, 0, 31.4) mm`` (baseline 50.8 mm); the lens axis is tilted 7 deg down from the
  image centre ray by the DLP offset. Working volume: the camera's 105 x 79 mm field
  over +-50 mm depth lies inside the projector's field (thesis: 9.5 x 7.5 x 10 cm).
* Depth of field (thin lens, circle of confusion = 1 pixel): camera 29.3 mm (Table 2:
  30.3 mm), projector 8.3 mm (Table 2: 19.9 mm, presumably a larger CoC).
* Sensor: GE680 (KAI-0340 CCD), 8-bit; full well 20 ke- and read noise 12 e- are
  assumed typical for that interline CCD (Table 13 values lost). Adimec: 10-bit ADC,
  13.5 ke- full well, 13 e- read noise (Table 14).

Micro rig (thesis ch. 5-6, Tables 12, 14, 15, 18; eqs 27, 32, 33, 36-37)
-----------------------------------------------------------------------------
* Camera: Adimec Q-4A180 2048 x 2048, 5.5 um, 10-bit (Table 14) behind 20.5x microscope
  optics (eq. 33) with NA 0.42 (5.2.3): 0.268 um per pixel, 0.55 x 0.55 mm field. The
  equivalent pinhole sits at the 20 mm working distance (Table 15; eq. 36
  ``t_z = f_m + d``): ``fx = 20.5 * 20 / 0.0055 = 74545 px``; radial k1 only
  (eqs 41-42, assumed value giving ~0.5 px at the corners). Microscope parameters
  (eq. 37 ``M = (d_tube + f_m) / (f_m + d)`` with f_m = 10 mm, d = 10 mm,
  d_tube = 400 mm) are stored in ``rig.extra["microscope"]``.
* Projector: the same DMD de-magnified 16.6x (eq. 27): 0.65 um per pixel, 0.67 x 0.50 mm;
  36 mm working distance (Table 12): ``fx = 16.6 * 36 / 0.0108 = 55333 px``; NA 0.23 from
  the 1.2 um resolving power of Table 12 through eq. 32 (lambda / (2 * 1.2 um)); the
  tilt-shift lens removed the DLP offset (5.3.1), so the principal point is central.
* Placement: camera looking down +z at the stage plane z = 20 mm; projector at 30 deg
  to it (assumed; the angle was lost) in the x-z plane, aimed at the field centre.
  Its focal plane is Scheimpflug-corrected onto the stage plane (5.3.1, Fig 73), the
  camera's is perpendicular to its axis; either can be tilted.
* Depth of field: lambda / NA^2 + e / NA = 3.1 + 0.6 = 3.8 um (Table 15: 3-10 um).
* Stage: motorised linear z stage, axis 0.23 deg off the camera axis (assumed, "slightly
  non-ideal"); focus drives move each focal plane along its device axis.
"""
from __future__ import annotations

import math

import numpy as np

from ..core.lens import Lens
from ..core.rig import Rig

__all__ = ["MACRO", "MICRO", "macro_rig", "micro_rig", "scale_lens", "look_rotation",
           "parse_size"]

MACRO = dict(
    standoff=356.0,                 # Table 1 Zp
    proj_size=(1024, 768), proj_pitch=0.0108, proj_f=28.0, proj_fnum=2.8,
    proj_offset_deg=7.0,            # 5.3.1 vertical offset angle
    proj_distance=327.0,            # Table 2 projector FOV 129 mm with a 28 mm lens
    triangulation_deg=7.0,
    cameras={
        "640x480": dict(size=(640, 480), pitch=0.0074, f=16.0, fnum=4.0, cpp=(2.3, -1.8),
                        dist=(-0.12, 0.15, 4e-4, -3e-4, 0.0),
                        sensor=dict(bit_depth=8, full_well_e=20000.0, read_noise_e=12.0)),
        "2048x2048": dict(size=(2048, 2048), pitch=0.0055, f=50.0, fnum=4.0, cpp=(6.0, -4.5),
                          dist=(-0.05, 0.08, 2e-4, -1e-4, 0.0),
                          sensor=dict(bit_depth=10, full_well_e=13500.0, read_noise_e=13.0)),
    },
    stage_axis=(0.002, -0.0015, 1.0),
)

MICRO = dict(
    cam_size=(2048, 2048), cam_pitch=0.0055, cam_mag=20.5, cam_na=0.42, cam_wd=20.0,
    cam_cpp=(3.2, -2.4), cam_k1=-0.9,
    proj_size=(1024, 768), proj_pitch=0.0108, proj_mag=16.6, proj_na=0.23, proj_wd=36.0,
    triangulation_deg=30.0,
    f_m=10.0,
    sensor=dict(bit_depth=10, full_well_e=13500.0, read_noise_e=13.0),
    stage_axis=(0.0035, -0.002, 1.0),
)


def parse_size(size, what: str = "camera") -> tuple[int, int]:
    """``"640x480"`` or ``(640, 480)`` -> ``(640, 480)``."""
    if isinstance(size, str):
        parts = size.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"{what} size must look like 640x480, got {size!r}")
        w, h = int(parts[0]), int(parts[1])
    else:
        try:
            w, h = (int(v) for v in size)
        except (TypeError, ValueError):
            raise ValueError(f"{what} size must be (width, height), got {size!r}") from None
    if w < 8 or h < 8 or w > 16384 or h > 16384:
        raise ValueError(f"{what} size {w}x{h} out of range (8..16384)")
    return w, h


def scale_lens(lens: Lens, width: int, height: int) -> Lens:
    """Same field of view at another resolution: K scaled about the pixel-centre grid."""
    sx, sy = width / lens.width, height / lens.height
    K = lens.K.copy()
    K[0, 0] *= sx
    K[0, 1] *= sx
    K[1, 1] *= sy
    K[0, 2] = (K[0, 2] + 0.5) * sx - 0.5
    K[1, 2] = (K[1, 2] + 0.5) * sy - 0.5
    return Lens(width, height, K, lens.dist)


def look_rotation(forward: np.ndarray, right_hint=(1.0, 0.0, 0.0)) -> np.ndarray:
    """Rows = device axes (x, y, z) in camera coordinates, z = ``forward``, x near the hint."""
    z = np.asarray(forward, float)
    z = z / np.linalg.norm(z)
    x = np.asarray(right_hint, float)
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z])


def _lens(size, f_px, cpp, dist=None, center_offset=(0.0, 0.0)):
    w, h = size
    cx = (w - 1) / 2 + cpp[0] + center_offset[0]
    cy = (h - 1) / 2 + cpp[1] + center_offset[1]
    K = np.array([[f_px, 0, cx], [0, f_px, cy], [0, 0, 1.0]])
    return Lens(w, h, K, dist)


def macro_rig(camera="640x480", projector=None, proj_dist=None):
    """(Rig, info) of the macro twin. ``camera``: ``"640x480"``, ``"2048x2048"`` or any
    ``(w, h)`` (the GE680's field scaled); ``projector``: ``(w, h)`` scales the DMD;
    ``proj_dist``: optional projector distortion (k1, k2, p1, p2, k3)."""
    key = camera if isinstance(camera, str) and camera in MACRO["cameras"] else None
    cam_size = parse_size(camera)
    if key is None:
        # any other size: the GE680 optics scaled to it (or the Adimec for square sizes)
        key = "2048x2048" if cam_size[0] == cam_size[1] else "640x480"
    c = MACRO["cameras"][key]
    f_px = c["f"] / c["pitch"]
    cam = _lens(c["size"], f_px, c["cpp"], c["dist"])
    if cam_size != c["size"]:
        cam = scale_lens(cam, *cam_size)
    pw, ph = MACRO["proj_size"]
    fp = MACRO["proj_f"] / MACRO["proj_pitch"]
    off = math.radians(MACRO["proj_offset_deg"])
    proj = _lens((pw, ph), fp, (0.0, 0.0), proj_dist, center_offset=(0.0, fp * math.tan(off)))
    if projector is not None:
        proj = scale_lens(proj, *parse_size(projector, "projector"))
    # placement
    A = np.array([0.0, 0.0, MACRO["standoff"]])
    th = math.radians(MACRO["triangulation_deg"])
    central = np.array([-math.sin(th), 0.0, math.cos(th)])
    Cp = A - MACRO["proj_distance"] * central
    F0 = look_rotation(central)                       # rows x0, y0, z0 (z0 = central ray)
    x0, y0, z0 = F0
    # lens axis tilted down by the offset so the image centre ray (7 deg "up") hits A
    zp = math.cos(off) * z0 + math.sin(off) * y0
    yp = -math.sin(off) * z0 + math.cos(off) * y0
    R = np.stack([x0, yp, zp])
    T = -R @ Cp
    rig = Rig(cam, proj, R, T, extra={"twin": {"profile": "macro", "camera": key}})
    info = dict(profile="macro", camera_model="Prosilica GE680" if key == "640x480" else "Adimec Q-4A180",
                camera_f_mm=c["f"], camera_fnum=c["fnum"], camera_pitch_mm=c["pitch"] * c["size"][0] / cam_size[0],
                projector_f_mm=MACRO["proj_f"], projector_fnum=MACRO["proj_fnum"],
                aim_point=A, standoff=MACRO["standoff"], sensor=dict(c["sensor"]),
                stage_axis=MACRO["stage_axis"], camera_key=key)
    return rig, info


def micro_rig(camera=None, projector=None, proj_dist=None):
    """(Rig, info) of the micro twin; ``camera``/``projector`` sizes scale the optics;
    ``proj_dist`` optional projector distortion (k1, k2, p1, p2, k3)."""
    m = MICRO
    fc = m["cam_mag"] * m["cam_wd"] / m["cam_pitch"]
    cam = _lens(m["cam_size"], fc, m["cam_cpp"], (m["cam_k1"], 0, 0, 0, 0))
    if camera is not None:
        cam = scale_lens(cam, *parse_size(camera))
    fp = m["proj_mag"] * m["proj_wd"] / m["proj_pitch"]
    proj = _lens(m["proj_size"], fp, (0.0, 0.0), proj_dist)
    if projector is not None:
        proj = scale_lens(proj, *parse_size(projector, "projector"))
    A = np.array([0.0, 0.0, m["cam_wd"]])
    th = math.radians(m["triangulation_deg"])
    central = np.array([-math.sin(th), 0.0, math.cos(th)])
    Cp = A - m["proj_wd"] * central
    R = look_rotation(central)
    T = -R @ Cp
    f_m = m["f_m"]

    def micro_params(mag, wd, pitch):
        d = wd - f_m                       # eq. 36: t_z = f_m + d
        d_tube = mag * (f_m + d) - f_m     # eq. 37: M = (d_tube + f_m) / (f_m + d)
        return {"f_m": f_m, "d": d, "d_tube": d_tube, "M": mag, "pixel_mm": pitch}

    extra = {"twin": {"profile": "micro"},
             "microscope": {"camera": dict(micro_params(m["cam_mag"], m["cam_wd"], m["cam_pitch"]),
                                           NA=m["cam_na"]),
                            "projector": dict(micro_params(m["proj_mag"], m["proj_wd"], m["proj_pitch"]),
                                              NA=m["proj_na"])}}
    rig = Rig(cam, proj, R, T, extra=extra)
    info = dict(profile="micro", aim_point=A, standoff=m["cam_wd"], sensor=dict(m["sensor"]),
                stage_axis=m["stage_axis"], camera_na=m["cam_na"], projector_na=m["proj_na"])
    return rig, info
