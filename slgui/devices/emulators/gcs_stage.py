"""Emulator of a PI GCS motion controller (subset) on a pty pair: stage z and focus axes.

PI's General Command Set (GCS 2.0, e.g. C-863 Mercury, C-884) is ASCII over RS-232/USB:
``LF``-terminated lines; *set* commands (``MOV``, ``MVR``, ``VEL``, ``SVO``, ``FRF``,
``HLT``, ``STP``) send no reply, so a host checks them with ``ERR?``; queries reply
``<axis>=<value>``. Single-byte commands: ``#5`` (0x05) asks the motion bitmask (hex).
Error codes follow GCS: 0 none, 1 parameter syntax, 2 unknown command, 5 move without
reference or servo off, 7 position out of limits, 8 velocity out of limits, 10 stopped by
command, 15 invalid axis identifier, 17 parameter out of range.

Motion is simulated in time at the axis velocity (``time_scale`` < 1 is faster than real
time). Faults: :meth:`stall` (the axis stops short of its target and says so with
``ONT?`` = 0), :meth:`hang` (the axis never arrives), plus the pty faults of the base.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass

from ..gcs_stage import GCS_ERRORS
from .pty_device import PtyEmulator

__all__ = ["GCSStageEmulator", "GCS_ERRORS"]



@dataclass
class _Axis:
    lo: float
    hi: float
    velocity: float
    max_velocity: float
    ref_position: float
    pos: float = 0.0
    target: float = 0.0
    referenced: bool = False
    servo: bool = False
    # motion segment
    t0: float = 0.0
    p0: float = 0.0
    goal: float = 0.0
    moving: bool = False
    stall_fraction: float | None = None
    hang: bool = False


class GCSStageEmulator(PtyEmulator):
    def __init__(self, axes: dict | None = None, time_scale: float = 1.0,
                 serial: str = "SN-GCS"):
        super().__init__("gcs-stage")
        axes = axes or {"1": dict(lo=-5.0, hi=25.0, velocity=5.0),
                        "2": dict(lo=0.0, hi=10.0, velocity=2.0)}
        self.axes: dict[str, _Axis] = {}
        for name, a in axes.items():
            lo, hi = float(a["lo"]), float(a["hi"])
            ref = float(a.get("ref_position", min(max(0.0, lo), hi)))
            self.axes[str(name)] = _Axis(lo=lo, hi=hi, velocity=float(a.get("velocity", 1.0)),
                                         max_velocity=float(a.get("max_velocity", 50.0)),
                                         ref_position=ref, pos=float(a.get("position", ref)),
                                         target=float(a.get("position", ref)))
        self.time_scale = float(time_scale)
        self.serial = serial
        self.error = 0
        self._lock = threading.RLock()

    # -- faults ------------------------------------------------------------------------
    def stall(self, axis: str = "1", fraction: float = 0.5) -> None:
        """Next moves of ``axis`` stop at ``fraction`` of the way (ONT? = 0)."""
        with self._lock:
            self.axes[axis].stall_fraction = float(fraction)

    def hang(self, axis: str = "1", on: bool = True) -> None:
        """``axis`` reports moving forever (a jammed drive)."""
        with self._lock:
            self.axes[axis].hang = bool(on)

    def clear_faults(self) -> None:
        with self._lock:
            for a in self.axes.values():
                a.stall_fraction, a.hang = None, False

    # -- motion model ------------------------------------------------------------------
    def _update(self, a: _Axis) -> None:
        if not a.moving:
            return
        if a.hang:
            return
        dt = (time.monotonic() - a.t0) / self.time_scale
        dist = a.goal - a.p0
        travel = a.velocity * dt
        if travel >= abs(dist):
            a.pos = a.goal
            a.moving = False
        else:
            a.pos = a.p0 + (travel if dist >= 0 else -travel)

    def _start_move(self, a: _Axis, target: float) -> None:
        self._update(a)
        a.target = target
        a.p0 = a.pos
        a.t0 = time.monotonic()
        goal = target
        if a.stall_fraction is not None:
            goal = a.pos + a.stall_fraction * (target - a.pos)
        a.goal = goal
        a.moving = True

    def _on_target(self, a: _Axis) -> bool:
        self._update(a)
        return (not a.moving) and abs(a.pos - a.target) < 1e-9

    # -- protocol ----------------------------------------------------------------------
    def _split(self, buf: bytes) -> bytes:
        while b"\x05" in buf:                       # '#5' motion status request
            i = buf.index(b"\x05")
            buf = buf[:i] + buf[i + 1:]
            self.received.append(b"\x05")
            with self._lock:
                mask = 0
                for k, (name, a) in enumerate(sorted(self.axes.items())):
                    self._update(a)
                    if a.moving:
                        mask |= 1 << k
            self.reply(f"{mask:x}")
        return super()._split(buf)

    def _set_error(self, code: int) -> None:
        if self.error == 0:          # GCS keeps the first error until ERR? reads it
            self.error = code

    def _axis(self, name: str) -> _Axis | None:
        a = self.axes.get(name)
        if a is None:
            self._set_error(15)
        return a

    def handle_line(self, raw: bytes) -> None:
        try:
            text = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            with self._lock:
                self._set_error(2)
            return
        if not text:
            return
        parts = text.split()
        cmd, args = parts[0].upper(), parts[1:]
        with self._lock:
            self._dispatch(cmd, args)

    def _pairs(self, args: list[str]) -> list[tuple[str, float]] | None:
        if not args or len(args) % 2:
            self._set_error(1)
            return None
        out = []
        for name, val in zip(args[::2], args[1::2]):
            try:
                out.append((name, float(val)))
            except ValueError:
                self._set_error(1)
                return None
        return out

    def _query_axes(self, args: list[str], fn) -> None:
        names = args or sorted(self.axes)
        lines = []
        for n in names:
            a = self._axis(n)
            if a is None:
                return
            self._update(a)
            lines.append(f"{n}={fn(a)}")
        self.reply(" \n".join(lines))

    def _dispatch(self, cmd: str, args: list[str]) -> None:
        if cmd == "*IDN?":
            self.reply(f"slgui GCS emulator,C-884 (emulated),{self.serial},1.0.0")
        elif cmd == "ERR?":
            e, self.error = self.error, 0
            self.reply(str(e))
        elif cmd == "POS?":
            self._query_axes(args, lambda a: f"{a.pos:.6f}")
        elif cmd == "MOV?":
            self._query_axes(args, lambda a: f"{a.target:.6f}")
        elif cmd == "ONT?":
            self._query_axes(args, lambda a: "1" if self._on_target(a) else "0")
        elif cmd == "FRF?":
            self._query_axes(args, lambda a: "1" if a.referenced else "0")
        elif cmd == "SVO?":
            self._query_axes(args, lambda a: "1" if a.servo else "0")
        elif cmd == "VEL?":
            self._query_axes(args, lambda a: f"{a.velocity:.6f}")
        elif cmd == "TMN?":
            self._query_axes(args, lambda a: f"{a.lo:.6f}")
        elif cmd == "TMX?":
            self._query_axes(args, lambda a: f"{a.hi:.6f}")
        elif cmd in ("MOV", "MVR"):
            pairs = self._pairs(args)
            if pairs is None:
                return
            for name, v in pairs:
                a = self._axis(name)
                if a is None:
                    return
                if not (a.servo and a.referenced):
                    return self._set_error(5)
                self._update(a)
                tgt = v if cmd == "MOV" else a.target + v
                if not a.lo <= tgt <= a.hi:
                    return self._set_error(7)
                self._start_move(a, tgt)
        elif cmd == "VEL":
            pairs = self._pairs(args)
            if pairs is None:
                return
            for name, v in pairs:
                a = self._axis(name)
                if a is None:
                    return
                if not 0 < v <= a.max_velocity:
                    return self._set_error(8)
                a.velocity = v
        elif cmd == "SVO":
            pairs = self._pairs(args)
            if pairs is None:
                return
            for name, v in pairs:
                a = self._axis(name)
                if a is None:
                    return
                if v not in (0.0, 1.0):
                    return self._set_error(17)
                a.servo = v == 1.0
        elif cmd == "FRF":
            for name in args or sorted(self.axes):
                a = self._axis(name)
                if a is None:
                    return
                if not a.servo:
                    return self._set_error(5)
                self._start_move(a, a.ref_position)
                a.referenced = True
        elif cmd in ("HLT", "STP"):
            names = args if cmd == "HLT" else sorted(self.axes)
            for name in names:
                a = self._axis(name)
                if a is None:
                    return
                self._update(a)
                if a.moving:
                    a.moving = False
                a.target = a.pos
            self._set_error(10)
        else:
            self._set_error(2)
