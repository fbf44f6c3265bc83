"""Cancel, pause, deadlines and device faults end runs cleanly with the rig left safe."""
import threading
import time

import numpy as np
import pytest

from slgui.devices.trigger import TriggerState
from slgui.engine import (Engine, EngineBusy, FinishReason, RunState, ScanSequence, StageSweep)
from slgui.engine.events import FrameAcquired, RunFinished

from .conftest import direct_frames, point_error, profile


def _safe(engine):
    devs = engine.devices
    assert devs.bench.projected is None and devs.projector.is_blank
    assert devs.trigger.status().state in (TriggerState.IDLE, TriggerState.DONE)
    assert not devs.camera.is_acquiring


def test_cancel_mid_scan_ends_canceled_within_one_frame(connected, ps):
    after = []
    state = {"canceled": False}

    def on_event(ev):
        if isinstance(ev, FrameAcquired):
            if state["canceled"]:
                after.append(ev.name)
            elif ev.index == 4:
                connected.cancel()
                state["canceled"] = True
                assert connected.status().state is RunState.CANCELING

    connected.subscribe(on_event)
    res = connected.run(ScanSequence(patterns=ps)).result(60)
    assert res.reason is FinishReason.CANCELED
    assert len(after) <= 1                            # at most the frame already in flight
    assert res.data is None
    _safe(connected)
    assert connected.status().finish_reason is FinishReason.CANCELED
    again = connected.run(ScanSequence(patterns=ps)).result(60)   # the engine is reusable
    assert again.ok


def test_cancel_from_another_thread_during_a_real_time_train(engine, ps):
    """Real-time pacing (9800 us period): cancel lands within one frame period."""
    engine.connect(profile(trigger={"driver": "twin", "time_scale": 1.0})).result(60)
    frames, finished = [], threading.Event()
    t_cancel = {}

    def on_event(ev):
        if isinstance(ev, FrameAcquired):
            frames.append((time.monotonic(), ev.index))
        elif isinstance(ev, RunFinished):
            t_cancel["finished"] = time.monotonic()
            finished.set()

    engine.subscribe(on_event)
    fut = engine.run(ScanSequence(patterns=ps, averages=4))        # 56 frames = 0.55 s
    while len(frames) < 8:
        time.sleep(0.002)
    t0 = time.monotonic()
    engine.cancel()
    res = fut.result(30)
    assert res.reason is FinishReason.CANCELED
    late = [i for t, i in frames if t > t0]
    assert len(late) <= 1, late
    assert len(frames) < 56
    _safe(engine)
    print(f"cancel -> RunFinished latency {1e3 * (t_cancel['finished'] - t0):.1f} ms "
          f"(frame period 9.8 ms, contended machine)")


def test_camera_timeout_mid_sequence_errors_with_the_message(engine, ps):
    engine.connect(profile(acquisition={"frame_timeout_s": 0.3})).result(60)
    engine.devices.camera.stall_after(5)
    res = engine.run(ScanSequence(patterns=ps)).result(60)
    assert res.reason is FinishReason.ERRORED
    assert "camera 'twin-camera': no frame within 0.3 s (hardware trigger)" in res.message
    st = engine.status()
    assert st.last_error == res.message and st.state is RunState.FINISHED
    _safe(engine)
    engine.devices.camera.stall_after(None)
    assert engine.run(ScanSequence(patterns=ps)).result(60).ok


def test_camera_vanishing_mid_scan(connected, ps):
    def on_event(ev):
        if isinstance(ev, FrameAcquired) and ev.index == 3:
            connected.devices.camera.vanish()

    connected.subscribe(on_event)
    res = connected.run(ScanSequence(patterns=ps)).result(60)
    assert res.reason is FinishReason.ERRORED and "vanished" in res.message
    assert connected.devices.projector.is_blank


def test_sequence_deadline_is_a_timeout(engine, ps):
    engine.connect(profile(trigger={"driver": "twin", "time_scale": 1.0})).result(60)
    res = engine.run(ScanSequence(patterns=ps, averages=10, timeout_s=0.1)).result(60)
    assert res.reason is FinishReason.TIMEOUT and "0.1 s limit" in res.message
    _safe(engine)


def test_pause_and_resume_a_hardware_scan(connected, ps):
    labels, paused = [], threading.Event()

    def on_event(ev):
        if isinstance(ev, FrameAcquired):
            labels.append(ev.frame.meta["projector_label"])
            if ev.index == 5:
                connected.pause()

    connected.subscribe(on_event)
    fut = connected.run(ScanSequence(patterns=ps))
    for _ in range(500):
        if connected.status().state is RunState.PAUSED:
            break
        time.sleep(0.01)
    assert connected.status().state is RunState.PAUSED
    assert connected.devices.trigger.status().state == TriggerState.IDLE   # train stopped
    connected.resume()
    res = fut.result(60)
    assert res.ok, res.message
    assert labels == list(range(len(ps.frames)))      # every pattern once, in order
    _, _, view = direct_frames(ps)
    assert np.median(point_error(res.data.result, view)) < 0.15


def test_cancel_while_paused(connected, ps):
    connected.subscribe(lambda ev: connected.pause() if isinstance(ev, FrameAcquired) and ev.index == 2 else None)
    fut = connected.run(ScanSequence(patterns=ps))
    for _ in range(500):
        if connected.status().state is RunState.PAUSED:
            break
        time.sleep(0.01)
    connected.cancel()
    assert fut.result(30).reason is FinishReason.CANCELED
    _safe(connected)


def test_stage_not_reaching_target_errors_a_sweep(connected, ps):
    connected.devices.stage.stall(0.5)
    res = connected.run(StageSweep(positions=(0.0, 1.0), scan=ScanSequence(patterns=ps))).result(60)
    assert res.reason is FinishReason.ERRORED and "did not reach target 1.000000 mm" in res.message


def test_one_run_at_a_time_and_clear_refusals(engine, ps):
    from slgui.core.patterns import make_preset
    from slgui.engine import FocusStack

    with pytest.raises(ValueError, match="not connected"):
        engine.run(ScanSequence(patterns=ps))
    engine.connect(profile(trigger={"driver": "twin", "time_scale": 1.0}, stage=None)).result(60)
    with pytest.raises(EngineBusy, match="already connected"):
        engine.connect(profile())
    fut = engine.run(ScanSequence(patterns=ps, averages=5))
    with pytest.raises(EngineBusy, match="one run at a time"):
        engine.run(ScanSequence(patterns=ps))
    with pytest.raises(EngineBusy):
        engine.snap()
    engine.cancel()
    assert fut.result(30).reason is FinishReason.CANCELED
    with pytest.raises(ValueError, match="needs a stage"):
        engine.run(StageSweep(positions=(0.0,), scan=ScanSequence(patterns=ps)))
    with pytest.raises(ValueError, match="needs a focus drive"):
        engine.run(FocusStack(positions=(0.0, 0.1)))
    with pytest.raises(ValueError, match="pattern set is 64x48 but the projector is 256x192"):
        engine.run(ScanSequence(patterns=make_preset("multifreq", 64, 48)))
    with pytest.raises(ValueError, match="not a sequence"):
        engine.run("scan please")
    with pytest.raises(ValueError, match="averages must be"):
        ScanSequence(patterns=ps, averages=0)
    with pytest.raises(ValueError, match="hardware acquisition needs a camera hardware trigger"):
        engine.devices.camera.capabilities = lambda: __import__("slgui.devices.capabilities",
                                                               fromlist=["x"]).CameraCaps.FREE_RUN
        engine.run(ScanSequence(patterns=ps, sync="hardware"))


def test_failed_connect_leaves_the_engine_disconnected(engine):
    p = profile(trigger={"driver": "serial", "port": "/dev/no-such-port-slgui", "boot_wait_s": 0.0})
    fut = engine.connect(p)
    with pytest.raises(Exception, match="cannot open serial port"):
        fut.result(60)
    st = engine.status()
    assert st.state is RunState.DISCONNECTED and "cannot open serial port" in st.last_error
    engine.connect(profile()).result(60)                  # and can connect afterwards
    assert engine.status().connected


def test_no_thread_leak_over_many_short_scans(connected):
    from slgui.core.patterns import make_preset

    small = make_preset("thesis", 256, 192)
    connected.run(ScanSequence(patterns=small)).result(60)
    base = threading.active_count()
    for _ in range(40):
        assert connected.run(ScanSequence(patterns=small)).result(60).ok
    assert threading.active_count() <= base


def test_slow_twin_geometry_is_built_before_the_frame_timeout_runs(engine, ps):
    """A full-size twin needs seconds for its first view; that must not eat frame timeouts."""
    from slgui.devices.twin import TwinBench
    from slgui.sim import TwinRig, scenes

    class SlowTwin:
        def __init__(self, twin):
            self._t, self.rig, self.sensor = twin, twin.rig, twin.sensor

        def view(self, scene, stage_z=0.0):
            time.sleep(0.6)
            return self._t.view(scene, stage_z=stage_z)

        def capture(self, *a, **kw):
            return self._t.capture(*a, **kw)

    tw = TwinRig.macro(camera=(160, 120), projector=(256, 192), seed=5)
    bench = TwinBench(SlowTwin(tw), scene=scenes.make("plane"))
    engine.connect(profile(acquisition={"frame_timeout_s": 0.3}), bench=bench).result(60)
    res = engine.run(ScanSequence(patterns=ps)).result(60)
    assert res.ok, res.message
