"""Lateral (x/y) error from a circle grid (thesis 6.3.1, figs. 100-101; 4.5 Table 11).

At each stage position the circle centres are measured in the sensor frame and compared
with their reference coordinates, per axis: RMS error, standard deviation and mean. The
reference is the true position (twin, or a CMM-measured target placed in a known pose),
or -- when only the target's nominal geometry is known -- the nominal grid aligned to
the measurement by a least-squares rigid transform (then the errors are the shape
errors: scale, distortion, noise; a rigid offset is not observable).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..compensate.xyz import rigid_transform

__all__ = ["GridPosition", "XYGridResult", "grid_model", "axis_errors", "analyze_grid",
           "xy_grid_sweep"]


def grid_model(cols: int, rows: int, pitch_mm: float) -> np.ndarray:
    """Nominal centres ``(rows * cols, 3)`` row by row, in the target plane (z = 0)."""
    if cols < 2 or rows < 2 or not pitch_mm > 0:
        raise ValueError("grid model needs >= 2 x 2 circles and a positive pitch")
    j, i = np.meshgrid(np.arange(cols), np.arange(rows))
    return np.stack([j.ravel() * pitch_mm, i.ravel() * pitch_mm, np.zeros(cols * rows)], 1)


@dataclass(frozen=True)
class GridPosition:
    offset_mm: float
    n_points: int
    rms: tuple[float, float, float]      # x, y, z
    std: tuple[float, float, float]
    mean: tuple[float, float, float]

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def axis_errors(measured, reference) -> tuple[np.ndarray, int]:
    M = np.asarray(measured, float).reshape(-1, 3)
    R = np.asarray(reference, float).reshape(-1, 3)
    if M.shape != R.shape:
        raise ValueError(f"{len(M)} measured centres for {len(R)} reference centres")
    ok = np.isfinite(M).all(1) & np.isfinite(R).all(1)
    return (M - R)[ok], int(ok.sum())


def analyze_grid(measured, reference=None, model=None, offset_mm: float = 0.0,
                 min_points: int = 6) -> GridPosition:
    """Per-axis errors of measured centres against ``reference`` (same order), or against
    ``model`` (nominal grid) rigidly aligned to them."""
    M = np.asarray(measured, float).reshape(-1, 3)
    if reference is None:
        if model is None:
            raise ValueError("give the reference centres or the nominal grid model")
        Mo = np.asarray(model, float).reshape(-1, 3)
        ok = np.isfinite(M).all(1)
        if ok.sum() < max(min_points, 3):
            raise ValueError(f"only {int(ok.sum())} circle centres measured")
        Rm, T, _ = rigid_transform(Mo[ok], M[ok])
        reference = Mo @ Rm.T + T
    e, n = axis_errors(M, reference)
    if n < min_points:
        raise ValueError(f"only {n} circle centres measured at {offset_mm:+.3f} mm "
                         f"(need {min_points})")
    return GridPosition(offset_mm=float(offset_mm), n_points=n,
                        rms=tuple(float(x) for x in np.sqrt(np.mean(e ** 2, 0))),
                        std=tuple(float(x) for x in np.std(e, 0)),
                        mean=tuple(float(x) for x in np.mean(e, 0)))


@dataclass
class XYGridResult:
    positions: list[GridPosition] = field(default_factory=list)
    errors: list[np.ndarray] = field(default_factory=list, repr=False)

    def summary(self) -> dict:
        if not self.errors:
            raise ValueError("no grid positions measured")
        e = np.concatenate(self.errors)
        rms = np.sqrt(np.mean(e ** 2, 0))
        return {"positions": len(self.positions), "points": int(len(e)),
                "rms_x": float(rms[0]), "rms_y": float(rms[1]), "rms_z": float(rms[2]),
                "std_x": float(np.std(e[:, 0])), "std_y": float(np.std(e[:, 1])),
                "std_z": float(np.std(e[:, 2]))}

    def to_dict(self) -> dict:
        return {"summary": self.summary(), "positions": [p.to_dict() for p in self.positions]}


def xy_grid_sweep(measure: Callable[[float], tuple], offsets: Sequence[float], model=None,
                  progress: Callable[[int, int], None] | None = None) -> XYGridResult:
    """``measure(offset) -> (measured centres (N, 3), reference centres (N, 3) or None)``."""
    offs = [float(o) for o in offsets]
    if not offs:
        raise ValueError("grid sweep needs at least one stage position")
    out = XYGridResult()
    for i, o in enumerate(offs):
        meas, ref = measure(o)
        gp = analyze_grid(meas, ref, model, o)
        out.positions.append(gp)
        if ref is None:
            Mo = np.asarray(model, float)
            M = np.asarray(meas, float)
            ok = np.isfinite(M).all(1)
            Rm, T, _ = rigid_transform(Mo[ok], M[ok])
            ref = Mo @ Rm.T + T
        out.errors.append(axis_errors(meas, ref)[0])
        if progress:
            progress(i + 1, len(offs))
    return out
