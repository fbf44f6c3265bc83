"""Gray-code decoding with inverse frames (OpenCV ``GrayCodePattern`` layout) and its use as
the coarse stage of Gray code + phase shift.

Each bit is read as ``pattern > inverse``; a bit whose two frames differ by less than
``min_contrast`` is unreliable and the pixel is flagged (as OpenCV's white threshold).
Without inverse frames the bit is compared against a per-pixel threshold image (the mean of
white and black frames).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["decode_gray"]


def decode_gray(frames: Sequence[np.ndarray], nbits: int, inverse: bool = True,
                threshold: np.ndarray | None = None, min_contrast: float = 5.0,
                max_unreliable: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decode MSB-first Gray-code frames -> ``(code index int32, failed bool, contrast float32)``.

    A pixel on the boundary between two codes sees exactly one bit half on (the Gray code
    changes one bit between neighbours), so *one* unreliable bit means the code is right
    to within one cell whichever way it is read; ``max_unreliable`` such bits are tolerated
    and more flag the pixel. ``contrast`` is the smallest per-bit difference among the
    reliable bits (a quality value in grey levels).
    """
    per_bit = 2 if inverse else 1
    if len(frames) != nbits * per_bit:
        raise ValueError(f"Gray code with {nbits} bits needs {nbits * per_bit} frames, got {len(frames)}")
    if not inverse and threshold is None:
        raise ValueError("Gray code without inverse frames needs white and black frames")
    shape = frames[0].shape
    binary = np.zeros(shape, np.int32)
    bit_prev = np.zeros(shape, np.int32)
    contrast = np.full(shape, np.inf, np.float32)
    weak = np.zeros(shape, np.int16)
    thr = None if threshold is None else threshold.astype(np.float32)
    for i in range(nbits):
        pos = frames[i * per_bit].astype(np.float32)
        neg = frames[i * per_bit + 1].astype(np.float32) if inverse else thr
        diff = pos - neg
        gbit = (diff > 0).astype(np.int32)
        ad = np.abs(diff)
        low = ad < np.float32(min_contrast)
        weak += low
        np.minimum(contrast, np.where(low, np.inf, ad), out=contrast)
        bit_prev ^= gbit              # binary bit = previous binary bit XOR gray bit
        binary = (binary << 1) | bit_prev
    failed = weak > max_unreliable
    contrast[~np.isfinite(contrast)] = 0
    return binary, failed, contrast
