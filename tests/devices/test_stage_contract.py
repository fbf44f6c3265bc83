"""Stage and focus drive contract: the twin axes and the PI GCS driver on its pty emulator."""
import time

import pytest

from slgui.devices.capabilities import AxisCaps
from slgui.devices.errors import DeviceDisconnected, DeviceStateError, DeviceTimeout, ProtocolError, StageError
from slgui.devices.gcs_stage import GCSController, GCSFocus, GCSStage
from slgui.devices.stage import FocusDrive, LinearStage
from slgui.devices.twin import TwinFocus, TwinStage


@pytest.fixture(params=["twin-stage", "twin-focus", "gcs-stage", "gcs-focus"])
def axis(request, bench, gcs_emulator):
    kind = request.param
    if kind == "twin-stage":
        ax, emu = TwinStage(bench, limits=(-5.0, 25.0), velocity=5.0, time_scale=0.01), None
    elif kind == "twin-focus":
        ax, emu = TwinFocus(bench, limits=(0.0, 10.0), velocity=2.0, time_scale=0.01), None
    elif kind == "gcs-stage":
        ax, emu = GCSStage(gcs_emulator.port), gcs_emulator
    else:
        ax, emu = GCSFocus(gcs_emulator.port), gcs_emulator
    with ax:
        ax.fault = (lambda f: emu.stall(ax.axis, f)) if emu else ax.stall
        ax.jam = (lambda: emu.hang(ax.axis)) if emu else ax.hang
        yield ax


def test_roles_and_capabilities(axis):
    assert isinstance(axis, (LinearStage, FocusDrive))
    assert axis.role in ("stage", "focus")
    assert AxisCaps.HOME in axis.capabilities() and AxisCaps.LIMITS in axis.capabilities()
    lo, hi = axis.limits
    assert lo < hi
    assert axis.info().role == axis.role


def test_absolute_and_relative_moves_settle_on_target(axis):
    lo, hi = axis.limits
    a = lo + 0.25 * (hi - lo)
    assert axis.move_to(a) == pytest.approx(a, abs=axis.tolerance_mm)
    assert axis.position == pytest.approx(a, abs=axis.tolerance_mm)
    assert axis.move_by(0.5) == pytest.approx(a + 0.5, abs=axis.tolerance_mm)
    assert not axis.busy


def test_move_without_wait_reports_busy_then_arrives(axis):
    lo, hi = axis.limits
    axis.move_to(lo + 0.1 * (hi - lo))
    axis.set_velocity(2.0)
    axis.move_to(lo + 0.6 * (hi - lo), wait=False)
    assert axis.busy
    assert axis.wait_settled(10.0) == pytest.approx(lo + 0.6 * (hi - lo), abs=axis.tolerance_mm)


def test_limits_are_value_errors(axis):
    lo, hi = axis.limits
    with pytest.raises(ValueError, match="outside limits"):
        axis.move_to(hi + 1)
    with pytest.raises(ValueError, match="velocity"):
        axis.set_velocity(0)


def test_homing(axis):
    axis.move_to(sum(axis.limits) / 2)
    axis.home()
    assert not axis.busy


def test_stage_not_reaching_target_is_a_stage_error(axis):
    lo, hi = axis.limits
    axis.move_to(lo + 0.1 * (hi - lo))
    axis.fault(0.5)
    with pytest.raises(StageError, match="did not reach target"):
        axis.move_to(lo + 0.9 * (hi - lo))


def test_jammed_drive_times_out_and_is_stopped(axis):
    lo, hi = axis.limits
    axis.jam()
    t0 = time.monotonic()
    with pytest.raises(DeviceTimeout, match="not finished within 0.3 s"):
        axis.move_to(lo + 0.5 * (hi - lo), timeout_s=0.3)
    assert time.monotonic() - t0 < 3.0


def test_closed_axis_refuses(bench):
    ax = TwinStage(bench)
    with pytest.raises(DeviceStateError, match="not open"):
        ax.position
    with pytest.raises(DeviceStateError, match="not open"):
        ax.move_to(0.0)


def test_two_axes_share_one_controller_connection(gcs_emulator):
    with GCSStage(gcs_emulator.port) as st, GCSFocus(gcs_emulator.port) as fo:
        assert st._ctl is fo._ctl and st._ctl.refs == 2
        st.move_to(3.0)
        fo.move_to(1.5)
        assert st.position == pytest.approx(3.0) and fo.position == pytest.approx(1.5)
    assert gcs_emulator.port not in GCSController._registry


def test_gcs_error_codes_become_stage_errors(gcs_emulator):
    with GCSStage(gcs_emulator.port) as st:
        with pytest.raises(StageError, match="error 15 \\(Invalid axis identifier\\)"):
            st._c.send("MOV 9 1.0")
        with pytest.raises(StageError, match="error 7 \\(Position out of limits\\)"):
            st._c.send("MOV 1 1000")


def test_gcs_garbage_reply_is_a_protocol_error_then_recovers(gcs_emulator):
    with GCSStage(gcs_emulator.port) as st:
        gcs_emulator.garble_next_replies(1)
        with pytest.raises(ProtocolError):
            st.position
        assert st.position == pytest.approx(0.0)


def test_gcs_controller_vanishing_mid_move(gcs_emulator):
    st = GCSStage(gcs_emulator.port).open()
    st.move_to(20.0, wait=False)
    gcs_emulator.disconnect()
    with pytest.raises(DeviceDisconnected):
        st.wait_settled(2.0)
    st.close()


def test_gcs_unreferenced_axis_is_homed_on_open(gcs_emulator):
    assert not gcs_emulator.axes["1"].referenced
    with GCSStage(gcs_emulator.port):
        assert gcs_emulator.axes["1"].referenced and gcs_emulator.axes["1"].servo


def test_twin_axes_drive_the_bench(bench):
    with TwinStage(bench) as st, TwinFocus(bench) as fo:
        st.move_to(1.25)
        fo.move_to(-0.5)
    assert bench.stage_z == pytest.approx(1.25)
    assert bench.focus == pytest.approx(-0.5)
