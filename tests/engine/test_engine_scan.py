"""Full twin scans through the engine equal the direct library scan (frames and points)."""
import numpy as np
import pytest

from slgui.devices.trigger import TriggerState
from slgui.engine import Engine, FinishReason, RunState, ScanSequence
from slgui.engine.events import (Decoded, FrameAcquired, PointCloudReady, RunFinished,
                                 ScanFramesReady, StateChanged)

from .conftest import direct_frames, point_error, profile


@pytest.mark.parametrize("sync", ["hardware", "software"])
def test_engine_scan_equals_the_direct_library_scan(engine, ps, sync):
    engine.connect(profile()).result(60)
    events = []
    engine.subscribe(events.append)
    res = engine.run(ScanSequence(patterns=ps, sync=sync)).result(120)
    assert res.reason is FinishReason.COMPLETED, res.message
    out = res.data
    assert out.mode == sync and out.averages == 1
    frames, ref, view = direct_frames(ps)
    for n in ps.names:
        assert np.array_equal(out.frames[n], frames[n]), n
    assert np.array_equal(out.result.points, ref.points, equal_nan=True)
    assert np.array_equal(out.result.valid, ref.valid)
    # and both are a good measurement of the twin's ground truth plane
    err = point_error(out.result, view)
    assert out.result.coverage > 0.9 and np.median(err) < 0.15
    # events: running, one FrameAcquired per pattern in set order, frames, decode, cloud, finished
    kinds = [type(e) for e in events]
    fa = [e for e in events if isinstance(e, FrameAcquired)]
    assert [e.name for e in fa] == list(ps.names)
    assert kinds.index(ScanFramesReady) > kinds.index(FrameAcquired)
    assert kinds.index(Decoded) < kinds.index(PointCloudReady) < kinds.index(RunFinished)
    states = [e.state for e in events if isinstance(e, StateChanged)]
    assert states[0] is RunState.RUNNING and states[-1] is RunState.FINISHED
    # finally: projector blank, trigger stopped, camera stopped
    devs = engine.devices
    assert devs.bench.projected is None and devs.projector.is_blank
    assert devs.trigger.status().state in (TriggerState.IDLE, TriggerState.DONE)
    assert not devs.camera.is_acquiring
    st = engine.status()
    assert st.state is RunState.FINISHED and st.finish_reason is FinishReason.COMPLETED
    assert st.progress_done == st.progress_total == len(ps.frames)
    assert st.frames_acquired == len(ps.frames)
    assert len(engine.recent_frames()) == len(ps.frames)


def test_free_run_scan_measures_the_plane(connected, ps):
    res = connected.run(ScanSequence(patterns=ps, sync="freerun")).result(120)
    assert res.ok, res.message
    _, ref, view = direct_frames(ps)
    err = point_error(res.data.result, view)
    assert res.data.mode == "freerun" and np.median(err) < 0.15


def test_averaging_reduces_the_noise(connected, ps):
    one = connected.run(ScanSequence(patterns=ps)).result(120).data
    four = connected.run(ScanSequence(patterns=ps, averages=4)).result(120).data
    assert four.frames[ps.names[2]].dtype == np.float32
    _, _, view = direct_frames(ps)
    s1, s4 = np.std(point_error(one.result, view)), np.std(point_error(four.result, view))
    assert s4 < 0.8 * s1, (s1, s4)            # shot noise / sqrt(N) (thesis 5.3.2: ten frames)
    assert four.noise_map is not None and four.noise_map.shape == one.result.valid.shape


def test_read_noise_mask_removes_flagged_pixels(connected, ps):
    out = connected.run(ScanSequence(patterns=ps, averages=3, read_noise_mask=True)).result(120).data
    assert out.noise_mask is not None and out.noise_mask.dtype == bool
    assert not (out.result.valid & out.noise_mask).any()
    assert np.isnan(out.result.points[out.noise_mask]).all()


def test_hdr_exposures_are_fused(engine, ps):
    """A checkerboard: dark squares need the long exposure, white ones saturate in it."""
    engine.connect(profile(twin={"scene": "checkerboard"})).result(60)
    short = engine.run(ScanSequence(patterns=ps, exposure_us=1200)).result(120).data
    long_ = engine.run(ScanSequence(patterns=ps, exposure_us=19200)).result(120).data
    hdr = engine.run(ScanSequence(patterns=ps, hdr_exposures_us=(1200, 19200))).result(120).data
    assert hdr.exposures_us == (1200.0, 19200.0)
    assert set(np.unique(hdr.hdr_choice)) == {0, 1}          # both exposures used somewhere
    assert (long_.frames["white"] >= 250).mean() > 0.05         # the long one saturates
    best = max(short.result.coverage, long_.result.coverage)
    assert hdr.result.coverage > best * 1.15, (short.result.coverage, long_.result.coverage,
                                               hdr.result.coverage)
    assert hdr.frames[ps.names[0]].dtype == np.float32


def test_dark_frames_are_subtracted(connected, ps):
    from slgui.engine import DarkFrames

    table = connected.run(DarkFrames(exposures_us=(2400, 4800), frames=4)).result(60).data
    assert table.exposures_us == (2400.0, 4800.0)
    d48 = table.dark_for(4800)
    assert d48.mean() > 0
    raw = connected.run(ScanSequence(patterns=ps, dark_correction=False)).result(120).data
    cor = connected.run(ScanSequence(patterns=ps)).result(120).data
    n = ps.names[3]
    assert cor.frames[n].dtype == np.float32
    assert cor.frames[n].mean() == pytest.approx(raw.frames[n].mean() - d48.mean(), abs=1.5)
    _, _, view = direct_frames(ps)
    assert np.median(point_error(cor.result, view)) < 0.15


def test_emulated_hardware_drivers_scan_equals_the_direct_scan(engine):
    """DLPC350 driver on its HID fake + trigger driver on the firmware emulator (pty) + GCS
    stage on its emulator, all lit into the twin: the hardware-timed scan reproduces the
    library scan of the flash-resident pattern set."""
    from slgui.io.profiles import parse_profile, tomllib
    from slgui.io.resources import profile_path

    d = tomllib.loads(profile_path("bench-emulated").read_text())
    d["twin"].update(seed=5, params={"camera": [160, 120], "projector": [256, 192]})
    engine.connect(parse_profile(d)).result(60)
    ps = engine.devices.projector.flash_pattern_set
    res = engine.run(ScanSequence(patterns=ps)).result(120)
    assert res.ok, res.message
    assert res.data.mode == "hardware"
    assert engine.devices.projector.fake.triggers == len(ps.frames)
    frames, ref, _ = direct_frames(ps)
    for n in ps.names:
        assert np.array_equal(res.data.frames[n], frames[n]), n
    assert np.array_equal(res.data.result.points, ref.points, equal_nan=True)
    assert engine.devices.projector.fake.led_enable == 0          # blanked afterwards


def test_without_a_trigger_controller_auto_falls_back_to_software_timing(engine, ps):
    engine.connect(profile(trigger=None)).result(60)
    assert engine.status().sync_mode == "software"
    res = engine.run(ScanSequence(patterns=ps)).result(60)
    assert res.ok and res.data.mode == "software"
    frames, ref, _ = direct_frames(ps)
    assert np.array_equal(res.data.result.points, ref.points, equal_nan=True)


def test_hdmi_presenter_projector_path_equals_the_direct_scan(engine, ps):
    """The HDMI projector device (Qt-free) with a presenter that 'displays' into the twin
    from another thread and confirms: the engine waits for each confirmation."""
    import threading

    engine.connect(profile(projector={"driver": "hdmi", "resolution": [256, 192]})).result(60)
    pj, bench = engine.devices.projector, engine.bench
    presented = []

    def presenter(req):
        def gui_thread():
            bench.project(req.image)
            presented.append(req.seq)
            pj.confirm(req.seq)
        threading.Thread(target=gui_thread, daemon=True).start()

    pj.attach_presenter(presenter)
    res = engine.run(ScanSequence(patterns=ps)).result(60)
    assert res.ok, res.message
    assert res.data.mode == "software"                  # no sequencer on an HDMI projector
    assert len(presented) == len(ps.frames) + 1         # every pattern, then the final blank
    frames, ref, _ = direct_frames(ps)
    for n in ps.names:
        assert np.array_equal(res.data.frames[n], frames[n]), n
    assert bench.projected is None


def test_camera_with_only_a_trigger_line_is_stepped_by_single_pulses(connected, ps):
    """Software-stepped acquisition for a camera without software trigger: one hardware
    pulse from the trigger controller per frame, after each presented pattern."""
    from slgui.devices.capabilities import CameraCaps

    cam = connected.devices.camera
    caps = cam.capabilities() & ~CameraCaps.SOFTWARE_TRIGGER
    cam.capabilities = lambda: caps
    before = connected.bench.pulses
    res = connected.run(ScanSequence(patterns=ps, sync="software")).result(60)
    assert res.ok, res.message
    assert connected.bench.pulses - before == len(ps.frames)
    frames, ref, _ = direct_frames(ps)
    assert np.array_equal(res.data.result.points, ref.points, equal_nan=True)
