"""Helpers of the sim tests: a local phase decoder (the sim tests must not depend on
slgui.core.decode) and small pattern builders."""
from __future__ import annotations

import numpy as np

from slgui.core.patterns import PatternSet, default_shifts, phase_frames


def decode_phase(frames: list[np.ndarray], shifts) -> tuple[np.ndarray, np.ndarray]:
    """Local N-step phase (architecture fringe convention) and modulation, in the test
    itself (the sim tests must not depend on slgui.core.decode)."""
    I = np.stack([f.astype(np.float64) for f in frames])
    d = np.asarray(shifts, float)[:, None, None]
    num = -(I * np.sin(d)).sum(0)
    den = (I * np.cos(d)).sum(0)
    return np.arctan2(num, den), 2.0 / len(frames) * np.hypot(num, den)


def wrap(a):
    return np.angle(np.exp(1j * a))


def phase_set(width: int, height: int, period: float, steps: int = 4, angle_deg: float = 0.0,
              gamma: float | None = 2.2) -> tuple[PatternSet, tuple, tuple]:
    """One N-step phase set (pre-distorted by a gamma LUT unless ``gamma`` is None)."""
    shifts = default_shifts(steps)
    frames, _ = phase_frames("p", angle_deg, period, shifts)
    lut = None if gamma is None else {"kind": "gamma", "gamma": gamma, "lo": 0, "hi": 255,
                                      "bit_depth": 8}
    return PatternSet(width, height, frames, lut=lut), tuple(f.name for f in frames), shifts


def uniform(twin, level: float) -> np.ndarray:
    """Projector command image of one uniform command level in [0, 1] (float)."""
    return np.full(twin.projector_shape, float(level))
