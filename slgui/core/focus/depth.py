"""Depth from focus: per-pixel sub-slice index of best focus (thesis 1.2.1, Appendix A).

The index is the fractional slice of :func:`select_focus` (argmax of the focus measure
with a Gaussian fit through the peak and its two neighbours, Nayar's interpolation);
with the focus-drive positions of the slices it becomes a height by linear interpolation.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .fuse import FocusSelection, select_focus

__all__ = ["FocusDepth", "depth_from_focus", "index_to_position"]


@dataclass(frozen=True, eq=False)
class FocusDepth:
    """``index`` (float32, sub-slice), ``depth`` (focus-drive units, or the index when no
    positions were given), ``confidence`` (reliability in [0, 1]) and the selection."""

    index: np.ndarray
    depth: np.ndarray
    confidence: np.ndarray
    selection: FocusSelection


def index_to_position(index: np.ndarray, positions: Sequence[float]) -> np.ndarray:
    """Map fractional slice indices to focus-drive positions (linear between slices)."""
    pos = np.asarray(positions, dtype=np.float64).ravel()
    if pos.size < 2 or not np.isfinite(pos).all():
        raise ValueError("focus positions must be at least 2 finite values")
    d = np.diff(pos)
    if not ((d > 0).all() or (d < 0).all()):
        raise ValueError("focus positions must be strictly monotonic")
    idx = np.asarray(index, dtype=np.float64)
    return np.interp(idx, np.arange(pos.size), pos).astype(np.float32)


def depth_from_focus(levels, positions: Sequence[float] | None = None, measure: str = "nglv",
                     window: int = 9, median: int = 5, min_reliability: float | None = None,
                     halo_ratio: float = 0.4, **kw) -> FocusDepth:
    """Depth-from-focus map of a stack (see :func:`select_focus` for the arguments; the
    halo rejection is stricter than for fusion: a depth map must not follow defocus halos)."""
    sel = select_focus(levels, measure=measure, window=window, median=median,
                       min_reliability=min_reliability, halo_ratio=halo_ratio, **kw)
    if positions is not None:
        if len(positions) != sel.n_slices:
            raise ValueError(f"{len(positions)} focus positions for {sel.n_slices} slices")
        depth = index_to_position(sel.index, positions)
    else:
        depth = sel.index
    return FocusDepth(index=sel.index, depth=depth, confidence=sel.reliability, selection=sel)
