"""The other sequences: intensity sweep, vibration trials, focus stack, calibration poses,
stage sweep, stability series, dark frames and flat field (thesis 3.2.3, 4.1, 4.2.1,
5.3.2, 5.3.3, 5.4)."""
import time

import numpy as np
import pytest

from slgui.core.patterns import make_preset
from slgui.engine import (AwaitingUser, CalibrationCapture, DarkFrames, FinishReason,
                          FlatFieldCapture, FocusStack, IntensitySweep, RunState, ScanSequence,
                          StabilitySeries, StageSweep, VibrationTrials, z_positions)
from slgui.engine.runners import line_centre

from .conftest import profile


def test_intensity_sweep_gives_a_rising_response_curve(connected):
    res = connected.run(IntensitySweep(levels=(40, 80, 120, 160, 210), roi=60, repeats=2)).result(60)
    assert res.ok, res.message
    c = res.data
    assert c.means.shape == (2, 5) and c.roi == (50, 30, 60, 60)
    assert np.all(np.diff(c.means, axis=1) > 0)
    assert np.all(c.drift < 2.0)                          # no thermal drift in the twin
    assert res.sequence.levels == (40, 80, 120, 160, 210)


def test_vibration_trials_measure_the_twin_jitter(engine):
    engine.connect(profile()).result(60)
    still = engine.run(VibrationTrials(trials=12)).result(60).data
    assert still.vertical_x.shape == (12,)
    assert still.horizontal_range_px < 0.1 and still.vertical_range_px < 0.1
    engine.disconnect().result(30)
    engine.connect(profile(twin={"params": {"camera": [160, 120], "projector": [256, 192],
                                            "jitter_px": 1.5}})).result(60)
    shaky = engine.run(VibrationTrials(trials=12)).result(60).data
    assert shaky.horizontal_range_px > 5 * max(still.horizontal_range_px, 0.02)
    assert shaky.vertical_range_px > 5 * max(still.vertical_range_px, 0.02)
    # line centre of the still rig sits where the centre column lands in the camera
    assert 0 < np.median(still.vertical_x) < 160 and 0 < np.median(still.horizontal_y) < 120


def test_line_centre_is_sub_pixel():
    img = np.zeros((20, 30))
    img[:, 10] = 100
    img[:, 11] = 100
    assert line_centre(img, True) == pytest.approx(10.5)
    assert line_centre(img.T, False) == pytest.approx(10.5)
    with pytest.raises(ValueError, match="not visible"):
        line_centre(np.zeros((5, 5)), True)


def test_focus_stack_moves_the_focus_drive(engine):
    p = profile(twin={"kind": "micro", "scene": "plane",
                      "params": {"camera": [96, 96], "projector": [256, 192]}},
                focus={"driver": "twin", "limits": [-0.2, 0.2]})
    engine.connect(p).result(60)
    ps = make_preset("thesis", 256, 192)
    seen = []
    engine.subscribe(lambda ev: seen.append(ev.data["position"])
                     if getattr(ev, "kind", "") == "focus_slice" else None)
    res = engine.run(FocusStack(positions=(-0.1, 0.0, 0.1), patterns=ps)).result(60)
    assert res.ok, res.message
    assert seen == [-0.1, 0.0, 0.1] and len(res.data.slices) == 3
    assert set(res.data.slices[0]) == set(ps.names)
    # sharpness peaks at the focal plane (the micro twin has a narrow depth of field)
    sharp = [float(np.var(np.diff(s[ps.names[0]].astype(float), axis=1))) for s in res.data.slices]
    assert sharp[1] > sharp[0] and sharp[1] > sharp[2]


def test_calibration_capture_waits_for_the_user(connected, ps):
    prompts = []
    connected.subscribe(lambda ev: prompts.append(ev.message) if isinstance(ev, AwaitingUser) else None)
    fut = connected.run(CalibrationCapture(patterns=ps, poses=2))
    for k in (1, 2):
        deadline = time.monotonic() + 10
        while connected.status().state is not RunState.PAUSED and time.monotonic() < deadline:
            time.sleep(0.01)
        assert connected.status().message == f"Place the calibration board in pose {k} of 2, then resume"
        assert connected.devices.projector.is_blank
        connected.resume()
        time.sleep(0.05)
    res = fut.result(60)
    assert res.ok and len(res.data.poses) == 2 and len(prompts) == 2


def test_calibration_capture_on_stage_positions(connected, ps):
    res = connected.run(CalibrationCapture(patterns=ps, stage_positions=(-1.0, 1.0))).result(60)
    assert res.ok and res.data.stage_positions == (-1.0, 1.0)
    assert connected.bench.stage_z == pytest.approx(1.0)


def test_stage_sweep_depth_follows_the_stage(connected, ps):
    zs = z_positions(0.0, 1.0, 1.0)
    assert zs == (-1.0, 0.0, 1.0)
    res = connected.run(StageSweep(positions=zs, scan=ScanSequence(patterns=ps))).result(120)
    assert res.ok, res.message
    depth = [np.nanmedian(s.result.points[..., 2]) for s in res.data.scans]
    axis_z = connected.bench.twin.stage_axis[2]
    assert np.diff(depth) == pytest.approx([axis_z, axis_z], abs=0.05)
    assert [s.info["stage_z"] for s in res.data.scans] == pytest.approx(list(zs))
    assert res.data.scans[0].frames == {}                  # frames not kept by default


def test_stability_series_repeats_and_compares_to_the_first(connected, ps):
    res = connected.run(StabilitySeries(scan=ScanSequence(patterns=ps), interval_s=0.2,
                                        duration_s=0.4)).result(120)
    assert res.ok, res.message
    d = res.data
    assert len(d.scans) == 3 and d.rms_deviation_mm[0] == 0.0
    assert d.times_s[2] >= 0.4 - 0.02
    assert all(0 < r < 0.2 for r in d.rms_deviation_mm[1:])       # noise only


def test_dark_frames_and_flat_field(connected):
    dark = connected.run(DarkFrames(exposures_us=(1200, 4800, 9600), frames=3)).result(60)
    assert dark.ok, dark.message
    t = dark.data
    m = [float(t.dark_for(e).mean()) for e in (1200, 4800, 9600)]
    assert m[0] <= m[1] <= m[2]                          # dark signal grows with exposure
    assert float(t.dark_for(2400).mean()) == pytest.approx((m[0] * 2 + m[1]) / 3, rel=0.2)
    flat = connected.run(FlatFieldCapture(frames=3)).result(60)
    assert flat.ok, flat.message
    g = connected.noise.flat.gain
    assert g.shape == (120, 160) and 0.5 < float(np.median(g)) < 2.0
    assert float(g.max()) > 1.0                          # vignetting corners get gain > 1


def test_invalid_sequences():
    ps = make_preset("thesis", 256, 192)
    with pytest.raises(ValueError, match="either poses"):
        CalibrationCapture(patterns=ps)
    with pytest.raises(ValueError, match="at least two positions"):
        FocusStack(positions=(0.0,))
    with pytest.raises(ValueError, match="read_noise_mask needs averages"):
        ScanSequence(patterns=ps, read_noise_mask=True, averages=1)
    with pytest.raises(ValueError, match="read_noise_mask needs averages"):
        ScanSequence(patterns=ps, read_noise_mask=True).resolved(1)   # profile default of 1
    with pytest.raises(ValueError, match="needs patterns"):
        ScanSequence()
    with pytest.raises(ValueError, match="sync must be"):
        ScanSequence(patterns=ps, sync="telepathy")
    assert StabilitySeries(scan=ScanSequence(patterns=ps), interval_s=300, duration_s=7200).repeats == 25
