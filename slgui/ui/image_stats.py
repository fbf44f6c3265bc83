"""Numbers the live preview shows (Qt-free): ROI statistics, saturation overlay, levels.

All functions take a grey ``(H, W)`` image in camera grey levels (DN) of any dtype.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RoiStats", "roi_stats", "saturation_level", "saturation_mask", "auto_levels"]


@dataclass(frozen=True)
class RoiStats:
    x: int
    y: int
    width: int
    height: int
    mean: float
    std: float
    min: float
    max: float
    saturated: int          # pixels at or above the saturation level

    @property
    def n(self) -> int:
        return self.width * self.height

    def text(self) -> str:
        return (f"ROI {self.width}x{self.height} px at ({self.x}, {self.y})   "
                f"mean {self.mean:.1f}   std {self.std:.2f}   min {self.min:g}   "
                f"max {self.max:g}   saturated {self.saturated}")


def _grey(img) -> np.ndarray:
    a = np.asarray(img)
    if a.ndim != 2:
        raise ValueError(f"preview images are grey (H, W), got shape {a.shape}")
    return a


def saturation_level(bit_depth: int, fraction: float = 1.0) -> float:
    """Grey level counted as saturated: ``fraction`` of the sensor's full scale."""
    if not 1 <= int(bit_depth) <= 32:
        raise ValueError(f"bit depth must be 1..32, got {bit_depth}")
    return float(fraction) * float((1 << int(bit_depth)) - 1)


def roi_stats(img, x: int, y: int, width: int, height: int, sat_level: float) -> RoiStats:
    """Statistics of the rectangle clipped to the image (ValueError if nothing is left)."""
    a = _grey(img)
    h, w = a.shape
    x0, y0 = max(0, int(round(x))), max(0, int(round(y)))
    x1, y1 = min(w, int(round(x + width))), min(h, int(round(y + height)))
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"ROI ({x}, {y}, {width}, {height}) lies outside the {w}x{h} image")
    p = a[y0:y1, x0:x1].astype(np.float64)
    return RoiStats(x0, y0, x1 - x0, y1 - y0, float(p.mean()), float(p.std()), float(p.min()),
                    float(p.max()), int(np.count_nonzero(p >= sat_level)))


def saturation_mask(img, sat_level: float) -> np.ndarray:
    """``uint8`` map: 1 where the image is at or above ``sat_level``, else 0 (the preview
    draws it through a two-entry colour table: transparent / saturation colour)."""
    return (_grey(img) >= sat_level).view(np.uint8)


def auto_levels(img, low_pct: float = 0.5, high_pct: float = 99.5) -> tuple[float, float]:
    """Display levels from percentiles of a sparse sample (fast on 4-megapixel frames)."""
    a = _grey(img)
    step = max(1, int(np.sqrt(a.size / 65536)))
    s = a[::step, ::step]
    lo, hi = np.percentile(s, [low_pct, high_pct])
    if hi <= lo:
        hi = lo + 1.0
    return float(lo), float(hi)
