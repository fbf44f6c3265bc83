"""Reflected binary Gray code helpers (shared by pattern generation and decoding)."""
from __future__ import annotations

import numpy as np

__all__ = ["to_gray", "from_gray", "gray_bit"]


def to_gray(n: np.ndarray) -> np.ndarray:
    n = np.asarray(n, dtype=np.int64)
    return n ^ (n >> 1)


def from_gray(g: np.ndarray) -> np.ndarray:
    g = np.asarray(g, dtype=np.int64).copy()
    shift = g >> 1
    while np.any(shift):
        g ^= shift
        shift >>= 1
    return g


def gray_bit(code_index: np.ndarray, bit: int) -> np.ndarray:
    """Bit ``bit`` (0 = LSB) of the Gray code of ``code_index`` as a bool array."""
    return ((to_gray(code_index) >> bit) & 1).astype(bool)
