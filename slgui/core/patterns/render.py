"""Render the frames of a :class:`PatternSet` into projector command images.

Phase frames (thesis eqs 3-5, N-step, any angle) and uniform levels go through the set's
intensity LUT; binary frames (Gray code, white, black, lines) use the full command range.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .graycode import gray_bit
from .lut import IntensityLUT
from .spec import FrameSpec, PatternSet

__all__ = ["render_frame", "render_linear", "render_all", "projector_coordinate"]


@lru_cache(maxsize=16)
def _grid(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    y, x = np.mgrid[0:height, 0:width].astype(np.float64)
    x.setflags(write=False)
    y.setflags(write=False)
    return x, y


def projector_coordinate(width: int, height: int, angle_deg: float) -> np.ndarray:
    """``s = x cos(a) + y sin(a)`` for every projector pixel centre."""
    x, y = _grid(width, height)
    a = math.radians(angle_deg)
    c, s = math.cos(a), math.sin(a)
    if abs(s) < 1e-15:
        return x * c
    if abs(c) < 1e-15:
        return y * s
    return x * c + y * s


def render_linear(f: FrameSpec, width: int, height: int) -> np.ndarray:
    """Desired linear intensity of frame ``f`` in [0, 1], float64 ``(height, width)``."""
    if f.kind == "phase":
        s = projector_coordinate(width, height, f.angle_deg)
        return f.offset + f.amplitude * np.cos(2 * math.pi * s / f.period + f.shift)
    if f.kind == "gray":
        s = projector_coordinate(width, height, f.angle_deg)
        code = np.floor((s + 1e-9) / f.cell).astype(np.int64)
        bit = gray_bit(np.clip(code, 0, None), f.bit)
        return (~bit if f.inverse else bit).astype(np.float64)
    if f.kind == "white":
        return np.ones((height, width))
    if f.kind == "black":
        return np.zeros((height, width))
    if f.kind == "uniform":
        return np.full((height, width), float(f.level))
    if f.kind == "line":
        s = projector_coordinate(width, height, f.angle_deg)
        return np.where(np.abs(s - f.position) < 0.5, float(f.level), 0.0)
    raise ValueError(f"cannot render frame kind {f.kind!r}")


def render_frame(ps: PatternSet, index_or_name: int | str) -> np.ndarray:
    """Command image (uint8, or uint16 above 8 bits) of one frame of ``ps``."""
    f = ps.frames[index_or_name] if isinstance(index_or_name, int) else ps.frame(index_or_name)
    y = render_linear(f, ps.width, ps.height)
    dtype = np.uint8 if ps.bit_depth <= 8 else np.uint16
    if f.kind in ("phase", "uniform"):
        return IntensityLUT.from_dict(ps.lut, ps.bit_depth).encode(y)
    return np.rint(y * ps.max_level).astype(dtype)


def render_all(ps: PatternSet) -> list[np.ndarray]:
    return [render_frame(ps, i) for i in range(len(ps.frames))]
