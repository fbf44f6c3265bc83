"""One-pixel line trials: sub-pixel line position per trial and the +-px summary.

Thesis section 5.3.3, figs. 76 and 83: a one-pixel-wide vertical line (and a one-pixel-high
horizontal line) is projected and captured in N trials (50 in the thesis); the spread of
the captured line position across trials is the vibration seen by the camera
(+-2 px / +-3 px before damping, +-1 px after).

Per trial and per image row (vertical line) or column (horizontal line), the line
position is the intensity centroid of the background-subtracted profile within a window
around its maximum; the trial's position is the median over rows, robust to a few rows
lost in noise. Positions are in camera pixels; ``px_scale`` converts to another unit
(e.g. projector pixels per camera pixel).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LineTrials", "line_profile_positions", "analyze_line_trials"]


@dataclass(frozen=True)
class LineTrials:
    orientation: str             # "vertical" (position = column) or "horizontal" (row)
    positions: np.ndarray        # (N,) line position per trial (median over rows)
    per_row: np.ndarray          # (N, rows) sub-pixel position per row, NaN where lost
    mean: float
    std: float
    peak_to_peak: float
    plus_minus: float            # max |position - mean|: the thesis' "+-n pixels"
    deviations: np.ndarray       # positions - mean

    def to_dict(self) -> dict:
        return {"orientation": self.orientation, "positions": self.positions.tolist(),
                "mean": self.mean, "std": self.std, "peak_to_peak": self.peak_to_peak,
                "plus_minus": self.plus_minus}


def line_profile_positions(img: np.ndarray, orientation: str = "vertical",
                           background: np.ndarray | None = None, half_window: int = 3,
                           min_contrast: float = 5.0) -> np.ndarray:
    """Sub-pixel centroid position of a bright line in every row (or column).

    Returns one value per row for a vertical line (its column) or per column for a
    horizontal line (its row); NaN where the line's peak is below ``min_contrast`` over
    the profile's median.
    """
    a = np.asarray(img, dtype=np.float64)
    if a.ndim != 2:
        raise ValueError(f"line image must be 2-D, got shape {a.shape}")
    if background is not None:
        b = np.asarray(background, dtype=np.float64)
        if b.shape != a.shape:
            raise ValueError("background image shape differs from the line image")
        a = a - b
    if orientation == "horizontal":
        a = a.T
    elif orientation != "vertical":
        raise ValueError(f"orientation must be 'vertical' or 'horizontal', got {orientation!r}")
    if half_window < 1:
        raise ValueError("half_window must be >= 1")
    base = np.median(a, axis=1, keepdims=True)
    p = a - base
    rows, cols = p.shape
    peak = np.argmax(p, axis=1)
    offs = np.arange(-half_window, half_window + 1)
    idx = np.clip(peak[:, None] + offs[None, :], 0, cols - 1)
    w = np.take_along_axis(p, idx, axis=1)
    w = np.clip(w, 0.0, None)
    s = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        pos = (w * idx).sum(axis=1) / s
    contrast = p[np.arange(rows), peak]
    pos[(contrast < min_contrast) | ~(s > 0)] = np.nan
    return pos


def analyze_line_trials(images, orientation: str = "vertical", background=None,
                        px_scale: float = 1.0, half_window: int = 3,
                        min_contrast: float = 5.0) -> LineTrials:
    """Line position of each trial and the spread over trials (figs. 76/83)."""
    imgs = list(images)
    if len(imgs) < 2:
        raise ValueError(f"line trials need at least 2 images, got {len(imgs)}")
    if not px_scale > 0:
        raise ValueError("px_scale must be positive")
    per_row = np.stack([line_profile_positions(im, orientation, background, half_window,
                                               min_contrast) for im in imgs])
    ok_rows = np.isfinite(per_row).sum(axis=1)
    if np.any(ok_rows == 0):
        bad = int(np.argmax(ok_rows == 0))
        raise ValueError(f"trial {bad}: no line found (contrast below {min_contrast})")
    per_row = per_row * px_scale
    pos = np.nanmedian(per_row, axis=1)
    mean = float(pos.mean())
    dev = pos - mean
    return LineTrials(orientation=orientation, positions=pos, per_row=per_row, mean=mean,
                      std=float(pos.std(ddof=1)), peak_to_peak=float(np.ptp(pos)),
                      plus_minus=float(np.abs(dev).max()), deviations=dev)
