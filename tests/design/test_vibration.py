"""Vibration diagnostics: eq. 35, accelerometer CSV -> spectrum -> peaks -> pixel error."""
import numpy as np
import pytest

from slgui.core.diagnostics import (G, acceleration_spectrum, displacement_amplitude,
                                    find_vibration_peaks, parse_accelerometer_csv,
                                    pixel_error, summarize_vibration)


def test_eq35_and_thesis_labelling_error():
    f = 257.0
    a = 0.57e-6 * (2 * np.pi * f) ** 2                 # fan 1: 0.57 um displacement
    assert displacement_amplitude(a, f) == pytest.approx(0.57e-6)
    # thesis: the damped projector moves ~0.255 um; at 0.65 um per labelling pixel that
    # is 0.39 pixel, the "39 % error in the labelling of the features"
    assert 100 * pixel_error(0.255e-6, 0.65e-6) == pytest.approx(39.0, abs=0.5)
    with pytest.raises(ValueError, match="frequency"):
        displacement_amplitude(1.0, 0.0)


def _recording(rate=4000.0, seconds=4.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(int(rate * seconds)) / rate
    tones = {30.0: 0.10e-6, 160.0: 0.05e-6, 257.0: 0.57e-6, 465.0: 0.10e-6}  # displacement m
    x = np.zeros_like(t)
    for f, d in tones.items():
        x += d * (2 * np.pi * f) ** 2 * np.sin(2 * np.pi * f * t + rng.uniform(0, 6))
    x += rng.normal(0, 0.01, t.size)
    return t, x, tones


def test_spectrum_peaks_recover_displacements_and_labels():
    t, x, tones = _recording()
    csv = "time [s],az [g]\n" + "\n".join(f"{a:.6f},{b / G:.9f}" for a, b in zip(t, x))
    rec = parse_accelerometer_csv(csv)
    assert rec.rate_hz == pytest.approx(4000.0, rel=1e-6)
    np.testing.assert_allclose(rec.channels["az"], x, atol=1e-6)
    spec = acceleration_spectrum(rec.channels["az"], rec.rate_hz)
    peaks = find_vibration_peaks(spec, labels={"ground": (20, 40), "fan 1": (250, 265)})
    got = {round(p.freq_hz): p for p in peaks}
    for f, d in tones.items():
        p = min(peaks, key=lambda q: abs(q.freq_hz - f))
        assert p.freq_hz == pytest.approx(f, abs=0.3)
        assert p.displacement_m == pytest.approx(d, rel=0.05)
    assert got[257].label == "fan 1" and got[30].label == "ground"
    assert peaks[0].freq_hz == pytest.approx(257, abs=0.3)   # largest displacement first
    s = summarize_vibration(peaks)
    assert s.total_displacement_m == pytest.approx(sum(tones.values()), rel=0.05)
    assert s.labelling_error_pct == pytest.approx(100 * s.total_displacement_m / 0.65e-6)


def test_welch_segments_and_rate_without_time_column():
    _, x, _ = _recording(seconds=8.0, seed=1)
    rec = parse_accelerometer_csv("ax\n" + "\n".join(f"{v:.9f}" for v in x), rate_hz=4000)
    spec = acceleration_spectrum(rec.channels["ax"], rec.rate_hz, segment_s=2.0)
    p = find_vibration_peaks(spec)[0]
    assert p.freq_hz == pytest.approx(257, abs=1.0)
    assert p.displacement_m == pytest.approx(0.57e-6, rel=0.1)


@pytest.mark.parametrize("text,msg", [
    ("t,a\n0,1\n", "header row and data rows|too few"),
    ("a\n" + "1\n" * 40, "sample rate"),
    ("t,a [furlong]\n" + "".join(f"{i},1\n" for i in range(40)), "unknown unit"),
    ("t,a\n" + "".join(f"{i * i},1\n" for i in range(40)), "uniformly"),
    ("t,a\n" + "".join(f"{i},x\n" for i in range(40)), "non-numeric"),
])
def test_bad_csv_raises(text, msg):
    with pytest.raises(ValueError, match=msg):
        parse_accelerometer_csv(text)
