"""Result types of the sequences (returned in ``RunResult.data`` and emitted as events)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["ScanOutput", "IntensityCurve", "VibrationResult", "FocusStackResult",
           "CalibrationPoses", "SweepResult", "StabilityResult"]


@dataclass
class ScanOutput:
    frames: dict                      # pattern name -> frame (raw dtype if untouched, else float32)
    exposures_us: tuple[float, ...]
    averages: int
    mode: str
    result: object = None             # slgui.core.pipeline.ScanResult (None if not reconstructed)
    noise_map: np.ndarray | None = None
    noise_mask: np.ndarray | None = None
    hdr_choice: np.ndarray | None = None
    duration_s: float = 0.0
    frame_rate_hz: float = 0.0        # achieved camera frames per second
    info: dict = field(default_factory=dict)


@dataclass
class IntensityCurve:
    """Camera response to uniform levels (thesis 3.2.3): ROI means per repeat and level."""

    levels: np.ndarray                # (L,) command values
    means: np.ndarray                 # (repeats, L) mean grey level in the ROI
    stds: np.ndarray                  # (repeats, L) spatial std in the ROI
    times_s: np.ndarray               # (repeats,) start time of each repeat since the run began
    roi: tuple[int, int, int, int]    # x, y, w, h

    @property
    def drift(self) -> np.ndarray:
        """Per level: max - min of the ROI mean over the repeats (random/thermal noise)."""
        return self.means.max(axis=0) - self.means.min(axis=0)


@dataclass
class VibrationResult:
    """Line-centre positions per trial (thesis 5.3.3, Figs 76/83)."""

    vertical_x: np.ndarray            # (trials,) sub-pixel column of the vertical line
    horizontal_y: np.ndarray          # (trials,) sub-pixel row of the horizontal line
    column: int
    row: int

    @property
    def horizontal_range_px(self) -> float:
        """Peak-to-peak horizontal motion (the thesis reports +-2 px undamped)."""
        return float(np.ptp(self.vertical_x))

    @property
    def vertical_range_px(self) -> float:
        return float(np.ptp(self.horizontal_y))


@dataclass
class FocusStackResult:
    positions: tuple[float, ...]
    slices: list                      # per position: {name: frame}


@dataclass
class CalibrationPoses:
    poses: list                       # per pose: {name: frame}
    stage_positions: tuple[float, ...] = ()


@dataclass
class SweepResult:
    positions: tuple[float, ...]
    scans: list                       # ScanOutput per position (frames dropped unless kept)


@dataclass
class StabilityResult:
    times_s: list
    scans: list                       # ScanOutput per repetition
    rms_deviation_mm: list            # vs the first scan, over pixels valid in both (thesis 4.2.1)
