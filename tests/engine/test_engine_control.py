"""Engine API for a GUI: non-blocking futures, preview buffer, status snapshots, events."""
import logging
import queue
import threading
import time

import numpy as np
import pytest

from slgui.engine import Engine, EngineClosed, RunState, ScanSequence
from slgui.engine.buffers import FrameRing, LatestFrame
from slgui.engine.events import EventBus, FrameAcquired, Progress, StateChanged

from .conftest import profile


def test_connect_returns_at_once_and_status_follows(engine):
    t0 = time.monotonic()
    fut = engine.connect(profile())
    assert time.monotonic() - t0 < 0.5                       # never blocks the caller
    assert engine.status().state in (RunState.CONNECTING, RunState.IDLE)
    fut.result(60)
    st = engine.status()
    assert st.state is RunState.IDLE and st.connected and st.profile == "test-twin"
    assert st.sync_mode == "hardware"
    assert "HARDWARE_TRIGGER" in st.capabilities["camera"]
    assert set(st.capabilities) == {"camera", "projector", "trigger", "stage"}


def test_preview_fills_the_latest_frame_slot(connected):
    connected.start_preview().result(10)
    assert connected.status().previewing
    _, seq0 = connected.latest()
    deadline = time.monotonic() + 10
    while connected.latest()[1] < seq0 + 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    frame, seq = connected.latest()
    assert seq >= seq0 + 3 and frame.image.shape == (120, 160)
    connected.stop_preview().result(10)
    assert not connected.status().previewing
    assert not connected.devices.camera.is_acquiring


def test_preview_pauses_for_a_run_and_resumes(connected, ps):
    connected.start_preview().result(10)
    res = connected.run(ScanSequence(patterns=ps)).result(60)
    assert res.ok
    assert connected.status().previewing
    connected.stop_preview().result(10)


def test_manual_controls(connected, ps):
    f = connected.snap().result(10)
    assert f.image.shape == (120, 160)
    connected.show_pattern(ps, "white").result(10)
    assert connected.bench.projected is not None
    connected.blank().result(10)
    assert connected.bench.projected is None
    assert connected.move_stage(1.5).result(10) == pytest.approx(1.5)
    assert connected.bench.stage_z == pytest.approx(1.5)
    assert connected.set_exposure(2400).result(10) == 2400
    with pytest.raises(ValueError, match="no focus drive"):
        connected.move_focus(0.1)
    with pytest.raises(ValueError, match="outside limits"):
        connected.move_stage(50).result(10)


def test_events_from_the_worker_thread(connected, ps):
    threads, progress = set(), []
    token = connected.subscribe(lambda ev: threads.add(threading.current_thread().name))
    connected.subscribe(progress.append, kinds=[Progress])
    connected.run(ScanSequence(patterns=ps)).result(60)
    assert threads == {"slgui-engine"}
    assert [p.done for p in progress] == list(range(1, len(ps.frames) + 1))
    assert all(p.total == len(ps.frames) for p in progress)
    connected.unsubscribe(token)


def test_event_queue_for_polling(connected, ps):
    _, q = connected.bus.queue(maxsize=5, kinds=[FrameAcquired])
    connected.run(ScanSequence(patterns=ps)).result(60)
    got = []
    while True:
        try:
            got.append(q.get_nowait())
        except queue.Empty:
            break
    assert len(got) == 5                                   # bounded: oldest dropped
    assert got[-1].name == ps.names[-1]


def test_a_failing_callback_never_stops_the_engine(connected, ps, caplog):
    def bad(ev):
        raise RuntimeError("GUI bug")

    connected.subscribe(bad)
    with caplog.at_level(logging.ERROR, logger="slgui.engine.events"):
        assert connected.run(ScanSequence(patterns=ps)).result(60).ok
    assert "GUI bug" in caplog.text


def test_ring_buffer_is_bounded(engine, ps):
    eng = Engine(ring_frames=5)
    try:
        eng.connect(profile()).result(60)
        eng.run(ScanSequence(patterns=ps)).result(60)
        rec = eng.recent_frames()
        assert len(rec) == 5 and eng.ring.total == len(ps.frames)
        assert rec[-1].frame_id > rec[0].frame_id
    finally:
        eng.shutdown()


def test_disconnect_and_shutdown_close_the_devices(engine):
    engine.connect(profile()).result(60)
    devs = engine.devices
    engine.disconnect().result(30)
    assert engine.status().state is RunState.DISCONNECTED and not devs.camera.is_open
    engine.connect(profile()).result(60)
    devs = engine.devices
    engine.shutdown()
    assert not any(d.is_open for d in devs.devices())
    assert engine.state is RunState.CLOSED
    with pytest.raises(EngineClosed):
        engine.connect(profile())


def test_buffers_and_bus_units():
    ring = FrameRing(3)
    for i in range(5):
        ring.push(i)
    assert ring.recent() == [2, 3, 4] and ring.recent(2) == [3, 4] and ring.total == 5
    slot = LatestFrame()
    slot.put("a")
    slot.put("b")
    assert slot.get() == ("b", 2)
    bus = EventBus()
    seen = []
    tok = bus.subscribe(seen.append, kinds=[StateChanged])
    bus.emit(Progress())
    bus.emit(StateChanged())
    bus.unsubscribe(tok)
    bus.emit(StateChanged())
    assert len(seen) == 1
    with pytest.raises(ValueError):
        bus.subscribe("not callable")


def test_profile_acquisition_defaults_apply(engine, ps):
    engine.connect(profile(acquisition={"averages": 3, "ring_frames": 7})).result(60)
    res = engine.run(ScanSequence(patterns=ps)).result(60)
    assert res.ok and res.data.averages == 3 and res.sequence.averages == 3
    assert engine.ring.capacity == 7
    assert engine.run(ScanSequence(patterns=ps, averages=1)).result(60).data.averages == 1
