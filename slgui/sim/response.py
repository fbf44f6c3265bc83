"""Projector intensity response: command level -> emitted light (thesis 3.2.1-3.2.2).

The thesis measured S-shaped camera-projector response curves (Figs 22-28): a dead zone
at low commands, a non-linear (gamma-like) middle and saturation at high commands, which
its LUT linearisation then corrects. The twin's response is

    x'  = clip((x - dead_zone) / (saturation - dead_zone), 0, 1)   (x = command / max)
    out = black + (1 - black) * f(x')                              f(x') = x' ** gamma

or an arbitrary monotone curve ``f`` (callable or samples on ``[0, 1]``); ``black`` is
the DLP's dark level (1 / contrast ratio). Output 1.0 is full white.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import cv2
import numpy as np

__all__ = ["ProjectorResponse"]


@dataclass(frozen=True, eq=False)
class ProjectorResponse:
    gamma: float = 2.2
    black: float = 0.002
    dead_zone: float = 0.0
    saturation: float = 1.0
    curve: object = None           # callable f(x) -> y, or samples y_k at x_k = k / (n-1)

    def __post_init__(self):
        if not self.gamma > 0:
            raise ValueError(f"projector gamma must be > 0, got {self.gamma}")
        if not 0 <= self.black < 1:
            raise ValueError(f"projector black level must be within [0, 1), got {self.black}")
        if not 0 <= self.dead_zone < self.saturation <= 1:
            raise ValueError("need 0 <= dead_zone < saturation <= 1 (normalised commands)")
        if self.curve is not None and not callable(self.curve):
            c = np.asarray(self.curve, float).ravel()
            if c.size < 2 or not np.isfinite(c).all() or np.any(np.diff(c) < 0):
                raise ValueError("response curve samples must be >= 2 finite, non-decreasing values")
            if c.min() < 0 or c.max() > 1:
                raise ValueError("response curve samples must lie within [0, 1]")
            c.setflags(write=False)
            object.__setattr__(self, "curve", c)

    def with_(self, **kw) -> "ProjectorResponse":
        return replace(self, **kw)

    def shape(self, x: np.ndarray) -> np.ndarray:
        """``f(x')`` in [0, 1] for normalised commands ``x``."""
        x = np.asarray(x, dtype=np.float64)
        xp = np.clip((x - self.dead_zone) / (self.saturation - self.dead_zone), 0.0, 1.0)
        if self.curve is None:
            return xp ** self.gamma
        if callable(self.curve):
            return np.clip(np.asarray(self.curve(xp), dtype=np.float64), 0.0, 1.0)
        c = self.curve
        return np.interp(xp, np.linspace(0.0, 1.0, c.size), c)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Emitted light (relative to white) for normalised commands ``x`` in [0, 1]."""
        return self.black + (1.0 - self.black) * self.shape(x)

    def lut(self, bits: int) -> np.ndarray:
        """Output per integer command of a ``bits``-deep projector, float32."""
        return _lut(self, int(bits))

    def apply(self, command: np.ndarray, bits: int) -> np.ndarray:
        """Command image (uint8/uint16 of ``bits``, or float in [0, 1]) -> emitted light."""
        a = np.asarray(command)
        if a.dtype.kind == "f":
            if not np.isfinite(a).all():
                raise ValueError("pattern image holds NaN or infinite values")
            return self(np.clip(a, 0.0, 1.0)).astype(np.float32)
        if a.dtype.kind not in "ui":
            raise ValueError(f"pattern image must be an integer or float array, got {a.dtype}")
        mx = (1 << bits) - 1
        full_range = a.dtype == np.uint8 and bits == 8
        if a.size and not full_range and (a.max() > mx or (a.dtype.kind == "i" and a.min() < 0)):
            raise ValueError(f"pattern image values must lie within 0..{mx} for a {bits}-bit projector")
        if full_range:
            return cv2.LUT(np.ascontiguousarray(a), self.lut(8))     # fastest 8-bit path
        return np.take(self.lut(bits), a)


@lru_cache(maxsize=32)
def _lut(resp: ProjectorResponse, bits: int) -> np.ndarray:
    mx = (1 << bits) - 1
    out = resp(np.arange(mx + 1) / mx).astype(np.float32)
    out.setflags(write=False)
    return out
