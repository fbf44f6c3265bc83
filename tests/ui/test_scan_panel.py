"""Scan panel: preset parameters (irrelevant ones greyed), units, HDR list, timing modes the
rig cannot do greyed out, validation messages, settings round trip."""
from __future__ import annotations

import dataclasses

import pytest

from slgui.ui.scan_panel import ScanPanel, parse_list

from .conftest import close_window, open_window, small_profile


def test_parse_list():
    assert parse_list("1, 8; 64", "fringes") == (1.0, 8.0, 64.0)
    with pytest.raises(ValueError, match="fringes"):
        parse_list("1, eight", "fringes")
    with pytest.raises(ValueError, match="positive"):
        parse_list("0, 5", "HDR exposures")


def test_units_and_tooltips(window):
    sp = window.scan_panel
    assert sp.exposure.suffix() == " us" and sp.period.suffix() == " px"
    assert sp.angle.suffix() == " °" and sp.min_mod.suffix() == " DN"
    for w in (sp.preset, sp.steps, sp.fringes, sp.exposure, sp.averages, sp.hdr_list, sp.sync,
              sp.min_mod, sp.shadow, sp.method, sp.run_btn, sp.cancel_btn):
        assert w.toolTip(), w


def test_preset_parameters_and_sequence(window):
    sp = window.scan_panel
    sp.preset.setCurrentIndex(sp.preset.findData("crt"))
    assert sp.crt_a.isEnabled() and not sp.fringes.isEnabled() and not sp.period.isEnabled()
    sp.steps.setValue(4)
    seq = sp.build_sequence()
    assert seq.patterns.preset == "crt" and len(seq.patterns.frames) == 2 + 2 * 4
    assert "10 patterns" in sp.frames_label.text()
    sp.preset.setCurrentIndex(sp.preset.findData("thesis"))
    assert sp.steps.value() == 3 and not sp.steps.isEnabled()
    sp.preset.setCurrentIndex(sp.preset.findData("multifreq"))
    sp.fringes.setText("1, 4, 16")
    sp.steps.setValue(5)
    sp.averages.setValue(2)
    sp.hdr_check.setChecked(True)
    sp.hdr_list.setText("2000, 8000")
    seq = sp.build_sequence()
    assert seq.hdr_exposures_us == (2000.0, 8000.0) and seq.averages == 2
    assert len(seq.patterns.frames) == 2 + 3 * 5
    assert seq.frame_count() == (2 + 15) * 2 * 2
    # rays triangulation needs both axes
    i = sp.method.findData("rays")
    assert not sp.method.model().item(i).isEnabled()
    sp.preset.setCurrentIndex(sp.preset.findData("multifreq-xy"))
    assert sp.method.model().item(i).isEnabled()


def test_invalid_settings_are_explained_not_run(window):
    sp = window.scan_panel
    sp.preset.setCurrentIndex(sp.preset.findData("multifreq"))
    sp.fringes.setText("8, 1")
    assert not sp.start()
    assert "fringes" in sp.error_label.text()
    sp.fringes.setText("1, 8, 64")
    sp.hdr_check.setChecked(True)
    sp.hdr_list.setText("4800")
    assert not sp.start() and "at least two" in sp.error_label.text()
    sp.hdr_check.setChecked(False)
    sp.noise_check.setChecked(True)
    sp.averages.setValue(1)
    assert not sp.start() and "averages" in sp.error_label.text()
    sp.noise_check.setChecked(False)
    assert not window.bridge.is_busy


def test_timing_modes_the_rig_cannot_do_are_greyed(qtbot, tmp_path):
    prof = small_profile("macro")
    devices = {k: v for k, v in prof.devices.items() if k != "trigger"}   # no trigger box
    win = open_window(qtbot, tmp_path, profile=dataclasses.replace(prof, devices=devices))
    try:
        sp = win.scan_panel
        model = sp.sync.model()
        hw = sp.sync.findData("hardware")
        assert not model.item(hw).isEnabled()
        assert "trigger" in sp.sync.itemData(hw, 3)
        assert model.item(sp.sync.findData("software")).isEnabled()
        assert not sp.flat_check.isEnabled()          # no flat-field capture yet
    finally:
        close_window(win)


def test_settings_round_trip(qtbot, window):
    sp = window.scan_panel
    sp.preset.setCurrentIndex(sp.preset.findData("graycode-ps"))
    sp.period.setValue(24.0)
    sp.exposure.setValue(2500.0)
    sp.min_mod.setValue(7.5)
    state = sp.settings()
    other = ScanPanel(window.bridge)
    qtbot.addWidget(other)
    other.restore(state)
    assert other.settings() == state
    other.restore({"preset": "no-such", "steps": "many"})     # ignored, no exception
    assert other.preset.currentData() == "graycode-ps"


def test_hdr_scan_through_the_panel(window, qtbot):
    sp = window.scan_panel
    sp.preset.setCurrentIndex(sp.preset.findData("thesis"))
    sp.hdr_check.setChecked(True)
    sp.hdr_list.setText("1200, 4800")
    assert sp.start()
    qtbot.waitUntil(lambda: window.measurement is not None, timeout=60000)
    m = window.measurement
    assert m.settings["exposures_us"] == [1200.0, 4800.0] and m.settings["hdr"]
    assert m.scan.count > 0.5 * m.scan.valid.size
    assert "12 frames" in sp.result_label.text()          # 6 patterns x 2 exposures


def test_noise_calibration_makes_corrections_available(window, qtbot):
    sp = window.scan_panel
    assert not sp.flat_check.isEnabled()
    assert sp.capture_dark()
    qtbot.waitUntil(lambda: "dark frames: completed" in sp.result_label.text(), timeout=60000)
    assert sp.dark_check.isEnabled() and sp.dark_check.isChecked()
    assert 4800.0 in window.bridge.engine.noise.dark.frames
    window.projector_panel.show_level(255)
    assert sp.capture_flat()
    qtbot.waitUntil(lambda: "flat field: completed" in sp.result_label.text(), timeout=60000)
    assert sp.flat_check.isEnabled() and sp.flat_check.isChecked()
    seq = sp.build_sequence()
    assert seq.dark_correction and seq.flat_field
    assert sp.start()                                   # a corrected scan runs
    qtbot.waitUntil(lambda: window.measurement is not None, timeout=60000)
    assert window.measurement.settings["flat_field"] is True
