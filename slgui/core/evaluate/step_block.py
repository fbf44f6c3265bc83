"""Certified step block: measured height of each step against its certified value.

Thesis 4.1.1 / Table 5 (ASTM E797 metric step block, steps 1.0, 2.5 and 5.0 mm) and
Table 6 (a 5 mm block at three fringe angles). The base plane is fitted to the base
region; each step's height is the median distance of its top-face points from that plane
(robust to edge pixels), its spread the std of those distances.

Regions come from the caller (the twin's region masks, a GUI selection), or are found
by :func:`segment_steps`: points are assigned to the nearest certified level of their
height above the base plane (found by RANSAC as the dominant plane when not given).
Masks are eroded by ``erode_px`` so riser edges and mixed pixels do not bias the result.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from .fit import PlaneFit, as_points, fit_plane

__all__ = ["StepResult", "StepBlockResult", "analyze_step_block", "segment_steps",
           "ransac_plane"]


@dataclass(frozen=True)
class StepResult:
    name: str
    certified_mm: float
    measured_mm: float
    std_mm: float
    n_points: int

    @property
    def error_mm(self) -> float:
        return self.measured_mm - self.certified_mm

    @property
    def error_pct(self) -> float:
        return 100.0 * abs(self.error_mm) / self.certified_mm

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d.update(error_mm=self.error_mm, error_pct=self.error_pct)
        return d


@dataclass
class StepBlockResult:
    steps: list[StepResult] = field(default_factory=list)
    base_rms: float = 0.0
    base_points: int = 0

    def to_dict(self) -> dict:
        return {"base_rms_mm": self.base_rms, "base_points": self.base_points,
                "steps": [s.to_dict() for s in self.steps]}


def _erode(mask: np.ndarray, px: int) -> np.ndarray:
    if px <= 0:
        return mask
    k = np.ones((2 * px + 1, 2 * px + 1), np.uint8)
    return cv2.erode(mask.astype(np.uint8), k).astype(bool)


def ransac_plane(points, threshold_mm: float, iterations: int = 300, seed: int = 0
                 ) -> np.ndarray:
    """Inlier mask of the dominant plane (RANSAC, then least-squares refit)."""
    P = np.asarray(points, np.float64)
    if len(P) < 3:
        raise ValueError("RANSAC plane needs at least 3 points")
    rng = np.random.default_rng(seed)
    best, best_n = None, -1
    for _ in range(iterations):
        a, b, c = P[rng.choice(len(P), 3, replace=False)]
        n = np.cross(b - a, c - a)
        nn = np.linalg.norm(n)
        if nn < 1e-12:
            continue
        n /= nn
        inl = np.abs((P - a) @ n) < threshold_mm
        k = int(inl.sum())
        if k > best_n:
            best, best_n = inl, k
    if best is None:
        raise ValueError("RANSAC plane: points are degenerate")
    f = fit_plane(P[best])
    return np.abs(f.distance(P)) < threshold_mm


def segment_steps(points, valid, certified: dict, base_mask=None, tolerance: float = 0.35
                  ) -> tuple[np.ndarray, dict]:
    """Base mask and step masks from heights above the base plane.

    A point belongs to a step if its height lies within ``tolerance`` x the gap to the
    neighbouring certified level.
    """
    P = np.asarray(points, np.float64)
    v = np.asarray(valid, bool) & np.isfinite(P).all(-1)
    if not certified:
        raise ValueError("no certified step heights given")
    levels = sorted(certified.items(), key=lambda kv: kv[1])
    min_gap = min([levels[0][1]] + [b[1] - a[1] for a, b in zip(levels, levels[1:])])
    if base_mask is None:
        idx = np.flatnonzero(v.ravel())
        pts = P.reshape(-1, 3)[idx]
        sub = idx if len(idx) <= 20000 else np.random.default_rng(0).choice(idx, 20000, False)
        inl = ransac_plane(P.reshape(-1, 3)[sub], threshold_mm=0.25 * min_gap)
        f = fit_plane(P.reshape(-1, 3)[sub][inl])
        base = np.zeros(v.size, bool)
        base[idx] = np.abs(f.distance(pts)) < 0.25 * min_gap
        base_mask = base.reshape(v.shape)
    base_fit = fit_plane(P[np.asarray(base_mask, bool) & v])
    h = np.full(v.shape, np.nan)
    h[v] = base_fit.distance(P[v])        # height above the base, toward the camera
    masks = {}
    all_levels = [0.0] + [lv for _, lv in levels]
    for name, lv in levels:
        i = all_levels.index(lv)
        lo_gap = lv - all_levels[i - 1]
        hi_gap = (all_levels[i + 1] - lv) if i + 1 < len(all_levels) else lo_gap
        masks[name] = v & (h > lv - tolerance * lo_gap) & (h < lv + tolerance * hi_gap)
    return np.asarray(base_mask, bool) & v, masks


def analyze_step_block(points, valid, certified: dict, base_mask=None, step_masks=None,
                       erode_px: int = 2, min_points: int = 30,
                       allow_missing: bool = False) -> StepBlockResult:
    """Heights of the steps of a scanned step block (Table 5).

    ``certified``: ``{step name: certified height (mm)}``; ``step_masks`` / ``base_mask``
    from the caller, or found by :func:`segment_steps`. With ``allow_missing`` a step
    with fewer than ``min_points`` measured points (e.g. saturated by a highlight) is
    reported with a NaN height instead of raising.
    """
    P = np.asarray(points, np.float64)
    v = np.asarray(valid, bool) & np.isfinite(P).all(-1)
    if step_masks is None:
        base_mask, step_masks = segment_steps(P, v, certified, base_mask)
    elif base_mask is None:
        raise ValueError("step masks given without a base mask")
    bm = _erode(np.asarray(base_mask, bool), erode_px) & v
    base_pts = as_points(P[bm], min_points, "step block base")
    base: PlaneFit = fit_plane(base_pts, exclude_fraction=0.003)
    res = StepBlockResult(base_rms=base.rms, base_points=base.n_points)
    for name, cert in certified.items():
        if name not in step_masks:
            raise ValueError(f"no region for step {name!r}")
        if not cert > 0:
            raise ValueError(f"certified height of {name!r} must be positive")
        m = _erode(np.asarray(step_masks[name], bool), erode_px) & v
        if allow_missing and int(m.sum()) < min_points:
            res.steps.append(StepResult(name=name, certified_mm=float(cert),
                                        measured_mm=float("nan"), std_mm=float("nan"),
                                        n_points=int(m.sum())))
            continue
        pts = as_points(P[m], min_points, f"step {name}")
        d = base.distance(pts)           # the fitted normal faces the camera: heights > 0
        res.steps.append(StepResult(name=name, certified_mm=float(cert),
                                    measured_mm=float(np.median(d)), std_mm=float(np.std(d)),
                                    n_points=len(pts)))
    return res
