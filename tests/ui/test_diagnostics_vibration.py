"""Vibration panel: one-pixel line test on the twin (with injected jitter) and the
accelerometer analysis (spectrum, labelled peaks, eq. 35, pixel error)."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.diagnostics import G
from slgui.ui.diagnostics import VibrationPanel
from slgui.ui.diagnostics.vibration_model import THESIS_BANDS, format_bands, parse_bands


@pytest.fixture
def panel(qtbot, bridge):
    p = VibrationPanel(bridge)
    qtbot.addWidget(p)
    p.resize(1100, 680)
    p.show()
    return p


def _line_test(qtbot, p, trials=12):
    p.trials.trials.setValue(trials)
    p.trials.result = None
    results = []
    p.trials.trialsDone.connect(results.append)
    assert p.trials.start()
    qtbot.waitUntil(lambda: bool(results) or p.banner.kind == "error", timeout=60000)
    assert results, p.banner.text()
    return results[-1]


def test_line_test_shows_injected_twin_vibration(qtbot, panel, bridge):
    engine_runs = []
    bridge.runFinished.connect(engine_runs.append)
    still = _line_test(qtbot, panel)
    assert still["vertical"].positions.size == 12
    assert still["vertical"].plus_minus < 0.2 and still["horizontal"].plus_minus < 0.2
    # the panel's analysis (core.diagnostics on the frames) agrees with the engine's own
    # per-trial line centres
    eng = engine_runs[-1].data
    assert np.allclose(still["vertical"].positions, eng.vertical_x, atol=0.3)
    assert np.allclose(still["horizontal"].positions, eng.horizontal_y, atol=0.3)
    panel.trials.jitter.setValue(2.0)
    assert bridge.bench.twin.jitter_px == 2.0
    shaky = _line_test(qtbot, panel)
    for k in ("vertical", "horizontal"):
        assert shaky[k].plus_minus > 0.5 > still[k].plus_minus
        assert shaky[k].plus_minus == pytest.approx(np.abs(shaky[k].positions
                                                           - shaky[k].positions.mean()).max())
    x, y = panel.trials._curves["vertical"].getData()
    assert np.allclose(y, shaky["vertical"].positions) and list(x) == list(range(1, 13))
    lo, hi = panel.trials._bands["vertical"].getRegion()
    assert hi - lo == pytest.approx(2 * shaky["vertical"].plus_minus)
    assert "±" in panel.trials.summary.text() and panel.banner.kind == "ok"


def test_line_test_bad_input_and_disconnect(qtbot, panel, bridge):
    panel.trials.column.setValue(5000)                 # outside the 256-px projector
    assert panel.trials.start()
    qtbot.waitUntil(lambda: panel.banner.kind == "error", timeout=30000)
    assert "outside" in panel.banner.text()
    with qtbot.waitSignal(bridge.connectedChanged, timeout=10000):
        bridge.disconnect_rig()
    assert not panel.trials.run_button.isEnabled() and not panel.trials.jitter.isEnabled()


def _recording(path, rate=4000.0, seconds=4.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(int(rate * seconds)) / rate
    tones = {30.0: 0.10e-6, 160.0: 0.05e-6, 257.0: 0.57e-6, 465.0: 0.10e-6}  # m
    x = np.zeros_like(t)
    for f, d in tones.items():
        x += d * (2 * np.pi * f) ** 2 * np.sin(2 * np.pi * f * t + rng.uniform(0, 6))
    x += rng.normal(0, 0.01, t.size)
    path.write_text("time [s],az [g],ax [g]\n" + "\n".join(
        f"{a:.6f},{b / G:.9f},{0.5 * b / G:.9f}" for a, b in zip(t, x)))
    return tones


def test_accelerometer_spectrum_peaks_and_pixel_error(qtbot, panel, tmp_path):
    tones = _recording(tmp_path / "acc.csv")
    panel.tabs.setCurrentIndex(1)
    acc = panel.accel
    assert acc.load(str(tmp_path / "acc.csv"))
    qtbot.waitUntil(lambda: acc.analysis is not None or panel.banner.kind == "error",
                    timeout=30000)
    a = acc.analysis
    assert a.channel == "az" and a.recording.rate_hz == pytest.approx(4000.0)
    assert [acc.channel.itemText(i) for i in range(acc.channel.count())] == ["az", "ax"]
    peaks = {round(p.freq_hz): p for p in a.summary.peaks}
    assert set(peaks) == set(int(f) for f in tones)
    for f, d in tones.items():
        assert peaks[int(f)].displacement_m == pytest.approx(d, rel=0.05)
    assert peaks[257].label == "fan 1" and peaks[30].label == "ground"
    total = sum(tones.values())
    assert a.summary.total_displacement_m == pytest.approx(total, rel=0.05)
    assert a.summary.labelling_error_pct == pytest.approx(100 * total / 0.65e-6, rel=0.05)
    assert acc.table.rowCount() == 4 and acc.table.item(0, 0).text() == "fan 1"
    assert len(acc._labels) == 4 and "µm" in acc._labels[0].textItem.toPlainText()
    # a coarser labelling pixel lowers the pixel error; another channel halves it
    acc.pixel.setValue(1.3)
    qtbot.waitUntil(lambda: acc.analysis.summary.labelling_pixel_m == pytest.approx(1.3e-6),
                    timeout=10000)
    assert acc.analysis.summary.pixel_error == pytest.approx(a.summary.pixel_error / 2, rel=0.01)
    acc.channel.setCurrentIndex(1)
    acc.channel.activated.emit(1)
    qtbot.waitUntil(lambda: acc.analysis.channel == "ax", timeout=10000)
    assert acc.analysis.summary.total_displacement_m == pytest.approx(total / 2, rel=0.06)


def test_eq35_calculator_reproduces_the_thesis_labelling_error(qtbot, panel):
    acc = panel.accel
    # 0.1 m/s^2 at 100 Hz -> 0.253 um, about the thesis' damped projector (0.255 um):
    # over the 0.65 um labelling pixel, 0.39 px = the thesis' 39 % labelling error
    acc.calc_a.setValue(0.1)
    acc.calc_f.setValue(100.0)
    txt = acc.calc_out.text()
    assert "0.2533 µm" in txt and "0.39" in txt and "39 %" in txt
    acc.calc_f.setValue(200.0)
    assert "0.06333 µm" in acc.calc_out.text()


def test_bad_recordings_and_labels(qtbot, panel, tmp_path):
    acc = panel.accel
    bad = tmp_path / "bad.csv"
    bad.write_text("a\n" + "1\n" * 40)
    assert acc.load(str(bad))
    qtbot.waitUntil(lambda: panel.banner.kind == "error", timeout=10000)
    assert "sample rate" in panel.banner.text()
    acc.rate.setValue(1000.0)                          # now the rate is known
    qtbot.waitUntil(lambda: acc.analysis is not None, timeout=10000)
    assert not acc.load(str(tmp_path / "missing.csv"))
    assert "cannot read" in panel.banner.text()
    acc.bands.setText("ground twenty")
    acc.bands.editingFinished.emit()
    assert panel.banner.kind == "error" and "NAME LOW-HIGH" in panel.banner.text()
    assert parse_bands(format_bands(THESIS_BANDS)) == THESIS_BANDS
    with pytest.raises(ValueError, match="empty"):
        parse_bands("fan 300-200")
