"""Temporal phase unwrapping: multi-frequency (eq. 7), heterodyne, CRT (eqs. 20-22), Gray code."""
from .crt import crt_coefficients, crt_unwrap
from .graycode import decode_gray
from .spatial import order_outliers
from .temporal import absolute_single, beat_phase, fraction, refine, two_frequency

__all__ = ["crt_coefficients", "crt_unwrap", "decode_gray", "order_outliers",
           "absolute_single", "beat_phase", "fraction", "refine", "two_frequency"]
