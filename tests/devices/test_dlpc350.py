"""DLPC350 (LightCrafter 4500) driver against the byte-level USB-HID fake."""
import struct

import numpy as np
import pytest

from slgui.devices.dlpc350 import DLPC350Error, DLPC350Projector
from slgui.devices.dlpc350.packing import pack_patterns, patterns_per_image, unpack_pattern
from slgui.devices.dlpc350.protocol import CMD, decode_header, encode_request
from slgui.devices.emulators.dlpc350_fake import FakeDLPC350
from slgui.devices.errors import DeviceDisconnected, DeviceStateError, DeviceTimeout, ProtocolError

from .conftest import patterns

RES = (16, 12)


@pytest.fixture
def rig7():
    pats = patterns(7, (RES[1], RES[0]))
    rgb, refs = pack_patterns(pats, 8)
    fake = FakeDLPC350(rgb)
    pj = DLPC350Projector(fake, resolution=RES, flash_images=rgb, timeout_s=0.3)
    with pj:
        yield pj, fake, pats


def test_write_request_bytes_follow_the_guide():
    (r,) = encode_request("DISP_MODE", b"\x01", seq=7)
    assert len(r) == 64
    assert r[:7] == bytes([0x40, 7, 3, 0, 0x1B, 0x1A, 0x01])   # reply flag, seq, len 3, CMD3 CMD2
    (q,) = encode_request("GET_VERSION", read=True)
    assert q[:6] == bytes([0xC0, 0, 2, 0, 0x05, 0x02])


def test_long_messages_continue_in_raw_reports():
    payload = bytes(range(256)) + bytes(128)                  # 128 pattern LUT entries
    reps = encode_request("MBOX_DATA", payload, seq=1)
    assert len(reps) == 7 and all(len(x) == 64 for x in reps)
    h = decode_header(reps[0])
    assert h.length == 2 + 384
    text = b"".join([reps[0][4:]] + reps[1:])[: h.length]
    assert text[:2] == struct.pack("<H", CMD["MBOX_DATA"][0]) and text[2:] == payload


def test_wrong_payload_size_is_rejected_host_side():
    with pytest.raises(ValueError, match="takes 8 payload bytes"):
        encode_request("PAT_EXPO_PRD", b"\x00")


@pytest.mark.parametrize("depth", [1, 2, 4, 8])
def test_packing_round_trip_and_bit_planes(depth):
    per = patterns_per_image(depth)
    rng = np.random.default_rng(depth)
    pats = [rng.integers(0, 1 << depth, (4, 5), dtype=np.uint8) for _ in range(per + 2)]
    rgb, refs = pack_patterns(pats, depth)
    assert len(rgb) == 2 and refs[per] == (1, 0)
    for p, (k, n) in zip(pats, refs):
        assert np.array_equal(unpack_pattern(rgb[k], n, depth), p)
    if depth == 8:      # guide: pattern 0 = G7:0, 1 = R7:0, 2 = B7:0; images stored RGB
        assert np.array_equal(rgb[0][..., 1], pats[0]) and np.array_equal(rgb[0][..., 0], pats[1])


def test_packing_rejects_unsupported_depths_and_values():
    with pytest.raises(ValueError, match="bit depths"):
        patterns_per_image(3)
    with pytest.raises(ValueError, match="outside 0..1"):
        pack_patterns([np.full((2, 2), 2, np.uint8)], 1)


def test_open_reads_version_status_and_blanks(rig7):
    pj, fake, _ = rig7
    assert pj.info().firmware == "3.0.0"
    names = [n for n, _ in fake.log]
    assert names[:3] == ["GET_VERSION", "STATUS_HW", "NUM_IMAGE_IN_FLASH"]
    assert fake.led_enable == 0 and fake.disp_mode == 1 and not fake.running


def test_sequence_is_programmed_validated_and_advances_per_trigger(rig7):
    pj, fake, pats = rig7
    pj.set_illumination(8333, 9800)
    assert fake.exposure_us == 8333 and fake.period_us == 9800
    pj.preload(pats)
    order = [0, 0, 3, 4, 6, 1]
    pj.start_sequence(order)
    entries = fake.lut_entries()
    assert [e.trig_type for e in entries] == [1] * 6                  # external positive
    assert [e.bit_depth for e in entries] == [8] * 6
    assert [e.buf_swap for e in entries] == [True, False, True, False, True, True]
    assert fake.image_lut == [0, 1, 2, 0]
    shown = []
    fake.add_listener(lambda img: shown.append(img))
    for _ in order:
        fake.trigger_in()
    assert len(shown) == len(order)
    assert all(np.array_equal(s, pats[i]) for s, i in zip(shown, order))
    with pytest.raises(DeviceStateError, match="stop the sequence"):
        pj.read_pattern_lut()
    fake.trigger_in()                                      # past the end: sequence stops
    assert not fake.running
    assert pj.read_pattern_lut() == fake.pattern_lut      # read back through mailbox 2


def test_two_entry_image_lut_quirk(rig7):
    pj, fake, pats = rig7
    pj.preload(pats)
    pj.start_sequence([0, 3])              # images 0 and 1
    assert fake.image_lut == [0, 1]        # driver pre-swapped, firmware swapped back
    assert ("MBOX_DATA", b"\x01\x00") in fake.log


def test_show_runs_a_one_pattern_repeating_sequence(rig7):
    pj, fake, pats = rig7
    pj.show(pats[5])
    assert fake.running and np.array_equal(fake.current_pattern(), pats[5])
    pj.blank()
    assert not fake.running and fake.led_enable == 0 and fake.current_pattern() is None


def test_patterns_not_in_flash_are_refused(rig7):
    pj, _, _ = rig7
    with pytest.raises(ValueError, match="pattern 0 is not in the projector's flash"):
        pj.preload([np.zeros((RES[1], RES[0]), np.uint8) + 7])


def test_exposure_rules_are_checked_before_sending(rig7):
    pj, _, _ = rig7
    with pytest.raises(ValueError, match="at least 8333 us"):
        pj.set_illumination(1000, 1000)
    with pytest.raises(ValueError, match="230 us shorter"):
        pj.set_illumination(9000, 9100)


def test_firmware_validation_failure_is_reported(rig7):
    pj, fake, pats = rig7
    pj.preload(pats)
    pj._illum = (500.0, 500.0)             # bypass the host check: the firmware must refuse
    with pytest.raises(DLPC350Error, match="exposure or frame period settings are invalid"):
        pj.start_sequence([0, 1])


def test_nack_for_unknown_command(rig7):
    pj, fake, _ = rig7
    seq = 0x33
    raw = struct.pack("<BBHH", 0x40, seq, 3, 0x1A77) + b"\x00"
    fake.write(raw.ljust(64, b"\0"))
    h = decode_header(fake.read(0.1))
    assert h.nack and h.seq == seq


def test_power_maps_to_led_current(rig7):
    pj, fake, _ = rig7
    pj.set_power(0.25)                     # thesis Table 19: 25 % projection power
    assert fake.led_current == (64, 64, 64)


def test_garbled_and_missing_replies(rig7):
    pj, fake, _ = rig7
    fake.garble_next_reply()
    with pytest.raises(ProtocolError):
        pj.set_power(0.5)
    while fake.read(0.01) is not None:
        pass
    fake.drop_next_reply()
    with pytest.raises(DeviceTimeout, match="no reply to LED_CURRENT"):
        pj.set_power(0.5)


def test_unplugged_board(rig7):
    pj, fake, _ = rig7
    fake.vanish()
    with pytest.raises(DeviceDisconnected):
        pj.set_power(0.5)
    pj.close()                             # closing a vanished board does not raise


def test_flash_count_mismatch_is_a_value_error():
    rgb, _ = pack_patterns(patterns(4, (RES[1], RES[0])), 8)
    fake = FakeDLPC350(rgb[:1])
    with pytest.raises(ValueError, match="lists 2 flash images but the device holds 1"):
        DLPC350Projector(fake, resolution=RES, flash_images=rgb).open()
