"""Qt-free glue of the vibration panel: line-trial frames and accelerometer recordings.

Line trials (thesis 5.3.3, Figs 76/83): the engine's :class:`VibrationTrials` projects a
one-pixel vertical and horizontal line per trial. :class:`LineBand` keeps, on the engine
thread, a fixed band of each frame around the line (found in that orientation's first
frame), so the library's :func:`~slgui.core.diagnostics.analyze_line_trials` sees the real
pixels without the panel holding 2 x N full frames; positions are shifted back to full-frame
camera pixels.

Accelerometer recordings: CSV text -> :func:`parse_accelerometer_csv` -> spectrum ->
labelled peaks with displacement (eq. 35) and projector-pixel error -> worst-case summary.
"""
from __future__ import annotations

import re
import threading
from dataclasses import dataclass, replace

import numpy as np

from ...core.diagnostics import (AccelRecording, LineTrials, Spectrum, VibrationSummary,
                                 acceleration_spectrum, analyze_line_trials,
                                 find_vibration_peaks, parse_accelerometer_csv,
                                 summarize_vibration)

__all__ = ["LineBand", "line_trials_from_band", "THESIS_BANDS", "parse_bands", "format_bands",
           "AccelAnalysis", "analyse_recording", "set_twin_jitter", "twin_jitter"]

#: frequency bands of thesis 5.3.3 (ground vibration, projector fan peaks), Hz
THESIS_BANDS = {"ground": (20.0, 40.0), "fan 1": (250.0, 265.0), "fan 2": (155.0, 165.0),
                "fan 3": (320.0, 330.0), "fan 4": (365.0, 375.0), "fan 5": (460.0, 470.0)}


class LineBand:
    """FrameTap reducer: ``(orientation, band offset, band crop)`` per line frame.

    The band spans ``half`` pixels either side of the line's brightest column (vertical
    line) or row (horizontal line) in the first frame of that orientation.
    """

    def __init__(self, half: int = 24):
        self.half = int(half)
        self._centre: dict[str, int] = {}
        self._lock = threading.Lock()

    def __call__(self, name: str, image):
        orient = "vertical" if name == "vline" else "horizontal"
        a = np.asarray(image)
        axis_len = a.shape[1] if orient == "vertical" else a.shape[0]
        with self._lock:
            c = self._centre.get(orient)
            if c is None:
                prof = a.astype(np.float64).sum(axis=0 if orient == "vertical" else 1)
                c = self._centre[orient] = int(np.argmax(prof))
        lo = max(0, min(c - self.half, axis_len - 2 * self.half - 1))
        hi = min(axis_len, lo + 2 * self.half + 1)
        crop = a[:, lo:hi] if orient == "vertical" else a[lo:hi, :]
        return orient, lo, np.array(crop, copy=True)


def line_trials_from_band(items: list) -> dict[str, LineTrials]:
    """``{"vertical": LineTrials, "horizontal": LineTrials}`` in full-frame camera pixels."""
    out = {}
    for orient in ("vertical", "horizontal"):
        got = [(off, crop) for _n, (o, off, crop) in items if o == orient]
        if len(got) < 2:
            raise ValueError(f"{len(got)} {orient}-line frames: at least 2 trials are needed")
        off = got[0][0]
        lt = analyze_line_trials([c for _o, c in got], orientation=orient)
        out[orient] = replace(lt, positions=lt.positions + off, per_row=lt.per_row + off,
                              mean=lt.mean + off)
    return out


_BAND = re.compile(r"^\s*(.+?)\s*[:=]?\s*(\d+(?:\.\d*)?)\s*-\s*(\d+(?:\.\d*)?)\s*(?:hz)?\s*$",
                   re.IGNORECASE)


def parse_bands(text: str) -> dict[str, tuple[float, float]]:
    """``"ground 20-40; fan 1 250-265"`` -> ``{"ground": (20, 40), "fan 1": (250, 265)}``."""
    out = {}
    for part in filter(None, (p.strip() for p in re.split(r"[;\n]", text or ""))):
        m = _BAND.match(part)
        if not m:
            raise ValueError(f"peak label {part!r}: write NAME LOW-HIGH (Hz), e.g. 'fan 1 250-265'")
        lo, hi = float(m.group(2)), float(m.group(3))
        if not hi > lo:
            raise ValueError(f"peak label {m.group(1)!r}: band {lo:g}-{hi:g} Hz is empty")
        out[m.group(1)] = (lo, hi)
    return out


def format_bands(bands: dict) -> str:
    return "; ".join(f"{k} {lo:g}-{hi:g}" for k, (lo, hi) in bands.items())


@dataclass(frozen=True)
class AccelAnalysis:
    recording: AccelRecording
    channel: str
    spectrum: Spectrum
    summary: VibrationSummary


def analyse_recording(text: str, channel: str | None = None, rate_hz: float | None = None,
                      segment_s: float | None = None, labelling_pixel_mm: float = 0.65e-3,
                      snr: float = 8.0, bands: dict | None = None,
                      max_peaks: int = 10) -> AccelAnalysis:
    """Parse, transform and label one channel of an accelerometer CSV (see module doc)."""
    rec = parse_accelerometer_csv(text, rate_hz=rate_hz)
    if channel is None or channel not in rec.channels:
        if channel:
            raise ValueError(f"channel {channel!r} not in the recording "
                             f"({', '.join(rec.channels)})")
        channel = next(iter(rec.channels))
    spec = acceleration_spectrum(rec.channels[channel], rec.rate_hz,
                                 segment_s=segment_s or None)
    px_m = float(labelling_pixel_mm) * 1e-3
    peaks = find_vibration_peaks(spec, labelling_pixel_m=px_m, snr=snr, labels=bands,
                                 max_peaks=max_peaks)
    return AccelAnalysis(rec, channel, spec, summarize_vibration(peaks, labelling_pixel_m=px_m))


def twin_jitter(bench) -> float:
    return float(getattr(bench.twin, "jitter_px", 0.0))


def set_twin_jitter(bench, jitter_px: float) -> None:
    """Inject vibration into a twin bench: per-frame pattern shift, uniform ±px."""
    j = float(jitter_px)
    if not j >= 0:
        raise ValueError(f"jitter must be >= 0 projector px, got {jitter_px!r}")
    with bench.lock:
        if twin_jitter(bench) != j:
            bench.twin = bench.twin.with_(jitter_px=j)
