"""Single-device calibration (camera, or projector as an inverse camera), via OpenCV.

Zhang's flexible plane-based method (closed form then non-linear refinement, as in the
calibration toolbox the thesis used, section 3.2.3) through ``cv2.calibrateCameraExtended``
with the flags of a :class:`LensModel`. Reports RMS and per-view errors, standard
deviations of the intrinsics, and flags views whose error stands out (outliers).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from ..lens import Lens
from .closed_form import max_tilt_difference_deg, plane_homographies, zhang_intrinsics
from .model import LensModel

__all__ = ["DeviceCalibration", "calibrate_device", "flag_outlier_views",
           "DEGENERATE_TILT_DEG", "MIN_VIEWS"]

MIN_VIEWS = 3
DEGENERATE_TILT_DEG = 3.0
_CRIT = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)


@dataclass(frozen=True, eq=False)
class DeviceCalibration:
    lens: Lens
    model: LensModel
    rms: float                      # sqrt(mean squared point error), pixels (OpenCV's RMS)
    per_view_rms: np.ndarray        # (n_views,)
    rvecs: np.ndarray               # (n_views, 3) board -> device rotation vectors
    tvecs: np.ndarray               # (n_views, 3) mm
    std: dict = field(default_factory=dict)     # parameter name -> standard deviation
    outliers: np.ndarray = None     # (n_views,) bool
    tilt_range_deg: float = 0.0

    def to_dict(self) -> dict:
        return {"rms_px": self.rms, "per_view_rms_px": [float(e) for e in self.per_view_rms],
                "outlier_views": [int(i) for i in np.flatnonzero(self.outliers)],
                "std": {k: float(v) for k, v in self.std.items()},
                "model": self.model.to_dict(), "tilt_range_deg": self.tilt_range_deg}


def flag_outlier_views(errors: np.ndarray, factor: float = 2.5, nsigma: float = 4.0,
                       floor_px: float = 0.05) -> np.ndarray:
    """Views whose error exceeds both ``factor`` x median and median + ``nsigma`` robust sigma.

    The robust sigma is 1.4826 x the median absolute deviation; ``floor_px`` keeps
    near-perfect synthetic data from flagging noise-level differences.
    """
    e = np.asarray(errors, dtype=np.float64)
    if e.size < 3:
        return np.zeros(e.shape, bool)
    med = float(np.median(e))
    sigma = 1.4826 * float(np.median(np.abs(e - med)))
    thr = max(factor * med, med + nsigma * sigma, med + floor_px)
    return e > thr


def _std_dict(model: LensModel, std_intr: np.ndarray) -> dict:
    s = np.asarray(std_intr, dtype=np.float64).ravel()
    names = {"fx": 0, "fy": 1, "cx": 2, "cy": 3, "k1": 4, "k2": 5, "p1": 6, "p2": 7, "k3": 8}
    free = set(model.names())
    out = {k: float(s[i]) for k, i in names.items() if k in free and i < s.size}
    if model.fix_aspect and s.size > 1:
        out["f"] = float(max(s[0], s[1]))
    return out


def calibrate_device(object_points: list[np.ndarray], image_points: list[np.ndarray],
                     image_size: tuple[int, int], model: LensModel = LensModel(),
                     what: str = "camera", initial: Lens | None = None) -> DeviceCalibration:
    """Calibrate one device from planar views (eqs 38-44 model, Zhang's method).

    ``object_points[i]`` ``(n_i, 3)`` board points (Z = 0) seen at ``image_points[i]``
    ``(n_i, 2)`` pixels in an image of ``image_size = (width, height)``.
    """
    n = len(object_points)
    if n != len(image_points):
        raise ValueError(f"{what}: {n} object-point sets but {len(image_points)} image-point sets")
    if n < MIN_VIEWS:
        raise ValueError(f"{what}: {n} usable views; at least {MIN_VIEWS} board poses are needed")
    obj = [np.ascontiguousarray(o, dtype=np.float32).reshape(-1, 3) for o in object_points]
    img = [np.ascontiguousarray(p, dtype=np.float32).reshape(-1, 2) for p in image_points]
    for i, (o, p) in enumerate(zip(obj, img)):
        if len(o) != len(p):
            raise ValueError(f"{what}: view {i} has {len(o)} board points but {len(p)} image points")
        if len(o) < 6:
            raise ValueError(f"{what}: view {i} has only {len(o)} points (need >= 6)")
    w, h = int(image_size[0]), int(image_size[1])
    Hs = plane_homographies(obj, img)
    tilt = max_tilt_difference_deg(Hs, (w, h))
    if tilt < DEGENERATE_TILT_DEG:
        raise ValueError(f"{what}: degenerate pose set: all {n} boards are parallel (largest "
                         f"tilt difference {tilt:.1f} deg < {DEGENERATE_TILT_DEG:g}); tilt the "
                         "board differently between poses")
    flags = model.cv_flags()
    starts: list[tuple[np.ndarray | None, int]] = [(None, 0)]
    if initial is not None:
        starts.insert(0, (initial.K.copy(), cv2.CALIB_USE_INTRINSIC_GUESS))
    Kz = zhang_intrinsics(Hs, (w, h))
    if Kz is not None:
        if model.fix_aspect:
            Kz[0, 0] = Kz[1, 1] = 0.5 * (Kz[0, 0] + Kz[1, 1])
        starts.append((Kz, cv2.CALIB_USE_INTRINSIC_GUESS))
    best = None
    for K0, extra in starts:
        if model.fix_principal_point and K0 is not None:
            K0 = K0.copy()
            K0[0, 2], K0[1, 2] = (w - 1) / 2, (h - 1) / 2
        dist0 = np.zeros(5) if initial is None or K0 is None else initial.dist.copy()
        try:
            out = cv2.calibrateCameraExtended(
                obj, img, (w, h), K0 if K0 is not None else np.eye(3), dist0,
                flags=flags | extra, criteria=_CRIT)
        except cv2.error:
            continue
        rms = float(out[0])
        if np.isfinite(rms) and (best is None or rms < best[0] - 1e-9):
            best = out
    if best is None:
        raise ValueError(f"{what}: calibration failed (OpenCV could not solve these views)")
    rms, K, dist, rvecs, tvecs, std_intr, _std_ext, per_view = best
    dist = np.asarray(dist, dtype=np.float64).ravel()[:5]
    lens = Lens(w, h, K, dist)
    pv = np.asarray(per_view, dtype=np.float64).ravel()
    return DeviceCalibration(
        lens=lens, model=model, rms=float(rms), per_view_rms=pv,
        rvecs=np.asarray(rvecs, dtype=np.float64).reshape(n, 3),
        tvecs=np.asarray(tvecs, dtype=np.float64).reshape(n, 3),
        std=_std_dict(model, std_intr), outliers=flag_outlier_views(pv), tilt_range_deg=tilt)
