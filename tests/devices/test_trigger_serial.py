"""Serial trigger driver against the firmware emulator on a pty (real pyserial, no loop://)."""
import threading
import time

import pytest

from slgui.devices.emulators.trigger_firmware import TriggerFirmwareEmulator
from slgui.devices.errors import DeviceDisconnected, DeviceTimeout, ProtocolError
from slgui.devices.serial_trigger import FirmwareError, SerialTrigger
from slgui.devices.trigger import TriggerConfig, TriggerState

from .trigger_protocol_cases import run_cases


def test_protocol_round_trips_on_the_emulator(trigger_emulator):
    assert run_cases(trigger_emulator.port) == []


def test_driver_identifies_configures_and_runs_a_counted_train(trigger_emulator):
    seen = []
    trigger_emulator.add_listener(lambda ch, i: seen.append((ch, i)))
    with SerialTrigger(trigger_emulator.port, timeout_s=1.0) as trig:
        info = trig.info()
        assert info.firmware == "1.0.0" and info.serial == "SN-EMU"
        cfg = trig.configure(10, 6250, 40, delay_us=0)
        assert cfg.frequency_hz == pytest.approx(160.0)
        t_start = time.monotonic()
        trig.start()
        st = trig.wait_done(10.0)
        assert st.state == TriggerState.DONE and st.sent == 40
        assert st.config == TriggerConfig(10, 6250, 40, 0)
    # proj then cam for every pulse, in order
    assert seen[:4] == [("proj", 0), ("cam", 0), ("proj", 1), ("cam", 1)]
    assert len(seen) == 80
    # 40 pulses at 6250 us * time_scale 0.05: paced by the period, not sent in a burst. The
    # firmware schedules pulse n at start + n * period, so however loaded the machine, the
    # last one cannot come before 39 periods after the start command (no wall-clock bound
    # from above: a late thread only makes it later)
    t = trigger_emulator.pulse_times
    assert t[-1] - t_start >= 39 * 6250e-6 * 0.05


def test_reconfiguring_across_shapes_keeps_width_below_period(trigger_emulator):
    with SerialTrigger(trigger_emulator.port) as trig:
        for w, p in [(5000, 9800), (10, 150), (120, 140), (10, 9800)]:
            assert trig.configure(w, p, 1) == TriggerConfig(w, p, 1)
            assert trig.status().config.width_us == w


def test_bad_values_are_value_errors_before_anything_is_sent(trigger_emulator):
    with SerialTrigger(trigger_emulator.port) as trig:
        n = len(trigger_emulator.received)
        with pytest.raises(ValueError, match="shorter than the period"):
            trig.configure(100, 100, 1)
        with pytest.raises(ValueError, match="period"):
            trig.configure(10, 50, 1)
        assert len(trigger_emulator.received) == n


def test_firmware_refusal_raises_with_the_code(trigger_emulator):
    with SerialTrigger(trigger_emulator.port) as trig:
        trig.configure(10, 1000, 0)
        trig.start()
        with pytest.raises(FirmwareError, match="error 4 \\(busy\\)") as ei:
            trig._cmd("WIDTH 20")          # the firmware refuses changes while running
        assert ei.value.code == 4
        trig.stop()


def test_line_noise_between_commands_is_discarded(trigger_emulator):
    with SerialTrigger(trigger_emulator.port) as trig:
        trigger_emulator.inject_garbage(b"\x00\xff noise \xfe\n junk")
        time.sleep(0.05)
        assert trig.status().state == TriggerState.IDLE


def test_garbled_reply_is_a_protocol_error_and_the_next_command_recovers(trigger_emulator):
    with SerialTrigger(trigger_emulator.port) as trig:
        trigger_emulator.garble_next_replies(1)
        with pytest.raises(ProtocolError, match="garbage"):
            trig.status()
        assert trig.status().state == TriggerState.IDLE


def test_silent_board_times_out(trigger_emulator):
    with SerialTrigger(trigger_emulator.port, timeout_s=0.3) as trig:
        trigger_emulator.drop_next_replies(1)
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeout, match="no reply to 'STATUS\\?'"):
            trig.status()
        assert time.monotonic() - t0 < 2.0


def test_disconnect_mid_sequence_is_a_clear_error():
    emu = TriggerFirmwareEmulator(time_scale=0.05).start()
    try:
        trig = SerialTrigger(emu.port, timeout_s=0.5).open()
        trig.configure(10, 6250, 0)
        trig.start()
        time.sleep(0.05)
        emu.disconnect()
        with pytest.raises(DeviceDisconnected, match="vanished"):
            trig.status()
        trig.close()          # closing a vanished board must not raise
        assert not trig.is_open
    finally:
        emu.stop()


def test_not_our_firmware_is_refused():
    class Other(TriggerFirmwareEmulator):
        def handle_line(self, raw):
            self.reply("OK Arduino,Blink,0,0.1")
    emu = Other().start()
    try:
        with pytest.raises(ProtocolError, match="is not an slgui trigger"):
            SerialTrigger(emu.port).open()
    finally:
        emu.stop()


def test_missing_port_is_device_not_found():
    from slgui.devices.errors import DeviceNotFound

    with pytest.raises(DeviceNotFound, match="cannot open serial port"):
        SerialTrigger("/dev/does-not-exist-slgui").open()


def test_arm_then_external_start_edge(trigger_emulator):
    with SerialTrigger(trigger_emulator.port) as trig:
        trig.configure(10, 1000, 3)
        trig.arm()
        assert trig.status().state == TriggerState.ARMED
        trigger_emulator.external_start()
        assert trig.wait_done(5.0).sent == 3


def test_stop_is_safe_in_every_state(trigger_emulator):
    trig = SerialTrigger(trigger_emulator.port)
    trig.stop()                                   # closed: no-op
    with trig:
        trig.stop()
        trig.configure(10, 1000, 0)
        trig.start()
        trig.stop()
        assert trig.status().state == TriggerState.IDLE


def test_wait_done_times_out_on_an_endless_train(trigger_emulator):
    with SerialTrigger(trigger_emulator.port) as trig:
        trig.configure(10, 1000, 0)
        trig.start()
        with pytest.raises(DeviceTimeout, match="not finished"):
            trig.wait_done(0.2)
