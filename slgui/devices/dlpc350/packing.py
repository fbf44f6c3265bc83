"""Pattern images <-> DLPC350 24-bit images (bit planes of the programmer's guide).

A 24-bit flash image holds ``24 / bit_depth`` patterns. Pattern ``n`` of bit depth ``b``
uses bits ``[n*b, (n+1)*b)`` of the 24-bit word whose bits 0-7 are the *green* channel,
8-15 *red* and 16-23 *blue* (guide table "pattern number mapping": G0..G7 = patterns
0..7 at 1 bit, G7:0 = pattern 0, R7:0 = 1, B7:0 = 2 at 8 bits). Supported depths divide
8 evenly: 1, 2, 4, 8.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["pack_patterns", "unpack_pattern", "patterns_per_image", "SUPPORTED_DEPTHS"]

SUPPORTED_DEPTHS = (1, 2, 4, 8)
_CHANNEL_ORDER = (1, 0, 2)   # pattern bit ranges run G, R, B; images are stored (R, G, B)


def patterns_per_image(bit_depth: int) -> int:
    if bit_depth not in SUPPORTED_DEPTHS:
        raise ValueError(f"DLPC350 packing supports bit depths {SUPPORTED_DEPTHS}, got {bit_depth}")
    return 24 // bit_depth


def _slot(n: int, bit_depth: int) -> tuple[int, int]:
    """(RGB channel index, bit offset within the channel) of pattern ``n``."""
    start = n * bit_depth
    return _CHANNEL_ORDER[start // 8], start % 8


def pack_patterns(images: Sequence[np.ndarray], bit_depth: int = 8):
    """Pack mono patterns (values < 2**bit_depth) into ``(H, W, 3)`` uint8 RGB images.

    Returns ``(rgb_images, refs)`` with ``refs[i] = (image_index, pattern_number)``.
    """
    per = patterns_per_image(bit_depth)
    if not images:
        raise ValueError("no patterns to pack")
    shape = np.asarray(images[0]).shape
    mx = (1 << bit_depth) - 1
    rgb: list[np.ndarray] = []
    refs = []
    for i, im in enumerate(images):
        a = np.asarray(im)
        if a.shape != shape or a.ndim != 2:
            raise ValueError(f"pattern {i} has shape {a.shape}, expected {shape}")
        if a.size and (a.min() < 0 or a.max() > mx):
            raise ValueError(f"pattern {i} has values outside 0..{mx} for {bit_depth}-bit")
        k, n = divmod(i, per)
        if n == 0:
            rgb.append(np.zeros(shape + (3,), np.uint8))
        ch, off = _slot(n, bit_depth)
        rgb[k][..., ch] |= (a.astype(np.uint8) & mx) << off
        refs.append((k, n))
    return rgb, refs


def unpack_pattern(rgb: np.ndarray, pattern_number: int, bit_depth: int = 8) -> np.ndarray:
    """The mono pattern ``pattern_number`` of a packed 24-bit image."""
    per = patterns_per_image(bit_depth)
    if not 0 <= pattern_number < per:
        raise ValueError(f"pattern number {pattern_number} invalid for {bit_depth}-bit "
                         f"(0..{per - 1})")
    ch, off = _slot(pattern_number, bit_depth)
    return (np.asarray(rgb)[..., ch] >> off) & ((1 << bit_depth) - 1)
