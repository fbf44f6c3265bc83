"""Accuracy of a measured point map against ground truth (per-pixel 3D error)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PointAccuracy", "point_accuracy", "length"]


@dataclass(frozen=True)
class PointAccuracy:
    points: int            # valid measured points that have ground truth
    coverage: float        # of the pixels that see the scene and are lit
    rms_mm: float          # RMS of the 3D distance
    rms_z_mm: float        # RMS of the depth error
    p99_mm: float          # 99th percentile of the 3D distance
    max_mm: float
    spurious: int          # measured where the truth has no lit surface

    def line(self) -> str:
        return (f"{self.points} points, coverage {100 * self.coverage:.1f} %, RMS "
                f"{length(self.rms_mm)} (z {length(self.rms_z_mm)}), "
                f"p99 {length(self.p99_mm)}, max {length(self.max_mm)}")


def length(mm: float) -> str:
    """A length in mm as a readable string: um above 1 um, nm below (micro-scale rigs)."""
    if abs(mm) >= 1.0:
        return f"{mm:.3f} mm"
    if abs(mm) >= 1e-3:
        return f"{1000 * mm:.1f} um"
    return f"{1e6 * mm:.0f} nm"


def point_accuracy(points: np.ndarray, valid: np.ndarray, truth: np.ndarray,
                   truth_valid: np.ndarray) -> PointAccuracy:
    both = valid & truth_valid
    if not both.any():
        raise ValueError("no measured point overlaps the ground truth")
    e = points[both].astype(np.float64) - truth[both].astype(np.float64)
    d = np.linalg.norm(e, axis=1)
    return PointAccuracy(points=int(both.sum()), coverage=float(both.sum() / max(1, truth_valid.sum())),
                         rms_mm=float(np.sqrt(np.mean(d ** 2))), rms_z_mm=float(np.sqrt(np.mean(e[:, 2] ** 2))),
                         p99_mm=float(np.percentile(d, 99)), max_mm=float(d.max()),
                         spurious=int((valid & ~truth_valid).sum()))
