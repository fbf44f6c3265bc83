"""Digital-twin glue for the evaluation, compensation and acceptance commands.

The experiments in ``slgui.core.evaluate`` / ``slgui.core.compensate`` take measurement
callables; this module builds them on the twin: a :class:`TwinScanner` (twin + pattern
set + the rig used for reconstruction, optionally HDR) and per-experiment ``measure``
functions returning the measured data together with the twin's exact ground truth.
(``slgui.core`` may not import ``slgui.sim``; the command layer composes them.)
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..core.compensate import attach_compensation
from ..core.evaluate.circles import detect_circle_grid, match_to_truth, surface_points_at
from ..core.hdr import decode_hdr, merge_exposures
from ..core.patterns import make_preset
from ..core.pipeline import ReconstructOptions, ScanResult, measure, reconstruct
from ..core.rig import Rig

__all__ = ["make_twin", "perturbed_rig", "rolled_projector", "TwinScanner", "grid_centres_3d",
           "DEFAULT_CAMERA"]

DEFAULT_CAMERA = {"macro": "640x480", "micro": (512, 512)}


def _size(s):
    if s is None or isinstance(s, tuple):
        return s
    if isinstance(s, str) and "x" in s:
        w, h = s.lower().split("x")
        return (int(w), int(h))
    raise ValueError(f"camera size must be WxH, got {s!r}")


def make_twin(profile: str = "macro", camera=None, seed: int = 0, **overrides):
    from ..sim import TwinRig

    if profile not in ("macro", "micro"):
        raise ValueError(f"twin profile must be 'macro' or 'micro', got {profile!r}")
    cam = camera or DEFAULT_CAMERA[profile]
    if profile == "macro":
        return TwinRig.macro(camera=cam if isinstance(cam, str) else cam, seed=seed, **overrides)
    return TwinRig.micro(camera=_size(cam), seed=seed, **overrides)


def perturbed_rig(rig: Rig, scale: float = 1.0) -> Rig:
    """A plausibly mis-calibrated copy of ``rig`` (what a real calibration leaves behind):
    camera focal length +0.3 %, principal point (+1.5, -1) px, k1 +0.02, projector focal
    length -0.2 %, principal point +2 px, baseline +0.3 %, 0.05 deg of rotation. Gives the
    overall XYZ compensation (thesis 4.5) systematic errors to remove."""
    s = float(scale)
    cam, proj = rig.camera, rig.projector
    K = cam.K.copy()
    K[0, 0] *= 1 + 0.003 * s
    K[1, 1] *= 1 + 0.003 * s
    K[0, 2] += 1.5 * s * cam.width / 640
    K[1, 2] -= 1.0 * s * cam.width / 640
    d = cam.dist.copy()
    d[0] += 0.02 * s
    Kp = proj.K.copy()
    Kp[0, 0] *= 1 - 0.002 * s
    Kp[1, 1] *= 1 - 0.002 * s
    Kp[0, 2] += 2.0 * s
    a = np.radians(0.05 * s)
    dR = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    return rig.with_(camera=cam.with_(K=K, dist=d), projector=proj.with_(K=Kp),
                     R=dR @ rig.R, T=rig.T * (1 + 0.003 * s))


def rolled_projector(twin, roll_deg: float):
    """The twin with its projector rolled by ``roll_deg`` about its own optical axis.

    The thesis rig's epipolar lines ran 9 degrees off the projector rows (optimal fringe
    angle 81 degrees from the horizontal, 4.3.2); the default twin's run along them
    exactly. Rolling the projector (``X_p' = Rz X_p``) tilts them by the roll angle.
    """
    a = np.radians(float(roll_deg))
    Rz = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    return twin.with_(rig=twin.rig.with_(R=Rz @ twin.rig.R, T=Rz @ twin.rig.T))


@dataclass
class TwinScanner:
    """Scan scenes on the twin and reconstruct them with ``rig`` (default: the true rig)."""

    twin: object
    preset: str = "multifreq"
    preset_kw: dict = field(default_factory=dict)
    rig: Rig | None = None
    exposure: float = 1.0
    hdr_exposures: Sequence[float] | None = None
    hdr_mode: str = "select"
    options: ReconstructOptions | None = None

    def __post_init__(self):
        w, h = self.twin.rig.projector.width, self.twin.rig.projector.height
        self.ps = make_preset(self.preset, w, h, **self.preset_kw)
        if self.rig is None:
            self.rig = self.twin.rig
        if self.options is None:
            # the micro twin's 10-bit frames come in uint16 containers
            from ..core.decode import DecodeOptions

            self.options = ReconstructOptions(decode=DecodeOptions(
                sensor_bits=int(self.twin.sensor.bit_depth)))

    def with_compensation(self, phase_lut=None, xyz=None) -> "TwinScanner":
        kw = {}
        if phase_lut is not None:
            kw["phase_lut"] = phase_lut
        if xyz is not None:
            kw["xyz"] = xyz
        return TwinScanner(self.twin, self.preset, dict(self.preset_kw),
                           attach_compensation(self.rig, **kw), self.exposure,
                           self.hdr_exposures, self.hdr_mode, self.options)

    def frames(self, view, exposure=None):
        return self.twin.capture_set(view, self.ps, exposure=self.exposure if exposure is None
                                     else exposure)

    def scan(self, scene, stage_z: float = 0.0) -> tuple[ScanResult, object]:
        view = self.twin.view(scene, stage_z=stage_z)
        if self.hdr_exposures:
            caps = [self.frames(view, t) for t in self.hdr_exposures]
            m = merge_exposures(caps, self.hdr_exposures, mode=self.hdr_mode,
                                sensor_max=float(self.twin.sensor.max_dn),
                                black_level=float(self.twin.sensor.black_dn))
            base = self.options.decode if self.options else None
            corr, pm = measure(self.rig, decode_hdr(self.ps, m, base), self.options)
            return ScanResult(pm.points, pm.valid, corr, corr.mean), view
        res = reconstruct(self.rig, self.ps, self.frames(view), self.options)
        return res, view


def grid_centres_3d(scanner: TwinScanner, scene, stage_z: float, cols: int, rows: int
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Measured 3D circle centres, their true positions and pixel centres at a stage offset."""
    res, view = scanner.scan(scene, stage_z)
    truth = np.asarray(view.scene.truth("features"), float)
    px = detect_circle_grid(res.texture, cols, rows)
    sp = float(np.median(np.linalg.norm(np.diff(px.reshape(rows, cols, 2), axis=1), axis=-1)))
    tpx = scanner.twin.rig.camera.project(truth)
    idx = match_to_truth(px, tpx, 0.3 * sp)
    if np.any(idx < 0):
        raise ValueError(f"circle grid at {stage_z:+.1f} mm: {int((idx < 0).sum())} circles "
                         "could not be matched to the target")
    px = px[idx]
    meas = surface_points_at(scanner.rig, res.points, res.valid, px, radius_px=0.75 * sp)
    return meas, truth, px
