"""Sequences as data: frozen dataclasses the engine executes (never string commands).

==================  ======================================================================
ScanSequence        one structured-light scan: pattern set, exposure, frames averaged per
                    pattern, optional HDR exposure list, noise corrections
IntensitySweep      uniform levels 40..210, mean/std of a central ROI (thesis 3.2.3),
                    optionally repeated every ``interval_s`` (random/thermal noise)
VibrationTrials     one-pixel vertical and horizontal lines, 50 trials (thesis 5.3.3)
FocusStack          focus-drive positions, a pattern set (or white) at each (thesis 5.4/5.5)
CalibrationCapture  the pattern set at N board poses: stage positions or user-placed poses
StageSweep          a scan at each stage z (thesis 4.1: +-3 mm in 0.1 mm; 6.3: 0.2 mm/0.01)
StabilitySeries     a scan every ``interval_s`` for ``duration_s`` (thesis 4.2.1: 5 min / 120 min)
DarkFrames          blank projector, N frames averaged per exposure -> dark table (5.3.2)
FlatFieldCapture    uniform light on a uniform target -> per-pixel gain (5.3.2)
==================  ======================================================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..core.patterns import PatternSet

__all__ = ["Sequence", "ScanSequence", "IntensitySweep", "VibrationTrials", "FocusStack",
           "CalibrationCapture", "StageSweep", "StabilitySeries", "DarkFrames",
           "FlatFieldCapture", "SYNC_MODES", "z_positions"]

SYNC_MODES = ("auto", "hardware", "software", "freerun")


def _pos(name: str, v, allow_none: bool = False):
    if v is None and allow_none:
        return None
    x = float(v)
    if not (x > 0 and math.isfinite(x)):
        raise ValueError(f"{name} must be a positive number, got {v!r}")
    return x


def z_positions(center: float, half_range: float, step: float) -> tuple[float, ...]:
    """``center - half_range .. center + half_range`` in ``step`` increments (inclusive)."""
    if not step > 0 or half_range < 0:
        raise ValueError("z_positions needs step > 0 and half_range >= 0")
    n = int(round(2 * half_range / step))
    return tuple(float(center - half_range + k * step) for k in range(n + 1))


@dataclass(frozen=True)
class Sequence:
    label: str = ""
    timeout_s: float | None = None          # overall deadline -> FinishReason.TIMEOUT

    kind = "sequence"

    def __post_init__(self):
        if self.timeout_s is not None:
            _pos("timeout_s", self.timeout_s)

    def frame_count(self) -> int:
        """Camera frames the sequence will take (for progress)."""
        return 0


@dataclass(frozen=True)
class ScanSequence(Sequence):
    patterns: PatternSet | None = None
    exposure_us: float | None = None        # None: the profile's [sync].exposure_us
    averages: int | None = None              # frames averaged per pattern (shot noise);
                                             # None: the profile's [acquisition].averages
    hdr_exposures_us: tuple[float, ...] = ()  # several exposures fused (overrides exposure_us)
    reconstruct: bool = True
    dark_correction: bool = True             # when the engine has a dark table
    flat_field: bool = False                 # when the engine has a flat field
    read_noise_mask: bool = False            # drop pixels the read-noise map flags (needs averages >= 2)
    sync: str = "auto"

    kind = "scan"

    def __post_init__(self):
        super().__post_init__()
        if not isinstance(self.patterns, PatternSet):
            raise ValueError("ScanSequence needs patterns=PatternSet")
        if self.averages is not None and (int(self.averages) != self.averages or self.averages < 1):
            raise ValueError(f"averages must be an integer >= 1, got {self.averages!r}")
        _pos("exposure_us", self.exposure_us, allow_none=True)
        object.__setattr__(self, "hdr_exposures_us",
                           tuple(_pos("hdr exposure", e) for e in self.hdr_exposures_us))
        if self.sync not in SYNC_MODES:
            raise ValueError(f"sync must be one of {SYNC_MODES}, got {self.sync!r}")
        if self.read_noise_mask and self.averages is not None and self.averages < 2:
            raise ValueError("read_noise_mask needs averages >= 2 (thesis: ten frames)")

    @property
    def exposures(self) -> tuple[float | None, ...]:
        return self.hdr_exposures_us or (self.exposure_us,)

    def frame_count(self) -> int:
        return len(self.patterns.frames) * (self.averages or 1) * len(self.exposures)

    def resolved(self, default_averages: int = 1) -> "ScanSequence":
        """This scan with ``averages`` filled in (the engine does it from the profile)."""
        if self.averages is not None:
            return self
        if self.read_noise_mask and default_averages < 2:
            raise ValueError("read_noise_mask needs averages >= 2 (thesis: ten frames)")
        return replace(self, averages=int(default_averages))


@dataclass(frozen=True)
class IntensitySweep(Sequence):
    levels: tuple[int, ...] = tuple(range(40, 211, 10))
    roi: int = 200                           # side of the central square ROI (pixels)
    exposure_us: float | None = None
    averages: int = 1
    repeats: int = 1
    interval_s: float = 0.0

    kind = "intensity_sweep"

    def __post_init__(self):
        super().__post_init__()
        lv = tuple(int(v) for v in self.levels)
        if not lv or min(lv) < 0:
            raise ValueError("levels must be non-empty command values >= 0")
        object.__setattr__(self, "levels", lv)
        if self.roi < 1 or self.averages < 1 or self.repeats < 1 or self.interval_s < 0:
            raise ValueError("roi, averages, repeats must be >= 1 and interval_s >= 0")
        _pos("exposure_us", self.exposure_us, allow_none=True)

    def frame_count(self) -> int:
        return len(self.levels) * self.averages * self.repeats


@dataclass(frozen=True)
class VibrationTrials(Sequence):
    trials: int = 50
    column: int | None = None                # vertical line position (projector px), default centre
    row: int | None = None                   # horizontal line position, default centre
    exposure_us: float | None = None
    interval_s: float = 0.0

    kind = "vibration"

    def __post_init__(self):
        super().__post_init__()
        if self.trials < 2:
            raise ValueError("vibration needs at least 2 trials (thesis: 50)")
        _pos("exposure_us", self.exposure_us, allow_none=True)

    def frame_count(self) -> int:
        return 2 * self.trials


@dataclass(frozen=True)
class FocusStack(Sequence):
    positions: tuple[float, ...] = ()
    patterns: PatternSet | None = None       # None: a white frame per slice
    exposure_us: float | None = None
    averages: int = 1
    settle_s: float = 0.0

    kind = "focus_stack"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "positions", tuple(float(p) for p in self.positions))
        if len(self.positions) < 2:
            raise ValueError("a focus stack needs at least two positions")
        if self.averages < 1 or self.settle_s < 0:
            raise ValueError("averages must be >= 1, settle_s >= 0")

    def frame_count(self) -> int:
        n = len(self.patterns.frames) if self.patterns is not None else 1
        return n * self.averages * len(self.positions)


@dataclass(frozen=True)
class CalibrationCapture(Sequence):
    patterns: PatternSet | None = None
    poses: int = 0                            # user-placed poses (the run pauses before each)
    stage_positions: tuple[float, ...] = ()   # or stage-driven poses
    exposure_us: float | None = None
    averages: int = 1
    prompt: str = "Place the calibration board in pose {k} of {n}, then resume"

    kind = "calibration"

    def __post_init__(self):
        super().__post_init__()
        if not isinstance(self.patterns, PatternSet):
            raise ValueError("CalibrationCapture needs patterns=PatternSet")
        object.__setattr__(self, "stage_positions", tuple(float(z) for z in self.stage_positions))
        if bool(self.poses) == bool(self.stage_positions):
            raise ValueError("give either poses=N (user-placed) or stage_positions=(...)")
        if self.poses < 0 or self.averages < 1:
            raise ValueError("poses must be >= 0 and averages >= 1")

    @property
    def n_poses(self) -> int:
        return self.poses or len(self.stage_positions)

    def frame_count(self) -> int:
        return self.n_poses * len(self.patterns.frames) * self.averages


@dataclass(frozen=True)
class StageSweep(Sequence):
    positions: tuple[float, ...] = ()
    scan: ScanSequence | None = None
    settle_s: float = 0.0
    keep_frames: bool = False                 # keep every scan's frames in the result (memory!)

    kind = "stage_sweep"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "positions", tuple(float(p) for p in self.positions))
        if not self.positions:
            raise ValueError("a stage sweep needs positions (see z_positions)")
        if not isinstance(self.scan, ScanSequence):
            raise ValueError("StageSweep needs scan=ScanSequence")

    def frame_count(self) -> int:
        return len(self.positions) * self.scan.frame_count()


@dataclass(frozen=True)
class StabilitySeries(Sequence):
    scan: ScanSequence | None = None
    interval_s: float = 300.0
    duration_s: float = 7200.0
    keep_frames: bool = False

    kind = "stability"

    def __post_init__(self):
        super().__post_init__()
        if not isinstance(self.scan, ScanSequence):
            raise ValueError("StabilitySeries needs scan=ScanSequence")
        if self.interval_s < 0 or self.duration_s < 0:
            raise ValueError("interval_s and duration_s must be >= 0")

    @property
    def repeats(self) -> int:
        return 1 if self.interval_s == 0 else int(math.floor(self.duration_s / self.interval_s + 1e-9)) + 1

    def frame_count(self) -> int:
        return self.repeats * self.scan.frame_count()


@dataclass(frozen=True)
class DarkFrames(Sequence):
    exposures_us: tuple[float, ...] = ()
    frames: int = 10

    kind = "dark_frames"

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "exposures_us", tuple(_pos("exposure", e) for e in self.exposures_us))
        if not self.exposures_us or self.frames < 1:
            raise ValueError("DarkFrames needs exposures_us and frames >= 1")

    def frame_count(self) -> int:
        return len(self.exposures_us) * self.frames


@dataclass(frozen=True)
class FlatFieldCapture(Sequence):
    exposure_us: float | None = None
    frames: int = 10
    level: int = 255                          # projector command level of the uniform field

    kind = "flat_field"

    def __post_init__(self):
        super().__post_init__()
        if self.frames < 1 or self.level < 1:
            raise ValueError("FlatFieldCapture needs frames >= 1 and level >= 1")

    def frame_count(self) -> int:
        return 2 * self.frames


def uniform_image(width: int, height: int, level: int, dtype=np.uint8) -> np.ndarray:
    return np.full((height, width), level, dtype)
