"""Temporal phase unwrapping: absolute phase, hierarchical refinement, two-frequency (eq. 7).

Coordinates are in projector pixels along the channel direction. A wrapped phase ``phi`` of
period ``P`` gives the fractional coordinate ``s_f = P phi / 2pi`` in ``[0, P)``; a coarser
estimate ``s_prev`` (from a lower frequency, a beat, Gray code or CRT) fixes the fringe
order: ``s = s_f + P round((s_prev - s_f) / P)``. The refinement is trusted only while the
coarse error stays below ``tol * P``; larger residuals are flagged as unwrapping failures.
"""
from __future__ import annotations

import numpy as np

from ..phase.nstep import TWO_PI

__all__ = ["fraction", "absolute_single", "refine", "two_frequency", "beat_phase"]


def fraction(phase: np.ndarray, period: float) -> np.ndarray:
    """Wrapped phase in [0, 2pi) -> fractional coordinate in [0, period)."""
    return phase * np.float32(period / TWO_PI)


def absolute_single(phase: np.ndarray, period: float, extent: float) -> np.ndarray:
    """Coordinate from a single fringe covering the whole projector (``period >= extent``).

    Values in the unused part of the period beyond the projector are split half-way so
    noise around coordinate 0 maps to small negative values instead of wrapping to ``P``.
    """
    s = fraction(phase, period)
    wrap_at = np.float32((extent - 1 + period) / 2.0)
    return np.where(s > wrap_at, s - np.float32(period), s)


def refine(s_prev: np.ndarray, phase: np.ndarray, period: float,
           tol: float = 0.35) -> tuple[np.ndarray, np.ndarray]:
    """Refine a coarse coordinate with a finer wrapped phase; returns ``(s, failed)``."""
    s_f = fraction(phase, period)
    P = np.float32(period)
    k = np.rint((s_prev - s_f) / P)
    s = s_f + P * k
    failed = np.abs(s - s_prev) > np.float32(tol * period)
    return s, failed


def two_frequency(phase_fine: np.ndarray, phase_unit: np.ndarray, n_fringes: float,
                  method: str = "round") -> np.ndarray:
    """Thesis eq. 7: unwrap the N-fringe phase with the single-fringe phase.

    ``method="floor"`` is the thesis' literal form,
    ``theta_a = floor(theta_2 N / 2pi) 2pi + theta_1`` (absolute phase in radians), which
    mislabels pixels where the fine phase wraps; ``"round"`` picks the fringe order that best
    agrees with the unit phase, ``round((theta_2 N - theta_1) / 2pi)``.
    """
    if method == "floor":
        k = np.floor(phase_unit * n_fringes / TWO_PI)
    elif method == "round":
        k = np.rint((phase_unit * n_fringes - phase_fine) / TWO_PI)
    else:
        raise ValueError(f"unknown eq. 7 method {method!r}")
    return (k * TWO_PI + phase_fine).astype(np.float32)


def beat_phase(phase1: np.ndarray, phase2: np.ndarray) -> np.ndarray:
    """Heterodyne (beat) phase ``(phi1 - phi2) mod 2pi`` of periods p1 < p2.

    Its period is ``p1 p2 / (p2 - p1)``.
    """
    d = phase1 - phase2
    d = np.where(d < 0, d + np.float32(TWO_PI), d)
    return d.astype(np.float32)
