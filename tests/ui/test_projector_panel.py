"""Projector control: white/black/grey, any frame of a pattern set, one-pixel lines; the
HDMI output window on a chosen screen."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from slgui.core.patterns import render_frame
from slgui.ui.projector_panel import line_image, uniform_image

from .conftest import close_window, open_window, small_profile


def _projected(win, qtbot, expect):
    bench = win.bridge.bench
    qtbot.waitUntil(lambda: bench.projected is not None and
                    np.array_equal(bench.projected, expect), timeout=10000)


def test_uniform_pattern_and_line_reach_the_projector(window, qtbot):
    pp = window.projector_panel
    w, h = window.bridge.devices.projector.resolution
    assert pp.show_level(255)
    _projected(window, qtbot, uniform_image(w, h, 255))
    pp.level.setValue(77)
    pp.level_btn.click()
    _projected(window, qtbot, uniform_image(w, h, 77))
    pp.preset.setCurrentIndex(pp.preset.findData("thesis"))
    assert pp.frame.count() == 6
    pp.frame.setCurrentIndex(pp.frame.findData("u1_s2"))
    assert pp.show_selected_pattern()
    _projected(window, qtbot, render_frame(pp.pattern_set("thesis"), "u1_s2"))
    pp.line_dir.setCurrentIndex(pp.line_dir.findData(False))
    pp.line_pos.setValue(50)
    assert pp.show_line()
    line = line_image(w, h, False, 50)
    _projected(window, qtbot, line)
    assert line[50].min() == 255 and line.sum() == 255 * w
    assert pp.thumb.pixmap() is not None and not pp.thumb.pixmap().isNull()
    assert pp.blank()
    qtbot.waitUntil(lambda: window.bridge.bench.projected is None or
                    not window.bridge.bench.projected.any(), timeout=10000)
    assert not pp.output_box.isEnabled()          # the twin projector needs no window


def test_bad_values_are_refused_in_the_panel(window):
    pp = window.projector_panel
    with pytest.raises(ValueError, match="outside"):
        line_image(100, 50, True, 100)
    with pytest.raises(ValueError, match="grey level"):
        uniform_image(10, 10, 256)
    pp.frame.clear()
    assert not pp.show_selected_pattern()
    assert "choose a frame" in pp.error_label.text()


def test_commands_are_refused_while_scanning(window, qtbot):
    pp = window.projector_panel
    window.scan_panel.averages.setValue(20)
    assert window.scan_panel.start()
    assert not pp.white_btn.isEnabled()
    qtbot.waitUntil(lambda: pp.white_btn.isEnabled(), timeout=60000)


def test_hdmi_projector_output_window(qtbot, tmp_path):
    prof = small_profile("macro")
    devices = dict(prof.devices, projector={"driver": "hdmi", "resolution": [256, 192],
                                            "screen": 0})
    devices.pop("trigger")
    win = open_window(qtbot, tmp_path, profile=dataclasses.replace(prof, devices=devices))
    try:
        pp = win.projector_panel
        assert pp.output_box.isEnabled()
        qtbot.waitUntil(lambda: pp.window is not None and pp.window.isVisible(), timeout=10000)
        assert pp.window_btn.isChecked()
        assert "screen" in pp.geom_label.text() and "256×192" in pp.geom_label.text()
        before = pp.window.presented
        assert pp.show_level(200)
        qtbot.waitUntil(lambda: pp.window.presented > before, timeout=10000)
        assert pp.window._image is not None
        assert not pp.error_label.isVisible()
        pp.window_btn.setChecked(False)
        assert not pp.window.isVisible()
    finally:
        close_window(win)
    assert win.projector_panel.window is None
