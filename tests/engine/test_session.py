"""Sessions: raw frames + settings + calibration saved atomically and re-processed exactly."""
import json

import numpy as np
import pytest

from slgui.engine import FocusStack, ScanSequence, StageSweep
from slgui.io.session import load_session, reprocess, save_session

from .conftest import profile


def test_scan_session_round_trip_reprocesses_to_the_same_points(connected, ps, tmp_path):
    res = connected.run(ScanSequence(patterns=ps)).result(60)
    path = connected.save_session(tmp_path / "scan1", res)
    s = load_session(path)
    assert s.settings["run"]["kind"] == "scan" and s.settings["run"]["reason"] == "completed"
    assert s.settings["profile"]["name"] == "test-twin"
    assert {d["role"] for d in s.settings["devices"]} == {"camera", "projector", "trigger", "stage"}
    assert s.settings["sequence"]["patterns"]["frames"] == len(ps.frames)
    assert s.patterns.names == ps.names and s.rig is not None
    fr = s.scans[0].frames
    assert all(np.array_equal(fr[n], res.data.frames[n]) for n in ps.names)
    assert fr[ps.names[0]].dtype == np.uint8
    again = reprocess(s, 0)
    assert np.array_equal(again.points, res.data.result.points, equal_nan=True)
    assert s.scans[0].meta["mode"] == "hardware" and s.scans[0].meta["exposures_us"] == [4800.0]


def test_averaged_frames_are_kept_as_float_and_reprocess_identically(connected, ps, tmp_path):
    from slgui.engine import DarkFrames

    connected.run(DarkFrames(exposures_us=(4800,), frames=2)).result(60)
    res = connected.run(ScanSequence(patterns=ps, averages=3)).result(60)
    s = load_session(connected.save_session(tmp_path / "avg", res))
    assert s.scans[0].frames[ps.names[1]].dtype == np.float32
    assert list(s.dark) == [4800.0]
    again = reprocess(s, 0)
    assert np.array_equal(again.points, res.data.result.points, equal_nan=True)


def test_sweep_and_focus_sessions(engine, tmp_path, ps):
    engine.connect(profile()).result(60)
    res = engine.run(StageSweep(positions=(0.0, 0.5), scan=ScanSequence(patterns=ps),
                                keep_frames=True)).result(60)
    s = load_session(engine.save_session(tmp_path / "sweep", res))
    assert len(s.scans) == 2 and s.scans[1].meta["stage_z"] == pytest.approx(0.5)
    lean = engine.run(StageSweep(positions=(0.0,), scan=ScanSequence(patterns=ps))).result(60)
    with pytest.raises(ValueError, match="keep_frames=True"):
        engine.save_session(tmp_path / "lean", lean)
    assert not (tmp_path / "lean").exists()               # nothing half-written


def test_failed_write_leaves_no_folder(tmp_path):
    with pytest.raises(ValueError, match="not a safe file stem"):
        save_session(tmp_path / "bad", rig=None, patterns=None,
                     scans=[{"frames": {"ok": np.zeros((2, 2), np.uint8), "../evil": np.zeros((2, 2), np.uint8)}}])
    assert not (tmp_path / "bad").exists()
    with pytest.raises(ValueError, match="at least one scan"):
        save_session(tmp_path / "empty", rig=None, patterns=None, scans=[])


def test_loading_errors_are_clear(tmp_path):
    with pytest.raises(ValueError, match="no session.json"):
        load_session(tmp_path)
    (tmp_path / "session.json").write_text(json.dumps({"format": "other"}))
    with pytest.raises(ValueError, match="not an slgui scan session"):
        load_session(tmp_path)
    (tmp_path / "session.json").write_text(json.dumps({"format": "slgui-scan-session", "version": 99}))
    with pytest.raises(ValueError, match="newer"):
        load_session(tmp_path)
