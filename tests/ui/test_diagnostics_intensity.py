"""Intensity-LUT panel on the twin: sweep -> analysis -> LUT -> verify -> save/apply -> drift."""
from __future__ import annotations

import json

import numpy as np
import pytest
from PySide6.QtCore import Qt

from slgui.io.lutfile import load_lut
from slgui.ui.diagnostics import IntensityPanel


@pytest.fixture
def panel(qtbot, bridge):
    p = IntensityPanel(bridge)
    qtbot.addWidget(p)
    p.resize(1100, 720)
    p.show()
    p.step.setValue(5)
    p.roi.setValue(60)
    return p


def _measure(qtbot, p):
    assert p.measure()
    qtbot.waitUntil(lambda: p.state.calibration is not None or p.banner.kind == "error",
                    timeout=60000)
    assert p.banner.kind != "error", p.banner.text()
    qtbot.waitUntil(lambda: p.measure_button.isEnabled(), timeout=10000)
    return p.state.calibration


def test_sweep_analysis_plots_and_lut(qtbot, panel):
    cal = _measure(qtbot, panel)
    # the twin's projector has gamma 2.2 (slgui.sim.response)
    assert cal.gamma == pytest.approx(2.2, abs=0.25)
    assert cal.curve.levels[0] == 0 and cal.curve.levels[-1] == 255
    assert np.all(np.diff(cal.curve.mean[cal.curve.levels >= cal.usable[0]]) > -1.0)
    # the plots show the curve, the fit and the chosen linear range
    x, y = panel.plots._resp_pts.getData()
    assert len(x) == cal.curve.levels.size and np.allclose(y, cal.curve.mean)
    assert panel.plots._fit.getData()[0].size > 0
    assert panel.plots.region.getRegion() == pytest.approx(cal.linear)
    assert (panel.lin_lo.value(), panel.lin_hi.value()) == pytest.approx(cal.linear, abs=0.05)
    # the response is far from linear without a LUT (gamma), a table LUT exists
    assert panel.state.raw_check.max_abs > 10
    assert panel.state.lut is not None and panel.state.lut.kind == "table"
    assert "gamma" in panel.summary.text()


def test_verify_with_lut_within_thesis_band(qtbot, panel):
    _measure(qtbot, panel)
    assert panel.verify_button.isEnabled()
    assert panel.verify()
    qtbot.waitUntil(lambda: panel.state.check is not None or panel.banner.kind == "error",
                    timeout=60000)
    chk = panel.state.check
    assert chk.tol == 2.5 and chk.ok and chk.max_abs <= 2.5, chk.to_dict()
    assert chk.max_abs < panel.state.raw_check.max_abs / 5
    assert panel.banner.kind == "ok" and "within" in panel.banner.text()
    xs, ys = panel.plots._err_lut.getData()
    assert np.allclose(ys, chk.residual)
    assert panel.plots._band.getRegion() == pytest.approx((-2.5, 2.5))


def test_dragging_the_range_makes_a_linear_lut(qtbot, panel):
    _measure(qtbot, panel)
    changed = []
    panel.lutChanged.connect(changed.append)
    panel.plots.region.setRegion((60.0, 200.0))
    panel.plots._region_moved()                        # what a mouse release emits
    assert panel.kind.currentText() == "linear"
    lut = panel.state.lut
    assert (lut.kind, lut.lo, lut.hi) == ("linear", 60.0, 200.0)
    assert changed and changed[-1] is lut
    panel.lin_hi.setValue(180.0)                       # typing moves the band too
    assert panel.state.lut.hi == 180.0
    assert panel.plots.region.getRegion()[1] == pytest.approx(180.0)
    panel.lin_hi.setValue(50.0)                        # empty range: error, LUT kept
    assert panel.banner.kind == "error" and "empty" in panel.banner.text()
    assert panel.state.lut.hi == 180.0


def test_save_load_apply(qtbot, panel, bridge, tmp_path):
    _measure(qtbot, panel)
    path = tmp_path / "lut.json"
    assert panel.save_lut(str(path))
    lut, meta = load_lut(path)
    assert lut.kind == "table" and np.allclose(lut.table, panel.state.lut.table, atol=1e-3)
    assert meta["analysis"]["gamma"]["gamma"] == pytest.approx(panel.state.calibration.gamma,
                                                               abs=1e-3)
    other = IntensityPanel(bridge)
    qtbot.addWidget(other)
    assert not other.apply_button.isEnabled()
    assert other.load_lut(str(path))
    assert other.apply_button.isEnabled()
    with qtbot.waitSignal(other.lutApplied, timeout=1000) as sig:
        other.apply_button.click()
    assert sig.args[0] is other.state.lut and other.applied_lut is other.state.lut
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "nope"}))
    assert not other.load_lut(str(bad))
    assert other.banner.kind == "error" and "not an slgui intensity-LUT" in other.banner.text()


def test_noise_series_accumulates_over_runs(qtbot, panel):
    _measure(qtbot, panel)
    panel.repeats.setValue(2)
    panel.interval.setValue(0.05)
    assert panel.start_drift()
    qtbot.waitUntil(lambda: len(panel.state.drift_curves) == 2, timeout=60000)
    assert panel.state.drift_report is None           # three sweeps are needed
    qtbot.waitUntil(lambda: panel.drift_button.isEnabled(), timeout=10000)
    assert panel.start_drift()
    qtbot.waitUntil(lambda: panel.state.drift_report is not None, timeout=60000)
    rep = panel.state.drift_report
    assert len(panel.state.drift_curves) == 4
    assert np.all(np.diff(panel.state.drift_times_min) > 0)
    lo, hi = int(round(panel.lin_lo.value())), int(round(panel.lin_hi.value()))
    assert rep.levels == (lo, hi)
    assert rep.error.shape == (2, 4) and np.all(rep.peak < 1.0)   # twin: random noise only
    assert len(panel.plots._drift_items) == 2
    panel.reset_drift()
    assert not panel.state.drift_curves and not panel.plots._drift_items


def test_cancel_and_refusals(qtbot, panel, bridge):
    panel.step.setValue(1)
    panel.averages.setValue(3)
    assert panel.measure()
    panel.run.cancel()
    qtbot.waitUntil(lambda: not panel.run.running, timeout=30000)
    assert panel.banner.kind == "warn" and "canceled" in panel.banner.text()
    assert panel.state.calibration is None
    panel.hi.setValue(300)                             # beyond the 8-bit projector
    assert not panel.measure()
    assert panel.banner.kind == "error" and "maximum is 255" in panel.banner.text()
    panel.hi.setValue(1)
    assert not panel.measure() and "at least 3 levels" in panel.banner.text()
    assert not panel.verify() and "no LUT" in panel.banner.text()


def test_disconnected_rig_disables_runs(qtbot, panel, bridge):
    assert panel.measure_button.isEnabled()
    with qtbot.waitSignal(bridge.connectedChanged, timeout=10000):
        bridge.disconnect_rig()
    assert not panel.measure_button.isEnabled() and not panel.drift_button.isEnabled()


def test_keyboard_shortcut_is_scoped_to_the_panel(qtbot, bridge):
    """Two panels in one window (as the main window's tabs) both use F8: the key runs the
    panel holding the focus only."""
    from PySide6.QtWidgets import QHBoxLayout, QWidget

    from slgui.ui.diagnostics import VibrationPanel

    win = QWidget()
    qtbot.addWidget(win)
    lay = QHBoxLayout(win)
    panel, other = IntensityPanel(bridge), VibrationPanel(bridge)
    lay.addWidget(panel)
    lay.addWidget(other)
    win.resize(1600, 700)
    win.show()
    panel.step.setValue(15)
    panel.roi.setValue(40)
    started = []
    other.trials.run.runningChanged.connect(started.append)
    with qtbot.waitActive(win, timeout=5000):
        win.activateWindow()
    panel.lo.setFocus()
    qtbot.keyClick(panel.lo, Qt.Key.Key_F8)
    qtbot.waitUntil(lambda: panel.state.calibration is not None, timeout=30000)
    assert not started                                 # the vibration panel stayed idle
    assert "(F8)" in panel.measure_button.toolTip()
