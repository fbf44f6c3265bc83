"""Synchronisation planner against the thesis' timings (Table 16/19, 3.1, 6.1)."""
import pytest

from slgui.devices.sync import THESIS_MACRO, THESIS_MICRO, fastest_plan, plan_sync


def test_micro_rig_table_19_is_valid_at_160_hz():
    p = plan_sync(**THESIS_MICRO)
    assert p.ok, p.violations
    assert p.frame_rate_hz == pytest.approx(160.0)
    assert p.projector_duty == pytest.approx(1400 / 6250)
    assert p.camera_duty == pytest.approx(1.0)
    assert p.pulse_duty == pytest.approx(10 / 6250)
    assert p.light_efficiency == pytest.approx(0.224)
    assert any("unlit" in n for n in p.notes)


def test_macro_rig_is_valid_at_102_hz_and_9800_us_is_the_fastest_period():
    p = plan_sync(**THESIS_MACRO)
    assert p.ok, p.violations
    assert p.frame_rate_hz == pytest.approx(102.04, abs=0.01)
    assert p.idle_us == 0                                 # 4800 + 5000 readout = 9800
    f = fastest_plan(4800, 4800, 10, readout_us=5000, overlapped_readout=False)
    assert f.period_us == 9800 and f.ok


def test_the_quoted_4800_us_period_cannot_fit_the_ge680_readout():
    p = plan_sync(4800, 4800, 10, 4800, readout_us=5000, overlapped_readout=False)
    assert not p.ok
    assert any("camera cannot follow" in v for v in p.violations)
    assert p.frame_rate_hz == pytest.approx(208.33, abs=0.01)


@pytest.mark.parametrize("kw, fragment", [
    (dict(exposure_us=1000, illumination_us=1400, pulse_width_us=10, period_us=6250),
     "extends beyond the camera exposure"),
    (dict(exposure_us=6250, illumination_us=1400, pulse_width_us=6250, period_us=6250),
     "pulse width"),
    (dict(exposure_us=6250, illumination_us=1400, pulse_width_us=10, period_us=6000),
     "camera cannot follow"),
    (dict(exposure_us=6250, illumination_us=6250, pulse_width_us=10, period_us=6250,
          projector_gap_us=230), "projector cannot follow"),
    (dict(exposure_us=6250, illumination_us=1400, pulse_width_us=10, period_us=6250,
          trigger_delay_us=5000), "extends beyond"),
])
def test_violations_name_the_constraint(kw, fragment):
    p = plan_sync(**kw)
    assert not p.ok
    assert any(fragment in v for v in p.violations), p.violations
    with pytest.raises(ValueError, match="synchronisation plan invalid"):
        p.check()


def test_bad_numbers_raise_value_error():
    with pytest.raises(ValueError, match="exposure_us"):
        plan_sync(0, 10, 10, 100)
    with pytest.raises(ValueError, match="readout_us"):
        plan_sync(10, 10, 1, 100, readout_us=-1)


def test_summary_and_dict_carry_the_figures():
    p = plan_sync(**THESIS_MICRO)
    d = p.to_dict()
    assert d["frame_rate_hz"] == pytest.approx(160.0) and d["ok"]
    assert "160.00 Hz" in p.summary()


def test_dlpc350_gap_sets_the_fastest_period():
    p = fastest_plan(8333, 8333, 10, projector_gap_us=230)
    assert p.period_us == 8563 and p.ok
