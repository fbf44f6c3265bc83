"""N-step phase shifting: wrapped phase, mean intensity and modulation (thesis eq. 6).

Frames follow ``I_k = A + B cos(phi + d_k)`` (eqs 3-5 with shifts ``d_k``). With
``S = sum I_k sin d_k`` and ``C = sum I_k cos d_k`` for equally spaced shifts,
``phi = atan2(-S, C)``, ``B = 2/N sqrt(S^2 + C^2)`` and ``A = mean(I_k)``. For the thesis'
3-step shifts ``(-2pi/3, 0, 2pi/3)`` this is exactly eq. 6:
``phi = atan(sqrt(3) (I1 - I3) / (2 I2 - I1 - I3))``.

The phase noise of this estimator is ``sigma_phi = sqrt(2/N) sigma / B`` for intensity
noise ``sigma`` (the bound tested against the twin).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["WrappedPhase", "wrapped_phase", "phase_noise_bound", "TWO_PI"]

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class WrappedPhase:
    phase: np.ndarray        # float32 in [0, 2pi)
    mean: np.ndarray         # float32, A
    modulation: np.ndarray   # float32, B
    max_value: np.ndarray    # max over the frames (for saturation masks), frames' dtype


def _check_shifts(shifts: Sequence[float]) -> np.ndarray:
    d = np.asarray(shifts, dtype=np.float64)
    n = d.size
    if n < 3:
        raise ValueError(f"N-step phase needs >= 3 frames, got {n}")
    # the closed form needs sum(cos), sum(sin), sum(cos 2d), sum(sin 2d) == 0
    z1 = np.exp(1j * d).sum()
    z2 = np.exp(2j * d).sum()
    if abs(z1) > 1e-6 * n or abs(z2) > 1e-6 * n:
        raise ValueError("phase shifts must be equally spaced over 2pi (N-step)")
    return d


def wrapped_phase(frames: Sequence[np.ndarray], shifts: Sequence[float]) -> WrappedPhase:
    """Wrapped phase, mean and modulation of an N-step set (eq. 6 generalised)."""
    d = _check_shifts(shifts)
    if len(frames) != d.size:
        raise ValueError(f"phase set has {len(frames)} frames but {d.size} shifts")
    shape = frames[0].shape
    S = np.zeros(shape, np.float32)
    C = np.zeros(shape, np.float32)
    A = np.zeros(shape, np.float32)
    mx = frames[0].copy()
    for img, dk in zip(frames, d):
        if img.shape != shape:
            raise ValueError(f"frame size {img.shape} differs from {shape}")
        f = img.astype(np.float32, copy=False)
        S += np.float32(math.sin(dk)) * f
        C += np.float32(math.cos(dk)) * f
        A += f
        np.maximum(mx, img, out=mx)
    n = np.float32(d.size)
    phase = np.arctan2(-S, C)
    phase[phase < 0] += np.float32(TWO_PI)
    phase[phase >= TWO_PI] = 0.0
    mod = np.sqrt(S * S + C * C) * (2.0 / n)
    return WrappedPhase(phase=phase, mean=A / n, modulation=mod.astype(np.float32), max_value=mx)


def phase_noise_bound(sigma: float, modulation: float, steps: int) -> float:
    """``sigma_phi = sqrt(2/N) sigma / B`` (radians)."""
    return math.sqrt(2.0 / steps) * sigma / modulation
