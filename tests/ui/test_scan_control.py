"""Running scans from the window: the GUI thread stays responsive (< 100 ms gaps), Esc
cancels, device errors are shown where they happened."""
from __future__ import annotations

import dataclasses
import time

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QGuiApplication
from PySide6.QtTest import QTest

from slgui.engine.state import FinishReason

from .conftest import close_window, open_window, small_profile


def _runqueue_wait_s() -> float:
    """Seconds this thread has spent runnable but waiting for a CPU (Linux schedstat);
    0 where unavailable. On a loaded machine that time is other processes', not ours."""
    try:
        with open("/proc/thread-self/schedstat") as f:
            return int(f.read().split()[1]) * 1e-9
    except (OSError, IndexError, ValueError):
        return 0.0


class Heartbeat:
    """A 5 ms GUI timer; the largest gap between its ticks is how long the GUI thread was
    unable to run its event loop. Time the OS kept the (runnable) GUI thread off the CPU —
    other processes on a shared 2-core machine — is subtracted; waiting for the GIL or for
    a lock is not (that would be our own process blocking the GUI)."""

    def __init__(self):
        self.ticks: list[tuple[float, float]] = []
        self.timer = QTimer()
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.timeout.connect(lambda: self.ticks.append((time.monotonic(), _runqueue_wait_s())))

    def start(self):
        self.ticks.clear()
        self.timer.start(5)

    def stop(self, renders=()) -> tuple[float, float, float]:
        """``(max gap outside OpenGL renders, the same without OS run-queue waits, longest
        render)``: a gap overlapping one of the 3D viewer's ``renders`` is the renderer
        drawing the finished result."""
        self.timer.stop()
        raw, own = [], []
        for (a, qa), (b, qb) in zip(self.ticks, self.ticks[1:]):
            if not any(r0 < b and r1 > a for r0, r1 in renders):
                raw.append(b - a)
                own.append(max(0.0, (b - a) - (qb - qa)))
        longest = max((r1 - r0 for r0, r1 in renders), default=0.0)
        inf = float("inf")
        return (max(raw) if raw else inf), (max(own) if own else inf), longest


def test_gui_thread_never_blocked_during_a_scan(qtbot, tmp_path):
    """Scan with the live preview running, through reconstruction and the hand-over of the
    result to the 3D view and maps. A loaded CI machine can delay any thread now and then,
    so the scan is repeated up to three times and the best run must stay under 100 ms — a
    real block (a wait on the engine, decoding or fitting on the GUI thread) shows in every
    run. The OpenGL draw of the finished result is timed separately: with software GL
    (llvmpipe) one frame of a large window can itself take ~100 ms on a loaded machine."""
    prof = small_profile("macro", camera=(320, 240), projector=(512, 384))
    # the twin's trigger at the rig's real 102 Hz (not as fast as the CPU can render), so
    # the twin "hardware" leaves the CPU to the GUI like a real camera does
    devices = dict(prof.devices, trigger={"driver": "twin", "time_scale": 1.0})
    win = open_window(qtbot, tmp_path, profile=dataclasses.replace(prof, devices=devices))
    try:
        win.bridge.set_twin_scene("sphere")
        with qtbot.waitSignal(win.viewer.drawn, timeout=60000):   # warm-up: JIT caches, GL
            assert win.scan_panel.start()
        hb = Heartbeat()
        gaps = []
        frames = []
        win.bridge.previewFrame.connect(frames.append)
        for attempt in range(3):
            frames.clear()
            win.preview.set_live(True)
            qtbot.waitUntil(lambda: len(frames) > 2, timeout=20000)
            before = win.measurement
            win.viewer.render_times.clear()
            hb.start()
            with qtbot.waitSignal(win.viewer.drawn, timeout=60000):
                assert win.scan_panel.start()
            qtbot.wait(200)
            raw, gap, render = hb.stop(win.viewer.render_times)
            gaps.append(gap)
            assert win.measurement is not before
            print(f"scan {attempt + 1}: max GUI gap {1000 * gap:.1f} ms ({1000 * raw:.1f} ms "
                  f"before removing OS run-queue waits) over {len(hb.ticks)} ticks; 3D draw "
                  f"of the result {1000 * render:.0f} ms")
            if gaps[-1] < 0.1:
                break
            win.preview.set_live(False)
        assert min(gaps) < 0.1, f"GUI thread blocked: max gaps {[round(g * 1000) for g in gaps]} ms"
        assert win.viewer.data is win.measurement.cloud
    finally:
        close_window(win)


def test_escape_cancels_a_running_scan(qtbot, tmp_path):
    prof = small_profile("macro")
    devices = dict(prof.devices, trigger={"driver": "twin", "time_scale": 1.0})  # real-time pulses
    window = open_window(qtbot, tmp_path, profile=dataclasses.replace(prof, devices=devices))
    request_close = lambda: close_window(window)   # noqa: E731
    try:
        _cancel_and_rescan(window, qtbot)
    finally:
        request_close()


def _cancel_and_rescan(window, qtbot):
    sp = window.scan_panel
    sp.averages.setValue(25)                        # 14 patterns x 25 frames at 102 Hz: 3.4 s
    results = []
    window.bridge.runFinished.connect(results.append)
    window.activateWindow()
    window.windowHandle().requestActivate()          # shortcuts go to the focused window
    qtbot.waitUntil(lambda: QGuiApplication.focusWindow() is window.windowHandle(), timeout=5000)
    assert sp.start()
    qtbot.waitUntil(lambda: sp.progress.value() >= 5, timeout=30000)
    assert window.a_cancel.isEnabled() and not window.a_scan.isEnabled()
    QTest.keyClick(window, Qt.Key.Key_Escape)
    assert "canceling" in sp.result_label.text()
    qtbot.waitUntil(lambda: bool(results), timeout=30000)
    assert results[0].reason is FinishReason.CANCELED
    assert sp.progress.value() < sp.progress.maximum()
    qtbot.waitUntil(lambda: window.a_scan.isEnabled(), timeout=5000)
    assert "canceled" in sp.result_label.text()
    assert window.measurement is None
    assert not window.a_cancel.isEnabled()
    sp.averages.setValue(1)
    assert sp.start()                               # and the rig is usable again
    qtbot.waitUntil(lambda: window.measurement is not None, timeout=60000)


def test_camera_failure_during_a_scan_is_shown(window, qtbot):
    window.bridge.engine.devices.camera.stall_after(3)
    assert window.scan_panel.start()
    qtbot.waitUntil(lambda: window.scan_panel.error_label.isVisible(), timeout=30000)
    msg = window.scan_panel.error_label.text()
    assert "no frame" in msg and "camera" in msg
    assert "no frame" in window.log_view.text()
    row = window.rig_panel.tree.topLevelItem(0)
    assert row.text(0) == "Camera" and row.text(2) == "error" and "no frame" in row.toolTip(2)
    qtbot.waitUntil(lambda: window.a_scan.isEnabled(), timeout=10000)
    window.bridge.engine.devices.camera.stall_after(None)


def test_camera_loss_during_preview_is_shown(window, qtbot):
    window.tabs.setCurrentIndex(0)
    window.preview.set_live(True)
    qtbot.waitUntil(lambda: window.preview.frames_shown > 1, timeout=20000)
    window.bridge.engine.devices.camera.vanish()
    qtbot.waitUntil(lambda: not window.preview.live_btn.isChecked(), timeout=20000)
    assert "vanished" in window.preview.info_label.text()
    assert "vanished" in window.rig_panel.error_label.text()
    assert not window.a_live.isChecked()


def test_connect_errors_are_shown_in_the_rig_panel(window, qtbot, tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("this is = not [valid toml\n")
    window.rig_panel.add_profile(str(bad))
    assert not window.rig_panel.connect_selected()
    assert window.rig_panel.error_label.isVisible()
    assert "invalid TOML" in window.rig_panel.error_label.text()
    assert window.bridge.is_connected                # the old rig is untouched
