"""Spatial consistency check for unwrapped coordinates.

A wrong fringe order moves a pixel by about one period ``P``. The check predicts each pixel
from its left/right and from its up/down neighbours (their mean, which follows any smooth
gradient) and masks the pixel when *both* predictions miss by more than ``P/2``: an
isolated order error misses both, while a true depth edge disturbs only the pair that
straddles it.
"""
from __future__ import annotations

import numpy as np

__all__ = ["order_outliers"]


def order_outliers(s: np.ndarray, valid: np.ndarray, period: float) -> np.ndarray:
    half = np.float32(period / 2)
    sv = np.where(valid, s, np.nan).astype(np.float32)
    pad = np.pad(sv, 1, constant_values=np.nan)
    c = pad[1:-1, 1:-1]
    h_pred = 0.5 * (pad[1:-1, :-2] + pad[1:-1, 2:])
    v_pred = 0.5 * (pad[:-2, 1:-1] + pad[2:, 1:-1])
    with np.errstate(invalid="ignore"):
        h_bad = np.abs(c - h_pred) > half
        v_bad = np.abs(c - v_pred) > half
    return valid & h_bad & v_bad
