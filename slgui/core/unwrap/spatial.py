"""Spatial consistency check for unwrapped coordinates.

A wrong fringe order moves a pixel by about one period. A pixel that differs by more than
half the final period from at least three of its valid 4-neighbours is an isolated
unwrapping failure (true depth edges disagree with one side only) and is masked.
"""
from __future__ import annotations

import numpy as np

__all__ = ["order_outliers"]


def order_outliers(s: np.ndarray, valid: np.ndarray, period: float, min_votes: int = 3) -> np.ndarray:
    h, w = s.shape
    half = np.float32(period / 2)
    votes = np.zeros((h, w), np.int8)
    neighbours = np.zeros((h, w), np.int8)
    sv = np.where(valid, s, np.nan).astype(np.float32)
    pad = np.pad(sv, 1, constant_values=np.nan)
    centre = pad[1:-1, 1:-1]
    for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        nb = pad[1 + dy : h + 1 + dy, 1 + dx : w + 1 + dx]
        ok = np.isfinite(nb)
        neighbours += ok
        with np.errstate(invalid="ignore"):
            votes += ok & (np.abs(centre - nb) > half)
    return valid & (votes >= np.minimum(min_votes, np.maximum(neighbours, 1))) & (neighbours >= 2)
