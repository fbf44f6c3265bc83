"""Qt-free glue of the intensity-LUT panel: engine sequences in, library analyses out.

The engine's :class:`~slgui.engine.sequences.IntensitySweep` projects uniform command
levels; the panel keeps the central ROI of every raw frame (a :class:`FrameTap` reduced by
:func:`roi_reducer`) so the library's :func:`~slgui.core.calibration.measure_response`
sees real pixels (saturation is judged per pixel, thesis 3.2.1). A verification sweep
projects the LUT-encoded commands of evenly spaced *desired* levels, so its response is
indexed by desired level (thesis Figs 25-26).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...core.calibration.intensity import (IntensityCalibration, LinearityCheck, ResponseCurve,
                                           drift_analysis, measure_response, roi_slices)
from ...core.patterns.lut import IntensityLUT
from ...engine.sequences import IntensitySweep

__all__ = ["SweepRequest", "sweep_levels", "roi_reducer", "curves_from_frames",
           "IntensityState", "lut_for"]


def sweep_levels(lo: int, hi: int, step: int) -> tuple[int, ...]:
    """``lo..hi`` every ``step`` levels, ``hi`` always included."""
    lo, hi, step = int(lo), int(hi), int(step)
    if step < 1:
        raise ValueError(f"sweep step must be >= 1 level, got {step}")
    if hi - lo < 2:
        raise ValueError(f"sweep range {lo}..{hi} is too small: at least 3 levels are needed")
    lv = list(range(lo, hi + 1, step))
    if lv[-1] != hi:
        lv.append(hi)
    if len(lv) < 3:
        raise ValueError(f"sweep {lo}..{hi} in steps of {step} gives {len(lv)} levels; "
                         "at least 3 are needed")
    return tuple(lv)


@dataclass(frozen=True)
class SweepRequest:
    """What one run measures: the commands projected and the levels they stand for."""

    commands: tuple[int, ...]           # projector command values, in order
    levels: tuple[int, ...]             # what each command means (= commands, or desired)
    roi: int = 200
    averages: int = 1
    repeats: int = 1
    interval_s: float = 0.0
    exposure_us: float | None = None
    purpose: str = "response"           # response | verify | drift

    def sequence(self) -> IntensitySweep:
        return IntensitySweep(levels=self.commands, roi=self.roi, exposure_us=self.exposure_us,
                              averages=self.averages, repeats=self.repeats,
                              interval_s=self.interval_s, label=f"intensity {self.purpose}")


def roi_reducer(side: int):
    """Frame -> copy of its central ``side x side`` ROI (runs on the engine thread)."""
    def reduce(_name: str, image):
        sy, sx = roi_slices(np.shape(image), (side, side))
        return np.array(image[sy, sx], copy=True)
    return reduce


def curves_from_frames(req: SweepRequest, crops: list, sensor_max: float,
                       projector_max: int) -> list[ResponseCurve]:
    """One :class:`ResponseCurve` per repeat from the run's ROI crops (acquisition order:
    repeat, level, average)."""
    n_lv, n_av = len(req.commands), req.averages
    per = n_lv * n_av
    if len(crops) < per:
        raise ValueError(f"the sweep delivered {len(crops)} frames; {per} are needed per repeat")
    curves = []
    for r in range(len(crops) // per):
        block = crops[r * per:(r + 1) * per]
        by_level: dict[int, list] = {}
        for j, lv in enumerate(req.levels):
            by_level.setdefault(int(lv), []).extend(block[j * n_av:(j + 1) * n_av])
        big = max(np.shape(block[0]))
        curves.append(measure_response(by_level, roi=(big, big), sensor_max=sensor_max,
                                       projector_max=projector_max))
    return curves


def lut_for(cal: IntensityCalibration, kind: str, linear_range: tuple[float, float]) -> IntensityLUT:
    """The LUT of ``kind``; ``linear`` uses the range the user chose (thesis Figs 24-25)."""
    if kind == "linear":
        lo, hi = float(linear_range[0]), float(linear_range[1])
        if not hi > lo:
            raise ValueError(f"linear range {lo:g}..{hi:g} is empty: 'to' must exceed 'from'")
        mx = cal.curve.projector_max
        bits = int(round(np.log2(mx + 1)))
        return IntensityLUT(kind="linear", lo=lo, hi=hi, bit_depth=bits)
    return cal.lut(kind)


@dataclass
class IntensityState:
    """Everything the panel measured so far (kept across runs)."""

    curve: ResponseCurve | None = None
    calibration: IntensityCalibration | None = None
    raw_check: LinearityCheck | None = None     # the response's own linearity (no LUT)
    lut: IntensityLUT | None = None
    lut_kind: str = "table"
    lut_source: str = ""                # "measured" or a file path
    verify_curve: ResponseCurve | None = None
    check: LinearityCheck | None = None
    drift_times_min: list = field(default_factory=list)
    drift_curves: list = field(default_factory=list)
    drift_report: object = None

    def verify_request(self, step: int, roi: int, averages: int,
                       exposure_us: float | None) -> SweepRequest:
        """Desired levels 0..max every ``step``, projected through the current LUT."""
        if self.lut is None:
            raise ValueError("no LUT yet: measure the response (or load a LUT file) first")
        mx = self.lut.max_level
        desired = sweep_levels(0, mx, step)
        cmds = tuple(int(c) for c in self.lut.encode(np.asarray(desired) / mx))
        return SweepRequest(commands=cmds, levels=desired, roi=roi, averages=averages,
                            exposure_us=exposure_us, purpose="verify")

    def add_drift(self, times_min, curves, levels) -> object:
        """Append repeated sweeps (times in minutes since the first drift sweep); analyse
        once three or more exist (thesis Figs 27-28)."""
        for t, c in zip(times_min, curves):
            t = float(t)
            if self.drift_times_min and t <= self.drift_times_min[-1]:
                raise ValueError("drift sweep times must increase")
            self.drift_times_min.append(t)
            self.drift_curves.append(c)
        if len(self.drift_curves) >= 3:
            self.drift_report = drift_analysis(self.drift_times_min, self.drift_curves, levels)
        return self.drift_report

    def reset_drift(self) -> None:
        self.drift_times_min, self.drift_curves, self.drift_report = [], [], None

    def metadata(self) -> dict:
        """What a saved LUT file records about how it was made."""
        meta = {"kind": self.lut_kind}
        if self.calibration is not None:
            meta["analysis"] = self.calibration.to_dict()
        if self.check is not None:
            meta["verify"] = self.check.to_dict()
        if self.drift_report is not None:
            meta["drift"] = self.drift_report.to_dict()
        return meta
