"""DLPC350 (LightCrafter 4500) projector driver: pattern sequences from flash, hardware trigger.

Workflow (TI's recommended order, programmer's guide "pattern sequence" chapter): stop the
sequence, pattern display mode (DISP_MODE 0x1A1B = 1), source internal flash
(PAT_DISP_MODE 0x1A22 = 3), trigger mode 1 (PAT_TRIG_MODE 0x1A23), exposure and period
(PAT_EXPO_PRD 0x1A29), LUT sizes (PAT_CONFIG 0x1A31), pattern LUT through mailbox 2 and
image LUT through mailbox 1 (MBOX_CONTROL 0x1A33 / MBOX_ADDRESS 0x1A32 / MBOX_DATA
0x1A34), validate (LUT_VALID 0x1A1A, poll until bit 7 clears, bits 0-1 = errors), start
(PAT_START_STOP 0x1A24 = 2). Each LUT entry triggers on a rising TRIG_IN_1 edge (the
trigger controller's PROJ_OUT), so one pulse shows one pattern.

Images: the DLPC350 cannot take arbitrary pattern images over USB; they live in flash as
packed 24-bit images (``packing.pack_patterns`` builds them for TI's firmware tool). The
driver is given the same packed images (``flash_images``) and ``preload(images)`` maps
every requested pattern to its (flash image, pattern number); a pattern that is not in
flash is a ``ValueError`` naming it. ``show(image)`` runs a one-entry repeating sequence.
Blanking stops the sequence and switches the LEDs off (LED_ENABLE 0x1A07 manual, all off).
"""
from __future__ import annotations

import hashlib
import struct
import time
from typing import Sequence

import numpy as np

from ..base import DeviceInfo
from ..capabilities import ProjectorCaps
from ..errors import DeviceStateError, DeviceTimeout, ProtocolError
from ..projector import Projector, SequenceTrigger
from .packing import patterns_per_image, unpack_pattern
from .protocol import (MIN_EXPOSURE_US, REPORT_SIZE, DLPC350Error, decode_header,
                       encode_request, lut_valid_problems)
from .transport import HidapiTransport, HidTransport

__all__ = ["DLPC350Projector", "MAX_LUT_ENTRIES", "MAX_IMAGE_LUT_ENTRIES"]

MAX_LUT_ENTRIES = 128
MAX_IMAGE_LUT_ENTRIES = 64
LED_SELECT = {"red": 1, "green": 2, "yellow": 3, "blue": 4, "magenta": 5, "cyan": 6, "white": 7}


def _digest(a: np.ndarray) -> bytes:
    a = np.ascontiguousarray(a, dtype=np.uint8)
    return hashlib.blake2b(a.tobytes() + str(a.shape).encode(), digest_size=16).digest()


class DLPC350Projector(Projector):
    driver = "dlpc350"

    def __init__(self, transport: HidTransport | None = None, *, path: str | None = None,
                 serial: str | None = None, resolution: tuple[int, int] = (912, 1140),
                 flash_images: Sequence[np.ndarray] = (), bit_depth: int = 8,
                 led: str = "white", timeout_s: float = 1.0, name: str | None = None):
        super().__init__(name or "dlpc350")
        self.transport = transport or HidapiTransport(path=path, serial=serial)
        self._res = (int(resolution[0]), int(resolution[1]))
        patterns_per_image(bit_depth)
        self._depth = int(bit_depth)
        if led not in LED_SELECT:
            raise ValueError(f"DLPC350 LED must be one of {sorted(LED_SELECT)}, got {led!r}")
        self.led = led
        self.timeout_s = float(timeout_s)
        self.flash_images = [np.asarray(im, np.uint8) for im in flash_images]
        self._index: dict[bytes, tuple[int, int]] = {}
        per = patterns_per_image(self._depth)
        for k, rgb in enumerate(self.flash_images):
            if rgb.shape != (self._res[1], self._res[0], 3):
                raise ValueError(f"flash image {k} has shape {rgb.shape}, expected "
                                 f"({self._res[1]}, {self._res[0]}, 3)")
            for n in range(per):
                self._index.setdefault(_digest(unpack_pattern(rgb, n, self._depth)), (k, n))
        self._refs: list[tuple[int, int]] = []
        self._seq = 0
        self._version = 0
        self._illum = (float(MIN_EXPOSURE_US[self._depth]),) * 2
        self._power = 1.0

    # -- description ---------------------------------------------------------------------
    def capabilities(self) -> ProjectorCaps:
        return (ProjectorCaps.SHOW_IMAGE | ProjectorCaps.PRELOAD | ProjectorCaps.SEQUENCE |
                ProjectorCaps.TRIGGER_INPUT | ProjectorCaps.TRIGGER_OUTPUT |
                ProjectorCaps.ILLUMINATION_TIME | ProjectorCaps.POWER)

    @property
    def resolution(self) -> tuple[int, int]:
        return self._res

    @property
    def bit_depth(self) -> int:
        return self._depth

    def max_preload(self) -> int:
        return MAX_LUT_ENTRIES

    def info(self) -> DeviceInfo:
        v = self._version
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name,
                          model="DLPC350 / LightCrafter 4500",
                          firmware=f"{v >> 24}.{(v >> 16) & 0xFF}.{v & 0xFFFF}",
                          extra={"transport": self.transport.describe(),
                                 "flash_images": len(self.flash_images)})

    # -- wire ------------------------------------------------------------------------------
    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFF
        return self._seq

    def _reply(self, cmd: str, seq: int | None) -> tuple[bytes, bool]:
        first = self.transport.read(self.timeout_s)
        if first is None:
            raise DeviceTimeout(f"DLPC350 {self.name!r}: no reply to {cmd} within "
                                f"{self.timeout_s:g} s")
        h = decode_header(first)
        if seq is not None and h.seq != seq:
            raise ProtocolError(f"DLPC350 {self.name!r}: reply to {cmd} has sequence "
                                f"{h.seq}, expected {seq}")
        data = first[4: 4 + h.length]
        while len(data) < h.length:
            more = self.transport.read(self.timeout_s)
            if more is None:
                raise DeviceTimeout(f"DLPC350 {self.name!r}: reply to {cmd} cut short")
            data += more[: h.length - len(data)]
        return data, h.nack

    def write(self, cmd: str, payload: bytes = b"") -> None:
        """One write command, acknowledged; nack -> :class:`DLPC350Error`."""
        seq = self._next_seq()
        for r in encode_request(cmd, payload, reply=True, seq=seq):
            self.transport.write(r)
        _, nack = self._reply(cmd, seq)
        if nack:
            raise DLPC350Error(f"DLPC350 {self.name!r} refused {cmd} (payload {payload.hex()})")

    def read(self, cmd: str, param: bytes = b"") -> bytes:
        seq = 0  # TI's reference code sends reads with sequence 0
        for r in encode_request(cmd, param, read=True, seq=seq):
            self.transport.write(r)
        data, nack = self._reply(cmd, seq)
        if nack or not data:
            raise DLPC350Error(f"DLPC350 {self.name!r} refused read of {cmd}")
        return data

    # -- hooks -------------------------------------------------------------------------------
    def _do_open(self) -> None:
        self.transport.open()
        try:
            while self.transport.read(0.01) is not None:   # drop stale reports
                pass
            self._version = struct.unpack("<I", self.read("GET_VERSION")[:4])[0]
            hw = self.read("STATUS_HW")[0]
            if not hw & 0x01:
                raise DLPC350Error(f"DLPC350 {self.name!r}: internal initialisation failed "
                                   f"(hardware status 0x{hw:02x})")
            n = self.read("NUM_IMAGE_IN_FLASH")[0]
            if self.flash_images and n != len(self.flash_images):
                raise ValueError(f"DLPC350 {self.name!r}: profile lists {len(self.flash_images)} "
                                 f"flash images but the device holds {n}")
            self.write("POWER_CONTROL", b"\x00")
            self.write("PAT_START_STOP", b"\x00")
            self.write("LED_ENABLE", b"\x00")
            self.write("DISP_MODE", b"\x01")
        except BaseException:
            self.transport.close()
            raise

    def _do_release(self) -> None:
        self.transport.close()

    def _do_blank(self, timeout_s: float) -> None:
        self.write("PAT_START_STOP", b"\x00")
        self.write("LED_ENABLE", b"\x00")

    def _refs_for(self, images: Sequence[np.ndarray]) -> list[tuple[int, int]]:
        refs = []
        for i, im in enumerate(images):
            ref = self._index.get(_digest(im))
            if ref is None:
                raise ValueError(f"DLPC350 {self.name!r}: pattern {i} is not in the projector's "
                                 f"flash ({len(self.flash_images)} images); pack it with "
                                 f"slgui.devices.dlpc350.packing.pack_patterns and reflash")
            refs.append(ref)
        return refs

    def _do_preload(self, images: list[np.ndarray]) -> None:
        self._refs = self._refs_for(images)

    def _do_show(self, image: np.ndarray, timeout_s: float) -> None:
        ref = self._refs_for([image])[0]
        self._program([ref], trig_type=0, repeat=True)
        self.write("PAT_START_STOP", b"\x02")

    def _do_show_index(self, index: int, timeout_s: float) -> None:
        self._program([self._refs[index]], trig_type=0, repeat=True)
        self.write("PAT_START_STOP", b"\x02")

    def _do_start_sequence(self, order: list[int], trigger: str, repeat: bool) -> None:
        refs = [self._refs[i] for i in order]
        self._program(refs, trig_type=1 if trigger == SequenceTrigger.EXTERNAL else 0,
                      repeat=repeat)
        self.write("PAT_START_STOP", b"\x02")
        main = self.read("STATUS_MAIN")[0]
        if not main & 0x02:
            raise DLPC350Error(f"DLPC350 {self.name!r}: sequencer did not start "
                               f"(main status 0x{main:02x})")

    def _do_stop_sequence(self) -> None:
        self.write("PAT_START_STOP", b"\x00")

    def _program(self, refs: list[tuple[int, int]], trig_type: int, repeat: bool) -> None:
        if len(refs) > MAX_LUT_ENTRIES:
            raise ValueError(f"DLPC350 sequences hold at most {MAX_LUT_ENTRIES} patterns, "
                             f"got {len(refs)}")
        words, image_lut, prev = [], [], None
        for k, n in refs:
            swap = k != prev
            if swap:
                image_lut.append(k)
            prev = k
            w = (trig_type & 3) | (n & 0x3F) << 2 | (self._depth & 0xF) << 8 | \
                (LED_SELECT[self.led] & 7) << 12 | (1 << 18 if swap else 0)
            words.append(w)
        if len(image_lut) > MAX_IMAGE_LUT_ENTRIES:
            raise ValueError(f"DLPC350 sequence swaps images {len(image_lut)} times "
                             f"(max {MAX_IMAGE_LUT_ENTRIES}); reorder the pattern set")
        e, p = (int(round(x)) for x in self._illum)
        self.write("PAT_START_STOP", b"\x00")
        self.write("DISP_MODE", b"\x01")
        self.write("PAT_DISP_MODE", b"\x03")
        self.write("PAT_TRIG_MODE", b"\x01")
        self.write("PAT_EXPO_PRD", struct.pack("<II", e, p))
        self.write("PAT_CONFIG", bytes([len(words) - 1, 1 if repeat else 0, len(words) - 1,
                                        len(image_lut) - 1]))
        self.write("MBOX_CONTROL", b"\x02")
        self.write("MBOX_ADDRESS", b"\x00")
        self.write("MBOX_DATA", b"".join(struct.pack("<I", w)[:3] for w in words))
        self.write("MBOX_CONTROL", b"\x00")
        self.write("MBOX_CONTROL", b"\x01")
        self.write("MBOX_ADDRESS", b"\x00")
        lut = image_lut[::-1] if len(image_lut) == 2 else image_lut   # firmware quirk (TI API)
        self.write("MBOX_DATA", bytes(lut))
        self.write("MBOX_CONTROL", b"\x00")
        self.write("LED_ENABLE", b"\x08")
        self._validate()

    def _validate(self) -> None:
        self.write("LUT_VALID", b"\x00")
        deadline = time.monotonic() + max(self.timeout_s, 0.5)
        while True:
            st = self.read("LUT_VALID")[0]
            if not st & 0x80:
                break
            if time.monotonic() > deadline:
                raise DeviceTimeout(f"DLPC350 {self.name!r}: sequence validation did not finish")
            time.sleep(0.01)
        if st & 0x03:
            raise DLPC350Error(f"DLPC350 {self.name!r}: pattern sequence invalid: "
                               + "; ".join(lut_valid_problems(st & 0x03)))
        warn = lut_valid_problems(st & 0x1C)
        if warn:
            self.log.warning("sequence validation: %s", "; ".join(warn))

    def _do_get_illumination(self) -> float:
        return self._illum[0]

    def _do_set_illumination(self, illumination_us: float, period_us: float) -> None:
        e, p = int(round(illumination_us)), int(round(period_us))
        lo = MIN_EXPOSURE_US[self._depth]
        if e < lo:
            raise ValueError(f"DLPC350: {self._depth}-bit patterns need at least {lo} us "
                             f"exposure, got {e} us")
        if not (e == p or e <= p - 230):
            raise ValueError(f"DLPC350: exposure {e} us must equal the period {p} us or be "
                             f"at least 230 us shorter")
        self._illum = (float(e), float(p))
        self.write("PAT_EXPO_PRD", struct.pack("<II", e, p))

    def _do_get_power(self) -> float:
        return self._power

    def _do_set_power(self, fraction: float) -> None:
        v = int(round(fraction * 255))
        self.write("LED_CURRENT", bytes([v, v, v]))
        self._power = fraction

    # -- extras ------------------------------------------------------------------------------
    def read_pattern_lut(self) -> list[int]:
        """Pattern LUT words as stored in the controller (read back through mailbox 2)."""
        with self._lock:
            self._require_open()
            if self._sequence_running and self.read("PAT_START_STOP")[0] == 2:
                raise DeviceStateError(f"DLPC350 {self.name!r}: stop the sequence before reading "
                                       f"its LUT (the mailbox is locked while it runs)")
            self.write("MBOX_CONTROL", b"\x02")
            self.write("MBOX_ADDRESS", b"\x00")
            data = self.read("MBOX_DATA")
            self.write("MBOX_CONTROL", b"\x00")
        return [data[i] | data[i + 1] << 8 | data[i + 2] << 16 for i in range(0, len(data) - 2, 3)]
