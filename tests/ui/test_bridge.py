"""EngineBridge: queued signals on the GUI thread, refusals as errors, preview polling."""
from __future__ import annotations

import threading

from PySide6.QtCore import QThread

from slgui.core.patterns import make_preset
from slgui.engine.sequences import ScanSequence
from slgui.engine.state import FinishReason


def _ps(bridge, preset="thesis"):
    r = bridge.rig
    return make_preset(preset, r.projector.width, r.projector.height)


def test_scan_signals_arrive_on_gui_thread(qtbot, bridge):
    gui = QThread.currentThread()
    seen = []
    last_progress = []
    bridge.progress.connect(lambda d, t, l: seen.append(("progress", QThread.currentThread() is gui)))
    bridge.progress.connect(lambda d, t, l: last_progress.append((d, t)))
    bridge.pointCloudReady.connect(lambda r, i: seen.append(("cloud", QThread.currentThread() is gui)))
    results = []
    with qtbot.waitSignal(bridge.runFinished, timeout=30000):
        run_id = bridge.run(ScanSequence(patterns=_ps(bridge)), done=results.append)
        assert run_id and bridge.is_busy
    qtbot.waitUntil(lambda: bool(results), timeout=5000)
    assert results[0].ok and results[0].data.result.count > 1000
    assert ("cloud", True) in seen and all(ok for _, ok in seen)
    n = sum(1 for k, _ in seen if k == "progress")      # coalesced, the last one always comes
    assert 1 <= n <= len(_ps(bridge).frames)
    assert last_progress[-1][0] == last_progress[-1][1] == len(_ps(bridge).frames)
    qtbot.waitUntil(lambda: not bridge.is_busy, timeout=5000)


def test_refused_run_reports_error_and_returns_none(qtbot, bridge):
    wrong = make_preset("thesis", 512, 384)          # not the projector's size
    with qtbot.waitSignal(bridge.error, timeout=2000) as sig:
        assert bridge.run(ScanSequence(patterns=wrong)) is None
    src, msg = sig.args
    assert src == "run" and "256x192" in msg


def test_errored_run_goes_to_error_signal(qtbot, bridge):
    bridge.engine.devices.camera.stall_after(2)
    results = []
    with qtbot.waitSignal(bridge.error, timeout=30000,
                          check_params_cb=lambda s, m: s == "run") as sig:
        bridge.run(ScanSequence(patterns=_ps(bridge)), done=results.append)
    assert "scan" in sig.args[1] and "no frame" in sig.args[1]
    qtbot.waitUntil(lambda: bool(results), timeout=5000)
    assert results[0].reason is FinishReason.ERRORED


def test_preview_frames_and_fps(qtbot, bridge):
    frames = []
    bridge.previewFrame.connect(frames.append)
    assert bridge.start_preview()
    qtbot.waitUntil(lambda: len(frames) >= 5 and bridge.fps > 0, timeout=10000)
    assert frames[-1].image.shape == (120, 160)
    assert bridge.latest_frame is frames[-1]
    assert bridge.stop_preview()


def test_connect_failure_is_an_error_not_an_exception(qtbot):
    from slgui.ui.bridge import EngineBridge

    b = EngineBridge()
    try:
        with qtbot.waitSignal(b.error, timeout=2000) as sig:
            assert not b.connect_profile("no-such-rig")
        assert sig.args[0] == "connect" and "no-such-rig" in sig.args[1]
        assert not b.is_connected
    finally:
        b.shutdown()


def test_worker_callbacks_never_run_gui_slots_off_thread(qtbot, bridge):
    threads = set()
    bridge.stateChanged.connect(lambda *a: threads.add(threading.current_thread().name))
    with qtbot.waitSignal(bridge.runFinished, timeout=30000):
        bridge.run(ScanSequence(patterns=_ps(bridge), reconstruct=False))
    assert threads == {threading.main_thread().name}
