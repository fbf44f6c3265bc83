"""Python emulator of ``resources/firmware/slgui_trigger`` (protocol v1, PROTOCOL.md).

It parses commands exactly as the sketch does and generates the pulse train in a thread
(``time_scale`` < 1 runs faster than real time). Listeners registered with
:meth:`add_listener` are called for every pulse — projector channel first, then camera —
so the digital twin's camera and projector can be driven by the real driver's pulses.
Fault injection comes from :class:`~.pty_device.PtyEmulator` plus :meth:`external_start`.
"""
from __future__ import annotations

import threading
import time
from typing import Callable

from .pty_device import PtyEmulator

__all__ = ["TriggerFirmwareEmulator", "FW_VERSION", "PROTO_VERSION"]

FW_VERSION = "1.0.0"
PROTO_VERSION = 1
LINE_MAX = 63
WIDTH_RANGE = (1, 100_000)
PERIOD_RANGE = (100, 10_000_000)
COUNT_MAX = 1_000_000_000
STATES = ("IDLE", "ARMED", "RUNNING", "DONE")
_QUERIES = {"*IDN?", "VER?", "PROTO?", "WIDTH?", "PERIOD?", "COUNT?", "DELAY?", "ARM",
            "START", "STOP", "STATUS?", "ERR?"}
_SETTERS = {"WIDTH", "PERIOD", "COUNT", "DELAY"}


def _parse_ulong(s: str) -> int | None:
    if not s or len(s) > 10 or not all("0" <= c <= "9" for c in s):
        return None
    v = int(s)
    return v if v <= 0xFFFFFFFF else None


class TriggerFirmwareEmulator(PtyEmulator):
    def __init__(self, serial: str = "SN-EMU", board: str = "emulator",
                 time_scale: float = 1.0):
        super().__init__("trigger-fw")
        self.serial = serial
        self.board = board
        if not time_scale > 0:
            raise ValueError("time_scale must be > 0")
        self.time_scale = float(time_scale)
        self.width, self.period, self.count, self.delay = 10, 6250, 0, 0
        self.state = "IDLE"
        self.sent = 0
        self.last_error = 0
        self._state_lock = threading.RLock()
        self._run_id = 0
        self._pulse_thread: threading.Thread | None = None
        self._listeners: list[Callable[[str, int], None]] = []
        self.pulse_times: list[float] = []     # monotonic time of every camera pulse
        self._overflow_pending = False

    # -- listeners (the "cables" to camera and projector) -------------------------------
    def add_listener(self, fn: Callable[[str, int], None]) -> None:
        """``fn(channel, index)`` with channel ``"proj"`` then ``"cam"`` for each pulse."""
        self._listeners.append(fn)

    def remove_listener(self, fn) -> None:
        if fn in self._listeners:
            self._listeners.remove(fn)

    def external_start(self) -> None:
        """A rising edge on START_IN (starts an ARMed train)."""
        with self._state_lock:
            if self.state == "ARMED":
                self._start_train()

    # -- protocol ----------------------------------------------------------------------
    def _err(self, code: int, text: str) -> None:
        self.last_error = code
        self.reply(f"ERR {code} {text}")

    def _split(self, buf: bytes) -> bytes:
        # mirror the sketch: >63 chars before '\n' -> one "ERR 5" when the '\n' arrives
        while True:
            i = buf.find(b"\n")
            if i < 0:
                if len(buf) > LINE_MAX:
                    self._overflow_pending = True
                    return b""
                return buf
            line, buf = buf[:i], buf[i + 1:]
            if self._overflow_pending or len(line.rstrip(b"\r")) > LINE_MAX:
                self._overflow_pending = False
                self.received.append(line)
                self._err(5, "line too long")
                continue
            line = line[:-1] if line.endswith(b"\r") else line
            self.received.append(line)
            self.handle_line(line)

    def handle_line(self, raw: bytes) -> None:
        text = raw.decode("latin-1").upper()
        parts = text.lstrip(" ").split(" ")
        cmd = parts[0]
        rest = [p for p in parts[1:] if p != ""]
        with self._state_lock:
            if cmd in _SETTERS:
                if len(rest) != 1:
                    return self._err(2, "bad argument")
                return self._set(cmd, rest[0])
            if cmd not in _QUERIES:
                return self._err(1, "unknown command")
            if rest:
                return self._err(2, "bad argument")
            if cmd == "*IDN?":
                self.reply(f"OK slgui-trigger,{self.board},{self.serial},{FW_VERSION}")
            elif cmd == "VER?":
                self.reply(f"OK {FW_VERSION}")
            elif cmd == "PROTO?":
                self.reply(f"OK {PROTO_VERSION}")
            elif cmd in ("WIDTH?", "PERIOD?", "COUNT?", "DELAY?"):
                self.reply(f"OK {getattr(self, cmd[:-1].lower())}")
            elif cmd == "ARM":
                self._stop_train("ARMED")
                self.reply("OK")
            elif cmd == "START":
                self._start_train()
                self.reply("OK")
            elif cmd == "STOP":
                self._stop_train("IDLE")
                self.reply("OK")
            elif cmd == "STATUS?":
                self.reply(f"OK {self.state} {self.sent} {self.count} {self.width} "
                           f"{self.period} {self.delay}")
            else:  # ERR?
                e, self.last_error = self.last_error, 0
                self.reply(f"OK {e}")

    def _set(self, cmd: str, arg: str) -> None:
        v = _parse_ulong(arg)
        if v is None:
            return self._err(2, "bad argument")
        if self.state in ("ARMED", "RUNNING"):
            return self._err(4, "busy")
        if cmd == "WIDTH":
            if not WIDTH_RANGE[0] <= v <= WIDTH_RANGE[1]:
                return self._err(3, "out of range")
            if v >= self.period:
                return self._err(6, "width >= period")
            if self.delay > self.period - v:
                return self._err(7, "delay too large")
            self.width = v
        elif cmd == "PERIOD":
            if not PERIOD_RANGE[0] <= v <= PERIOD_RANGE[1]:
                return self._err(3, "out of range")
            if self.width >= v:
                return self._err(6, "width >= period")
            if self.delay > v - self.width:
                return self._err(7, "delay too large")
            self.period = v
        elif cmd == "COUNT":
            if v > COUNT_MAX:
                return self._err(3, "out of range")
            self.count = v
        else:
            if v > self.period - self.width:
                return self._err(7, "delay too large")
            self.delay = v
        self.reply("OK")

    # -- pulse train -------------------------------------------------------------------
    def _start_train(self) -> None:
        self._run_id += 1
        self.sent = 0
        self.state = "RUNNING"
        self._pulse_thread = threading.Thread(target=self._pulses, args=(self._run_id,),
                                              name="trigger-fw-pulses", daemon=True)
        self._pulse_thread.start()

    def _stop_train(self, state: str) -> None:
        self._run_id += 1          # the pulse thread sees a new id and exits
        self.state = state

    def _pulses(self, run_id: int) -> None:
        t0 = time.monotonic()
        period_s = self.period * 1e-6 * self.time_scale
        n = 0
        while True:
            due = t0 + n * period_s
            while True:
                with self._state_lock:
                    if self._run_id != run_id or self._stop.is_set():
                        return
                dt = due - time.monotonic()
                if dt <= 0:
                    break
                time.sleep(min(dt, 0.02))
            for ch in ("proj", "cam"):
                for fn in list(self._listeners):
                    try:
                        fn(ch, n)
                    except Exception:  # a listener bug must not stop the train
                        pass
            with self._state_lock:
                if self._run_id != run_id:
                    return
                self.pulse_times.append(time.monotonic())
                n += 1
                self.sent = n
                if self.count and n >= self.count:
                    self.state = "DONE"
                    return

    def on_stop(self) -> None:
        with self._state_lock:
            self._run_id += 1
        t = self._pulse_thread
        if t is not None and t is not threading.current_thread():
            t.join(timeout=2.0)
        self._pulse_thread = None
