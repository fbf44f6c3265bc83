"""Trigger controller contract: the twin trigger and the serial driver on the firmware emulator."""
import pytest

from slgui.devices.capabilities import TriggerCaps
from slgui.devices.errors import DeviceStateError
from slgui.devices.serial_trigger import SerialTrigger
from slgui.devices.trigger import TriggerConfig, TriggerController, TriggerState
from slgui.devices.twin import TwinTrigger


@pytest.fixture(params=["twin", "serial"])
def trigger(request, bench, trigger_emulator):
    pulses = []
    bench.connect("cam", pulses.append)
    if request.param == "twin":
        t = TwinTrigger(bench, time_scale=0.05)
    else:
        trigger_emulator.add_listener(lambda ch, i: bench.pulse(ch, i))
        t = SerialTrigger(trigger_emulator.port)
    with t:
        yield t, pulses


def test_description(trigger):
    t, _ = trigger
    assert isinstance(t, TriggerController) and t.role == "trigger"
    assert TriggerCaps.PULSE_TRAIN in t.capabilities() and TriggerCaps.STATUS in t.capabilities()


def test_counted_train_reaches_the_camera_input(trigger):
    t, pulses = trigger
    assert t.configure(10, 9800, 12) == TriggerConfig(10, 9800, 12)
    t.start()
    st = t.wait_done(10.0)
    assert st.state == TriggerState.DONE and st.sent == 12
    assert pulses == list(range(12))


def test_endless_train_stops_on_request(trigger):
    t, pulses = trigger
    t.configure(10, 1000, 0)
    t.start()
    assert t.status().state == TriggerState.RUNNING
    with pytest.raises(DeviceStateError, match="stop before reconfiguring"):
        t.configure(10, 2000, 0)
    t.stop()
    n = len(pulses)
    assert t.status().state == TriggerState.IDLE
    import time
    time.sleep(0.05)
    assert len(pulses) <= n + 1


def test_invalid_configuration_is_a_value_error(trigger):
    t, _ = trigger
    for bad in [dict(width_us=0), dict(period_us=50), dict(count=-1), dict(width_us=10, period_us=10),
                dict(delay_us=99999)]:
        with pytest.raises(ValueError):
            t.configure(**{**dict(width_us=10, period_us=6250, count=1), **bad})
