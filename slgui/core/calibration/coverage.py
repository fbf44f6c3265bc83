"""How well calibration features cover an image (camera or projector).

Distortion and principal point are only determined where features were seen; the
calibration wizard shows these figures per pose and for all poses together.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["Coverage", "coverage", "hull_fraction"]

_RASTER = 4.0   # px per raster cell for the union of hulls


@dataclass(frozen=True, eq=False)
class Coverage:
    cell_fraction: float        # share of grid cells holding at least one feature
    hull_fraction: float        # share of the image inside the union of per-view hulls
    counts: np.ndarray          # (grid_rows, grid_cols) features per cell
    n_points: int

    def to_dict(self) -> dict:
        return {"cell_fraction": round(self.cell_fraction, 4),
                "hull_fraction": round(self.hull_fraction, 4),
                "grid": [list(map(int, r)) for r in self.counts], "n_points": self.n_points}


def _clean(points) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return p[np.isfinite(p).all(axis=1)]


def hull_fraction(points, size: tuple[int, int]) -> float:
    """Share of a ``size = (width, height)`` image inside the convex hull of ``points``."""
    p = _clean(points)
    if len(p) < 3:
        return 0.0
    w, h = size
    hull = cv2.convexHull(np.clip(p, [0, 0], [w, h]).astype(np.float32))
    return float(cv2.contourArea(hull)) / float(w * h)


def coverage(point_sets, size: tuple[int, int], grid: tuple[int, int] = (8, 6)) -> Coverage:
    """Coverage of an image of ``size = (width, height)`` by several views' features."""
    w, h = int(size[0]), int(size[1])
    gx, gy = int(grid[0]), int(grid[1])
    if gx < 1 or gy < 1:
        raise ValueError(f"coverage grid must be at least 1x1, got {grid}")
    counts = np.zeros((gy, gx), np.int64)
    rw, rh = max(1, int(np.ceil(w / _RASTER))), max(1, int(np.ceil(h / _RASTER)))
    mask = np.zeros((rh, rw), np.uint8)
    total = 0
    for pts in point_sets:
        p = _clean(pts)
        inside = (p[:, 0] >= -0.5) & (p[:, 0] < w - 0.5) & (p[:, 1] >= -0.5) & (p[:, 1] < h - 0.5)
        p = p[inside]
        total += len(p)
        if not len(p):
            continue
        cx = np.clip(((p[:, 0] + 0.5) * gx / w).astype(int), 0, gx - 1)
        cy = np.clip(((p[:, 1] + 0.5) * gy / h).astype(int), 0, gy - 1)
        np.add.at(counts, (cy, cx), 1)
        if len(p) >= 3:
            hull = cv2.convexHull((p / _RASTER).astype(np.float32)).astype(np.int32)
            cv2.fillConvexPoly(mask, hull, 1)
    return Coverage(cell_fraction=float((counts > 0).mean()), hull_fraction=float(mask.mean()),
                    counts=counts, n_points=total)
