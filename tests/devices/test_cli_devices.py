"""``slgui devices`` sub-commands."""
import json

from slgui.cli.main import main


def test_sync_plan_thesis_micro(capsys):
    assert main(["devices", "sync-plan", "--exposure", "6250", "--illumination", "1400",
                 "--period", "6250", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["frame_rate_hz"] == 160.0 and d["ok"]


def test_sync_plan_fastest_macro(capsys):
    assert main(["devices", "sync-plan", "--exposure", "4800", "--readout", "5000",
                 "--serial-readout"]) == 0
    assert "102.04 Hz (period 9800 us)" in capsys.readouterr().out


def test_sync_plan_violation_exits_2(capsys):
    assert main(["devices", "sync-plan", "--exposure", "1000", "--illumination", "1400",
                 "--period", "6250"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("slgui: error: projector illumination") and err.count("\n") == 1


def test_profiles_and_check_profile(capsys):
    assert main(["devices", "profiles"]) == 0
    assert "macro-twin" in capsys.readouterr().out
    assert main(["devices", "check-profile", "micro-twin"]) == 0
    assert "sync: 160.00 Hz" in capsys.readouterr().out
    assert main(["devices", "check-profile", "nope"]) == 2


def test_list_finds_the_genicam_producer(capsys, viky_cti):
    assert main(["devices", "list", "--producer", viky_cti]) == 0
    out = capsys.readouterr().out
    assert "VikyTL_DEV_red" in out and "serial ports" in out
