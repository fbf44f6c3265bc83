"""Byte-level fake of a DLPC350 (LightCrafter 4500) behind its USB-HID interface.

It implements :class:`~slgui.devices.dlpc350.transport.HidTransport`: the driver writes
64-byte reports and reads reply reports exactly as over hidapi. The fake parses headers,
reassembles multi-report messages, executes the command subset in
:data:`~slgui.devices.dlpc350.protocol.CMD`, nacks unknown commands or wrong payload
sizes, and validates pattern sequences like the firmware (exposure vs period and bit
depth, pattern numbers, image indices). Flash holds packed 24-bit images; a TRIG_IN_1
pulse (:meth:`trigger_in`) advances a running externally-triggered sequence, and
listeners see each displayed pattern (so the digital twin can render it).

Faults: :meth:`vanish` (USB unplugged), :meth:`garble_next_reply`, :meth:`drop_next_reply`.
"""
from __future__ import annotations

import collections
import struct
import threading
import time
from typing import Callable, Sequence

import numpy as np

from ..dlpc350.packing import patterns_per_image, unpack_pattern
from ..dlpc350.protocol import (CMD, CODE_TO_NAME, FLAG_NACK, FLAG_READ, FLAG_REPLY,
                                HEADER_SIZE, MIN_EXPOSURE_US, REPORT_SIZE)
from ..dlpc350.transport import HidTransport
from ..errors import DeviceDisconnected

__all__ = ["FakeDLPC350", "LutEntry"]


class LutEntry(tuple):
    """Decoded 24-bit pattern LUT word (guide table "pattern LUT entry")."""

    __slots__ = ()
    _fields = ("trig_type", "pattern", "bit_depth", "led", "invert", "insert_black",
               "buf_swap", "trig_out_prev")

    def __new__(cls, word: int):
        return super().__new__(cls, (word & 3, (word >> 2) & 0x3F, (word >> 8) & 0xF,
                                     (word >> 12) & 7, bool(word & (1 << 16)),
                                     bool(word & (1 << 17)), bool(word & (1 << 18)),
                                     bool(word & (1 << 19))))

    def __getattr__(self, name):
        try:
            return self[self._fields.index(name)]
        except ValueError:
            raise AttributeError(name) from None


class FakeDLPC350(HidTransport):
    def __init__(self, flash_images: Sequence[np.ndarray] = (), version: int = 0x03000000,
                 time_scale: float = 1.0):
        self.flash = [np.asarray(im, np.uint8) for im in flash_images]
        for im in self.flash:
            if im.ndim != 3 or im.shape[2] != 3:
                raise ValueError("flash images must be (H, W, 3) packed RGB")
        self.version = version
        self.time_scale = float(time_scale)
        self.opened = False
        self.gone = False
        self._rx: list[bytes] = []          # reports of the message being received
        self._need = 0
        self._out: collections.deque[bytes] = collections.deque()
        self._cv = threading.Condition()
        self._garble = 0
        self._drop = 0
        self.log: list[tuple[str, bytes]] = []   # (command name, payload) of every request
        # device state
        self.power_standby = 0
        self.disp_mode = 0
        self.pat_source = 3
        self.trig_mode = 1
        self.exposure_us = 8333
        self.period_us = 8333
        self.pat_config = (0, 0, 0, 0)           # raw bytes: entries-1, repeat, pats-1, imgs-1
        self.mbox = 0
        self.mbox_addr = 0
        self.pattern_lut: list[int] = []
        self.image_lut: list[int] = []
        self.led_enable = 0x08
        self.led_current = (255, 255, 255)
        self.trig_out1 = (0, 0xBB, 0xBB)
        self.trig_in1_delay = 0
        self.validated = False
        self.lut_status = 0
        self.start_stop = 0
        self.loaded_image = 0
        # display state
        self.position = -1
        self.image_ptr = -1
        self.displayed: list[tuple[int, int]] = []   # (flash image, pattern number) shown
        self.triggers = 0
        self._listeners: list[Callable[[np.ndarray | None], None]] = []
        self._internal_thread: threading.Thread | None = None
        self._internal_run = 0
        self.state_lock = threading.RLock()

    # -- HidTransport --------------------------------------------------------------------
    def describe(self) -> str:
        return "fake-dlpc350"

    def open(self) -> None:
        if self.gone:
            raise DeviceDisconnected("DLPC350 fake: device unplugged")
        self.opened = True

    def close(self) -> None:
        self.opened = False
        self._stop_internal()

    def write(self, report: bytes) -> None:
        if self.gone or not self.opened:
            raise DeviceDisconnected("DLPC350: HID write failed (device gone)")
        report = bytes(report)
        if len(report) != REPORT_SIZE:
            raise ValueError(f"HID report must be {REPORT_SIZE} bytes, got {len(report)}")
        if not self._rx:
            flags, seq, length = struct.unpack_from("<BBH", report, 0)
            self._need = HEADER_SIZE + length
        self._rx.append(report)
        if len(self._rx) * REPORT_SIZE >= self._need:
            msg = b"".join(self._rx)[: self._need]
            self._rx = []
            self._execute(msg)

    def read(self, timeout_s: float) -> bytes | None:
        if self.gone:
            raise DeviceDisconnected("DLPC350: HID read failed (device gone)")
        with self._cv:
            if not self._out:
                self._cv.wait(timeout_s)
            if not self._out:
                return None
            return self._out.popleft()

    # -- faults --------------------------------------------------------------------------
    def vanish(self) -> None:
        self.gone = True
        self._stop_internal()

    def garble_next_reply(self, n: int = 1) -> None:
        self._garble += n

    def drop_next_reply(self, n: int = 1) -> None:
        self._drop += n

    # -- display ---------------------------------------------------------------------------
    def add_listener(self, fn: Callable[[np.ndarray | None], None]) -> None:
        """``fn(pattern)`` whenever the displayed pattern changes (``None`` = dark)."""
        self._listeners.append(fn)

    def _notify(self, img) -> None:
        for fn in list(self._listeners):
            fn(img)

    @property
    def running(self) -> bool:
        return self.start_stop == 2

    def lut_entries(self) -> list[LutEntry]:
        return [LutEntry(w) for w in self.pattern_lut]

    def current_pattern(self) -> np.ndarray | None:
        """The mono pattern on the DMD now (``None`` when dark or stopped)."""
        with self.state_lock:
            if not self.running or self.position < 0 or not (self.led_enable & 0x08 or
                                                             self.led_enable & 0x07):
                return None
            e = LutEntry(self.pattern_lut[self.position])
            img = unpack_pattern(self.flash[self.image_lut[self.image_ptr]], e.pattern, e.bit_depth)
            return (255 - img if e.invert else img).astype(np.uint8) if e.bit_depth == 8 else \
                (img * (255 // ((1 << e.bit_depth) - 1))).astype(np.uint8)

    def trigger_in(self) -> None:
        """A rising edge on TRIG_IN_1: advance an externally triggered sequence."""
        with self.state_lock:
            self.triggers += 1
            if not self.running or self.trig_mode != 1:
                return
            self._advance()
        self._notify(self.current_pattern())

    def _advance(self) -> None:
        n = self.pat_config[0] + 1
        repeat = bool(self.pat_config[1])
        nxt = self.position + 1
        if nxt >= n:
            if not repeat:
                self.start_stop = 0
                self.position = -1
                return
            nxt = 0
            self.image_ptr = -1
        e = LutEntry(self.pattern_lut[nxt])
        if e.buf_swap or self.image_ptr < 0:
            self.image_ptr = (self.image_ptr + 1) % max(1, len(self.image_lut))
        self.position = nxt
        self.displayed.append((self.image_lut[self.image_ptr], e.pattern))

    def _internal_loop(self, run_id: int) -> None:
        while True:
            time.sleep(self.period_us * 1e-6 * self.time_scale)
            with self.state_lock:
                if run_id != self._internal_run or not self.running:
                    return
                self._advance()
            self._notify(self.current_pattern())

    def _stop_internal(self) -> None:
        self._internal_run += 1
        t = self._internal_thread
        if t is not None and t is not threading.current_thread():
            t.join(timeout=2.0)
        self._internal_thread = None

    # -- protocol ----------------------------------------------------------------------------
    def _queue(self, flags: int, seq: int, data: bytes = b"") -> None:
        if self._drop:
            self._drop -= 1
            return
        msg = struct.pack("<BBH", flags, seq, len(data)) + data
        reports = [msg[i:i + REPORT_SIZE].ljust(REPORT_SIZE, b"\0")
                   for i in range(0, max(len(msg), 1), REPORT_SIZE)]
        if self._garble:
            self._garble -= 1
            reports = [bytes([0xFF, 0xFF, 0xFF, 0xFF]) + r[4:] for r in reports]
        with self._cv:
            self._out.extend(reports)
            self._cv.notify_all()

    def _execute(self, msg: bytes) -> None:
        flags, seq, length = struct.unpack_from("<BBH", msg, 0)
        text = msg[HEADER_SIZE:]
        if length < 2:
            return self._queue(FLAG_NACK | (flags & FLAG_READ), seq)
        code = struct.unpack_from("<H", text, 0)[0]
        payload = text[2:length]
        name = CODE_TO_NAME.get(code)
        self.log.append((name or f"0x{code:04X}", bytes(payload)))
        is_read = bool(flags & FLAG_READ)
        want_reply = bool(flags & FLAG_REPLY) or is_read
        try:
            if name is None:
                raise _Nack(f"unknown command 0x{code:04X}")
            with self.state_lock:
                data = self._read(name, payload) if is_read else self._write(name, payload)
        except _Nack:
            if want_reply:
                self._queue(FLAG_NACK | (FLAG_READ if is_read else 0), seq)
            return
        if is_read:
            self._queue(FLAG_READ, seq, data)
        elif want_reply:
            self._queue(0, seq)

    def _write(self, name: str, p: bytes) -> bytes:
        want = CMD[name][1]
        if want is not None and len(p) != want:
            raise _Nack(f"{name}: {len(p)} payload bytes")
        if name in ("PAT_TRIG_MODE", "PAT_DISP_MODE", "PAT_EXPO_PRD", "PAT_CONFIG",
                    "MBOX_CONTROL", "MBOX_ADDRESS", "MBOX_DATA", "DISP_MODE") and self.running:
            raise _Nack(f"{name} while the sequence runs")
        if name == "POWER_CONTROL":
            self.power_standby = p[0] & 1
        elif name == "DISP_MODE":
            self.disp_mode = p[0] & 1
            self.validated = False
        elif name == "PAT_DISP_MODE":
            if p[0] not in (0, 3):
                raise _Nack("pattern source")
            self.pat_source = p[0]
            self.validated = False
        elif name == "PAT_TRIG_MODE":
            if p[0] > 4:
                raise _Nack("trigger mode")
            self.trig_mode = p[0]
            self.validated = False
        elif name == "PAT_EXPO_PRD":
            self.exposure_us, self.period_us = struct.unpack("<II", p)
            self.validated = False
        elif name == "PAT_CONFIG":
            self.pat_config = tuple(p)
            self.validated = False
        elif name == "MBOX_CONTROL":
            if p[0] > 3:
                raise _Nack("mailbox")
            self.mbox = p[0]
            self.mbox_addr = 0
        elif name == "MBOX_ADDRESS":
            if p[0] > 127:
                raise _Nack("mailbox address")
            self.mbox_addr = p[0]
        elif name == "MBOX_DATA":
            if self.mbox == 2:
                if len(p) % 3:
                    raise _Nack("pattern LUT data not a multiple of 3 bytes")
                words = [p[i] | p[i + 1] << 8 | p[i + 2] << 16 for i in range(0, len(p), 3)]
                lut = self.pattern_lut[: self.mbox_addr]
                self.pattern_lut = lut + words
            elif self.mbox == 1:
                entries = list(p)
                if len(entries) == 2:      # firmware stores a 2-entry image LUT swapped
                    entries = entries[::-1]
                self.image_lut = self.image_lut[: self.mbox_addr] + entries
            else:
                raise _Nack("mailbox not open")
            self.validated = False
        elif name == "LUT_VALID":
            self.lut_status = self._validate()
            self.validated = (self.lut_status & 0x03) == 0
        elif name == "PAT_START_STOP":
            act = p[0] & 3
            if act == 2:
                if not (self.validated and self.disp_mode == 1):
                    raise _Nack("start without a validated pattern sequence")
                if self.start_stop == 0:
                    self.position = -1
                    self.image_ptr = -1
                self.start_stop = 2
                if self.trig_mode == 1 and self.pattern_lut and \
                        LutEntry(self.pattern_lut[0]).trig_type == 0:
                    self._advance()              # internal trigger: first pattern at once
                    self._notify(self.current_pattern())
                    self._stop_internal()
                    self._internal_run += 1
                    self._internal_thread = threading.Thread(
                        target=self._internal_loop, args=(self._internal_run,), daemon=True)
                    self._internal_thread.start()
            else:
                self._stop_internal()
                self.start_stop = act
                if act == 0:
                    self.position = -1
                self._notify(None)
        elif name == "LED_ENABLE":
            self.led_enable = p[0] & 0x0F
            if not self.led_enable:
                self._notify(None)
        elif name == "LED_CURRENT":
            self.led_current = tuple(p)
        elif name == "TRIG_OUT1_CTL":
            self.trig_out1 = tuple(p)
        elif name == "TRIG_IN1_DELAY":
            self.trig_in1_delay = struct.unpack("<I", p)[0]
        elif name == "IMAGE_LOAD":
            if p[0] >= len(self.flash):
                raise _Nack("image index")
            self.loaded_image = p[0]
        else:
            raise _Nack(f"{name} is read-only")
        return b""

    def _read(self, name: str, p: bytes) -> bytes:
        if name == "GET_VERSION":
            return struct.pack("<IIII", self.version, 0x00020000, 0, 0)
        if name == "STATUS_HW":
            return bytes([0x01])             # bit 0: internal initialisation successful
        if name == "STATUS_SYS":
            return bytes([0x01])             # bit 0: internal memory test passed
        if name == "STATUS_MAIN":
            return bytes([(0x02 if self.running else 0x00)])   # bit 1: sequencer running
        if name == "NUM_IMAGE_IN_FLASH":
            return bytes([len(self.flash)])
        if name == "LUT_VALID":
            return bytes([self.lut_status & 0x7F])
        if name == "DISP_MODE":
            return bytes([self.disp_mode])
        if name == "PAT_START_STOP":
            return bytes([self.start_stop])
        if name == "PAT_EXPO_PRD":
            return struct.pack("<II", self.exposure_us, self.period_us)
        if name == "PAT_CONFIG":
            return bytes(self.pat_config)
        if name == "PAT_TRIG_MODE":
            return bytes([self.trig_mode])
        if name == "PAT_DISP_MODE":
            return bytes([self.pat_source])
        if name == "LED_CURRENT":
            return bytes(self.led_current)
        if name == "LED_ENABLE":
            return bytes([self.led_enable])
        if name == "MBOX_DATA":
            if self.mbox == 2:
                return b"".join(struct.pack("<I", w)[:3] for w in self.pattern_lut)
            if self.mbox == 1:
                return bytes(self.image_lut)
            raise _Nack("mailbox not open")
        raise _Nack(f"{name} cannot be read")

    def _validate(self) -> int:
        """Firmware checks behind LUT_VALID (status bits of the guide)."""
        status = 0
        e, per = self.exposure_us, self.period_us
        n_entries = self.pat_config[0] + 1
        n_images = self.pat_config[3] + 1
        entries = self.lut_entries()[:n_entries]
        if len(entries) < n_entries or len(self.image_lut) < n_images:
            status |= 0x02
        if not (e == per or e <= per - 230):
            status |= 0x01
        for en in entries:
            depth = en.bit_depth
            if depth not in MIN_EXPOSURE_US or e < MIN_EXPOSURE_US[depth]:
                status |= 0x01
            try:
                if en.pattern >= patterns_per_image(depth):
                    status |= 0x02
            except ValueError:
                status |= 0x02
        if any(i >= len(self.flash) for i in self.image_lut[:n_images]):
            status |= 0x02
        if entries and not entries[0].buf_swap:
            status |= 0x02
        if sum(1 for en in entries if en.buf_swap) > n_images:
            status |= 0x02
        if e != per and per - e < 230:
            status |= 0x10
        return status


class _Nack(Exception):
    pass
