"""Live preview: latest frames arrive, fps measured, saturated pixels overlaid, ROI
statistics, crosshair readout, exposure, snap."""
from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF


def test_preview_updates_with_fps(window, qtbot):
    p = window.preview
    window.tabs.setCurrentIndex(0)
    window.a_live.trigger()                                # F6
    assert p.live_btn.isChecked()
    qtbot.waitUntil(lambda: p.frames_shown >= 5, timeout=20000)
    qtbot.waitUntil(lambda: window.bridge.fps > 0, timeout=5000)
    assert p.fps_label.text().endswith("fps") and not p.fps_label.text().startswith("0.0")
    assert p.canvas.image.shape == (120, 160)
    assert "160×120" in p.info_label.text()
    first = p.frames_shown
    qtbot.waitUntil(lambda: p.frames_shown > first + 2, timeout=10000)   # keeps updating
    window.a_live.trigger()
    assert not p.live_btn.isChecked()
    qtbot.waitUntil(lambda: not window.bridge.status().previewing, timeout=5000)


def test_saturation_overlay_and_roi_stats(window, qtbot):
    p = window.preview
    window.tabs.setCurrentIndex(0)
    window.projector_panel.show_level(255)
    p.exposure.setValue(200000.0)                          # far over-exposed
    qtbot.waitUntil(lambda: abs(window.bridge.devices.camera.exposure_us - 200000.0) < 1, timeout=5000)
    assert p.snap()
    qtbot.waitUntil(lambda: p.canvas.image is not None and p.canvas.image.max() == 255,
                    timeout=10000)
    assert p.canvas.sat_item.isVisible()
    mask = p.canvas.sat_item.image
    assert mask.shape == p.canvas.image.shape and mask.sum() == (p.canvas.image >= 255).sum() > 0
    s = p.canvas.roi_stats()
    img = p.canvas.image
    patch = img[s.y:s.y + s.height, s.x:s.x + s.width].astype(float)
    assert (s.mean, s.max) == (patch.mean(), patch.max())
    assert "mean" in p.canvas.stats_label.text() and "saturated" in p.canvas.stats_label.text()
    p.sat_check.setChecked(False)
    assert not p.canvas.sat_item.isVisible()
    p.roi_check.setChecked(False)
    assert p.canvas.roi_stats() is None and p.canvas.stats_label.text() == ""


def test_crosshair_readout(window, qtbot):
    p = window.preview
    window.tabs.setCurrentIndex(0)
    assert p.snap()
    qtbot.waitUntil(lambda: p.canvas.image is not None, timeout=10000)
    vb = p.canvas.plot.getViewBox()
    scene_pos = vb.mapViewToScene(QPointF(30.5, 20.5))
    p.canvas._mouse_moved(scene_pos)
    v = p.canvas.image[20, 30]
    assert p.canvas.readout.text() == f"u 30  v 20   {v:g} DN"
    assert abs(p.canvas.vline.value() - 30.5) < 1e-6 and abs(p.canvas.hline.value() - 20.5) < 1e-6
    p.cross_check.setChecked(False)
    assert not p.canvas.vline.isVisible()


def test_preview_controls_follow_the_rig_state(window, qtbot):
    p = window.preview
    window.scan_panel.averages.setValue(10)
    assert window.scan_panel.start()
    assert not p.live_btn.isEnabled() and not p.snap_btn.isEnabled()
    qtbot.waitUntil(lambda: p.snap_btn.isEnabled(), timeout=60000)
    with qtbot.waitSignal(window.bridge.connectedChanged, timeout=10000):
        window.rig_panel.disconnect()
    assert not p.live_btn.isEnabled() and not p.exposure.isEnabled()
    assert np.isfinite(window.bridge.fps)


def test_zoom_with_the_mouse_wheel_and_pan(window, qtbot):
    from PySide6.QtCore import QPoint, QPointF, Qt
    from PySide6.QtGui import QWheelEvent
    from PySide6.QtWidgets import QApplication

    p = window.preview
    window.tabs.setCurrentIndex(0)
    assert p.snap()
    qtbot.waitUntil(lambda: p.canvas.image is not None, timeout=10000)
    vb = p.canvas.plot.getViewBox()
    assert vb.state["mouseEnabled"] == [True, True] and vb.state["aspectLocked"]
    (x0, x1), _ = vb.viewRange()
    gv = p.canvas.view.ui.graphicsView
    centre = vb.mapViewToScene(QPointF(80, 60))
    pos = gv.mapFromScene(centre)
    ev = QWheelEvent(QPointF(pos), QPointF(gv.viewport().mapToGlobal(pos)), QPoint(0, 0),
                     QPoint(0, 240), Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier,
                     Qt.ScrollPhase.NoScrollPhase, False)
    QApplication.sendEvent(gv.viewport(), ev)
    (z0, z1), _ = vb.viewRange()
    assert (z1 - z0) < 0.9 * (x1 - x0)                 # zoomed in
    vb.translateBy(x=10)
    (t0, t1), _ = vb.viewRange()
    assert abs((t0 - z0) - 10) < 1e-6                  # panned
