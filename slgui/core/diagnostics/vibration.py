"""Vibration diagnostics: accelerometer spectrum, displacement (eq. 35), pixel error.

Thesis section 5.3.3: an accelerometer on the projector shows ground vibration at
20-40 Hz and fan peaks (160, 257, 325, 370, 465 Hz). A sinusoidal vibration of
acceleration amplitude ``a`` (m/s^2) at frequency ``f`` (Hz) has displacement amplitude
``dx = a / (2 pi f)^2`` (eq. 35); divided by the projector's labelling pixel on the part
(0.65 um for the micro rig, eq. 27) it is the labelling error in projector pixels.

:func:`parse_accelerometer_csv` reads the text of a recording (no file I/O here: callers
read the file), :func:`acceleration_spectrum` gives the single-sided amplitude spectrum
with a flat-top-corrected Hann window, :func:`find_vibration_peaks` labels its peaks with
displacement and pixel error.
"""
from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

__all__ = ["G", "displacement_amplitude", "pixel_error", "AccelRecording",
           "parse_accelerometer_csv", "Spectrum", "acceleration_spectrum", "VibrationPeak",
           "find_vibration_peaks", "VibrationSummary", "summarize_vibration"]

G = 9.80665  # m/s^2 per g

_UNIT_SCALE = {"m/s^2": 1.0, "m/s2": 1.0, "m/s²": 1.0, "g": G, "mg": G * 1e-3,
               "mm/s^2": 1e-3, "mm/s2": 1e-3}


def displacement_amplitude(accel_ms2, freq_hz):
    """Eq. 35: displacement amplitude ``a / (2 pi f)^2`` in metres (arrays broadcast)."""
    a = np.asarray(accel_ms2, dtype=np.float64)
    f = np.asarray(freq_hz, dtype=np.float64)
    if np.any(f <= 0) or not np.all(np.isfinite(f)):
        raise ValueError("vibration frequency must be positive and finite")
    out = np.abs(a) / (2 * np.pi * f) ** 2
    return float(out) if out.ndim == 0 else out


def pixel_error(displacement_m, labelling_pixel_m: float):
    """Displacement as a fraction of the projector's labelling pixel on the part."""
    if not labelling_pixel_m > 0:
        raise ValueError(f"labelling pixel must be positive, got {labelling_pixel_m!r}")
    out = np.asarray(displacement_m, dtype=np.float64) / labelling_pixel_m
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class AccelRecording:
    """Uniformly sampled acceleration, m/s^2 per channel."""

    rate_hz: float
    channels: dict[str, np.ndarray]

    @property
    def duration_s(self) -> float:
        n = len(next(iter(self.channels.values())))
        return n / self.rate_hz


def _unit_of(header: str) -> tuple[str, float]:
    m = re.search(r"[\[(]\s*([^\])]+?)\s*[\])]\s*$", header)
    if not m:
        return header.strip(), 1.0
    unit = m.group(1).strip().lower().replace(" ", "")
    if unit not in _UNIT_SCALE:
        raise ValueError(f"accelerometer CSV: unknown unit {m.group(1)!r} in column "
                         f"{header!r} (use m/s^2, g or mg)")
    return header[: m.start()].strip(), _UNIT_SCALE[unit]


def parse_accelerometer_csv(text: str, rate_hz: float | None = None) -> AccelRecording:
    """Parse an accelerometer recording.

    Layout: a header row, then numbers. If the first column is named ``t``/``time``
    (seconds; ``[ms]`` accepted) the sample rate comes from it (it must be uniform within
    1 %), otherwise ``rate_hz`` must be given. Other columns are acceleration channels;
    a unit in brackets (``ax [g]``, ``z (m/s^2)``, ``mg``) converts to m/s^2 (default).
    Comment lines starting with ``#`` are skipped.
    """
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if len(lines) < 2:
        raise ValueError("accelerometer CSV: needs a header row and data rows")
    delim = next((d for d in (",", ";", "\t") if d in lines[0]), None)
    if delim is None:
        rows = [ln.split() for ln in lines]
    else:
        rows = list(csv.reader(io.StringIO("\n".join(lines)), delimiter=delim))
    header = [h.strip() for h in rows[0]]
    try:
        data = np.array([[float(x) for x in r if x.strip() != ""] for r in rows[1:]])
    except ValueError as e:
        raise ValueError(f"accelerometer CSV: non-numeric value ({e})") from None
    if data.ndim != 2 or data.shape[1] != len(header):
        raise ValueError(f"accelerometer CSV: rows must have {len(header)} values like the header")
    if data.shape[0] < 16:
        raise ValueError(f"accelerometer CSV: {data.shape[0]} samples are too few for a spectrum")
    if not np.isfinite(data).all():
        raise ValueError("accelerometer CSV: contains NaN or infinite values")
    first, tscale = header[0], 1.0
    name0 = re.sub(r"[\[(].*$", "", first).strip().lower()
    channels: dict[str, np.ndarray] = {}
    start = 0
    if name0 in ("t", "time", "time_s", "seconds"):
        if re.search(r"[\[(]\s*ms\s*[\])]", first):
            tscale = 1e-3
        t = data[:, 0] * tscale
        dt = np.diff(t)
        if np.any(dt <= 0):
            raise ValueError("accelerometer CSV: time column must increase")
        med = float(np.median(dt))
        if np.max(np.abs(dt - med)) > 0.01 * med:
            raise ValueError("accelerometer CSV: time column is not uniformly sampled")
        rate = 1.0 / med
        start = 1
    else:
        if rate_hz is None or not rate_hz > 0:
            raise ValueError("accelerometer CSV has no time column: give the sample rate")
        rate = float(rate_hz)
    for j in range(start, len(header)):
        name, scale = _unit_of(header[j])
        channels[name or f"ch{j}"] = data[:, j] * scale
    if not channels:
        raise ValueError("accelerometer CSV: no acceleration column")
    return AccelRecording(rate_hz=rate, channels=channels)


@dataclass(frozen=True)
class Spectrum:
    freq_hz: np.ndarray
    amplitude: np.ndarray      # single-sided peak amplitude, m/s^2


def acceleration_spectrum(samples, rate_hz: float, segment_s: float | None = None) -> Spectrum:
    """Single-sided amplitude spectrum (peak units) of an acceleration signal.

    A Hann window with coherent-gain correction makes a sinusoid of amplitude ``A``
    read ``A`` at its bin; with ``segment_s`` the spectra of half-overlapping segments
    are averaged in power (Welch) to lower the noise floor of long recordings.
    """
    x = np.asarray(samples, dtype=np.float64).ravel()
    if not rate_hz > 0:
        raise ValueError("sample rate must be positive")
    if x.size < 16:
        raise ValueError(f"{x.size} samples are too few for a spectrum")
    nper = x.size if segment_s is None else int(min(x.size, max(16, round(segment_s * rate_hz))))
    win = signal.get_window("hann", nper)
    f, pxx = signal.welch(x - x.mean(), fs=rate_hz, window=win, nperseg=nper,
                          noverlap=nper // 2 if nper < x.size else 0, scaling="spectrum",
                          detrend=False)
    # 'spectrum' scaling gives the RMS^2 of a sinusoid at its bin; peak = sqrt(2 * that)
    amp = np.sqrt(2.0 * pxx)
    return Spectrum(freq_hz=f, amplitude=amp)


@dataclass(frozen=True)
class VibrationPeak:
    freq_hz: float
    accel_ms2: float
    displacement_m: float       # eq. 35
    pixel_error: float          # displacement / labelling pixel
    label: str = ""


def _interp_peak(f: np.ndarray, a: np.ndarray, i: int) -> tuple[float, float]:
    """Parabolic interpolation of a spectral peak on the log amplitude."""
    if 0 < i < len(a) - 1 and a[i - 1] > 0 and a[i + 1] > 0 and a[i] > 0:
        l0, l1, l2 = np.log(a[i - 1]), np.log(a[i]), np.log(a[i + 1])
        den = l0 - 2 * l1 + l2
        if den < 0:
            d = 0.5 * (l0 - l2) / den
            df = f[1] - f[0]
            return float(f[i] + d * df), float(np.exp(l1 - 0.25 * (l0 - l2) * d))
    return float(f[i]), float(a[i])


def find_vibration_peaks(spec: Spectrum, labelling_pixel_m: float = 0.65e-6,
                         min_freq_hz: float = 1.0, snr: float = 8.0,
                         rel_height: float = 1e-3, max_peaks: int = 10,
                         labels: dict | None = None) -> list[VibrationPeak]:
    """Peaks of an acceleration spectrum with displacement (eq. 35) and pixel error.

    A peak must stand ``snr`` times above the spectrum's median (the noise floor) and
    above ``rel_height`` of the largest amplitude (above ``min_freq_hz``); a threshold
    relative to the largest acceleration alone would drop the low-frequency peaks that
    dominate displacement. ``labels`` maps a name to a ``(fmin, fmax)``
    band (e.g. ``{"ground": (20, 40), "fan 1": (250, 265)}``) to name the peaks. Sorted by
    displacement, largest first (the low-frequency peaks dominate displacement).
    """
    f, a = spec.freq_hz, spec.amplitude
    sel = f >= min_freq_hz
    if not sel.any():
        raise ValueError("spectrum has no bins above the minimum frequency")
    idx0 = int(np.argmax(sel))
    fa, aa = f[idx0:], a[idx0:]
    top = float(aa.max())
    if top <= 0:
        return []
    floor = float(np.median(aa))
    thr = max(rel_height * top, snr * floor)
    peaks, _ = signal.find_peaks(aa, height=thr, prominence=0.5 * thr)
    out = []
    for i in peaks:
        fp, ap = _interp_peak(fa, aa, int(i))
        dx = displacement_amplitude(ap, fp)
        name = ""
        for lab, (lo, hi) in (labels or {}).items():
            if lo <= fp <= hi:
                name = lab
                break
        out.append(VibrationPeak(freq_hz=fp, accel_ms2=ap, displacement_m=dx,
                                 pixel_error=pixel_error(dx, labelling_pixel_m), label=name))
    out.sort(key=lambda p: p.displacement_m, reverse=True)
    return out[:max_peaks]


@dataclass(frozen=True)
class VibrationSummary:
    peaks: list[VibrationPeak]
    total_displacement_m: float     # worst case: the peak displacements add up
    pixel_error: float              # total displacement in labelling pixels
    labelling_error_pct: float      # the same as a percentage of one labelling pixel
    labelling_pixel_m: float = field(default=0.65e-6)


def summarize_vibration(peaks: list[VibrationPeak],
                        labelling_pixel_m: float = 0.65e-6) -> VibrationSummary:
    """Worst-case combination: all peak displacement amplitudes in phase."""
    total = float(sum(p.displacement_m for p in peaks))
    px = pixel_error(total, labelling_pixel_m)
    return VibrationSummary(peaks=list(peaks), total_displacement_m=total, pixel_error=px,
                            labelling_error_pct=100.0 * px,
                            labelling_pixel_m=labelling_pixel_m)
