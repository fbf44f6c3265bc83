"""Depth (Z) experiment: a flat plane moved along z, RMS error and std per position.

Thesis 4.1.1 / fig. 34 / Table 4: the plane on the linear stage is moved in 0.1 mm steps
over +-3 mm around the centre of the measurement volume; at each position 40,000 points
(a 200 x 200 pixel patch at the image centre) are compared with the plane's expected
position. Per position:

* ``rms``  -- RMS of the signed distances of the points from the expected plane
  (accuracy: bias and scatter together);
* ``std``  -- their standard deviation (precision);
* ``mean`` -- their mean (the bias);
* ``flatness`` -- the range of residuals about the best-fit plane (form).

The expected plane comes from the caller: the twin's ground truth, or for real hardware
the plane fitted at the reference position moved by the stage travel
(:func:`expected_planes_from_stage`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .fit import as_points, fit_plane

__all__ = ["PlanePosition", "PlaneZResult", "central_roi", "plane_errors",
           "analyze_plane_position", "plane_z_sweep", "expected_planes_from_stage",
           "thesis_offsets"]


def thesis_offsets(half_range_mm: float = 3.0, step_mm: float = 0.1) -> np.ndarray:
    """Stage offsets of the thesis sweep: -3 .. +3 mm in 0.1 mm steps (61 positions)."""
    if not half_range_mm > 0 or not step_mm > 0:
        raise ValueError("range and step must be positive")
    n = int(round(2 * half_range_mm / step_mm))
    return np.round(np.linspace(-half_range_mm, half_range_mm, n + 1), 9)


def central_roi(shape, fraction: float | None = None, size: tuple[int, int] | None = None
                ) -> np.ndarray:
    """Boolean mask of a centred patch: ``size=(w, h)`` pixels or a ``fraction`` of each side."""
    h, w = shape
    if size is not None:
        rw, rh = int(size[0]), int(size[1])
    else:
        f = 0.5 if fraction is None else float(fraction)
        if not 0 < f <= 1:
            raise ValueError(f"ROI fraction must be in (0, 1], got {f}")
        rw, rh = max(1, int(round(w * f))), max(1, int(round(h * f)))
    rw, rh = min(rw, w), min(rh, h)
    m = np.zeros(shape, bool)
    y0, x0 = (h - rh) // 2, (w - rw) // 2
    m[y0:y0 + rh, x0:x0 + rw] = True
    return m


def plane_errors(points, plane_point, plane_normal) -> np.ndarray:
    """Signed distances of points ``(N, 3)`` from a plane, positive toward the camera."""
    n = np.asarray(plane_normal, np.float64)
    n = n / np.linalg.norm(n)
    if n[2] > 0:
        n = -n
    return (np.asarray(points, np.float64) - np.asarray(plane_point, np.float64)) @ n


@dataclass(frozen=True)
class PlanePosition:
    offset_mm: float
    n_points: int
    rms: float
    std: float
    mean: float
    flatness: float
    fit_rms: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def analyze_plane_position(points, valid, plane, offset_mm: float = 0.0,
                           roi: np.ndarray | None = None, min_points: int = 100
                           ) -> PlanePosition:
    """Errors of one plane scan (``points`` (H, W, 3), ``valid``) against ``plane``
    ``(point, normal)`` inside ``roi``."""
    P = np.asarray(points)
    m = np.asarray(valid, bool) & np.isfinite(P).all(-1)
    if roi is not None:
        m &= roi
    pts = as_points(P[m], min_points, f"plane at {offset_mm:+.3f} mm")
    e = plane_errors(pts, *plane)
    f = fit_plane(pts)
    return PlanePosition(offset_mm=float(offset_mm), n_points=len(pts),
                         rms=float(np.sqrt(np.mean(e ** 2))), std=float(np.std(e)),
                         mean=float(np.mean(e)), flatness=f.flatness, fit_rms=f.rms)


@dataclass
class PlaneZResult:
    positions: list[PlanePosition] = field(default_factory=list)

    def column(self, key: str) -> np.ndarray:
        return np.array([getattr(p, key) for p in self.positions])

    def summary(self) -> dict:
        """Thesis Table 4: max/min/mean of the RMS error and of the std."""
        if not self.positions:
            raise ValueError("no plane positions measured")
        r, s = self.column("rms"), self.column("std")
        return {"rms_max": float(r.max()), "rms_min": float(r.min()), "rms_mean": float(r.mean()),
                "std_max": float(s.max()), "std_min": float(s.min()), "std_mean": float(s.mean()),
                "positions": len(self.positions)}

    def to_dict(self) -> dict:
        return {"summary": self.summary(), "positions": [p.to_dict() for p in self.positions]}


def plane_z_sweep(measure: Callable[[float], tuple], offsets: Sequence[float],
                  roi_fraction: float | None = None, roi_size: tuple[int, int] | None = None,
                  progress: Callable[[int, int], None] | None = None) -> PlaneZResult:
    """Run the sweep: ``measure(offset) -> (points (H,W,3), valid, (plane_point, normal))``."""
    offs = [float(o) for o in offsets]
    if not offs:
        raise ValueError("plane sweep needs at least one stage position")
    out = PlaneZResult()
    roi = None
    for i, o in enumerate(offs):
        pts, valid, plane = measure(o)
        if roi is None:
            roi = central_roi(np.asarray(valid).shape, roi_fraction, roi_size)
        out.positions.append(analyze_plane_position(pts, valid, plane, o, roi))
        if progress:
            progress(i + 1, len(offs))
    return out


def expected_planes_from_stage(reference_points, offsets, axis=None) -> list[tuple]:
    """Expected plane at each stage offset for real hardware: the plane fitted to the
    reference scan (offset 0), translated by ``offset * axis`` (unit stage axis in the
    sensor frame; default the plane normal pointing away from the camera)."""
    f = fit_plane(reference_points, exclude_fraction=0.003)
    n = f.normal
    a = -n if axis is None else np.asarray(axis, float) / np.linalg.norm(axis)
    return [(f.centroid + float(o) * a, n) for o in offsets]
