"""Stage and focus drive over PI's General Command Set (GCS 2.0 subset), via pyserial.

Chosen protocol family: **PI GCS** (Physik Instrumente C-863/C-884/E-873 and others),
documented in PI's GCS command reference. Used commands: ``*IDN?``, ``ERR?``, ``SVO``,
``FRF``/``FRF?`` (reference move), ``MOV``/``MVR``/``MOV?``, ``POS?``, ``ONT?``, ``#5``
(motion bitmask), ``VEL``/``VEL?``, ``TMN?``/``TMX?`` (travel range), ``HLT``. Set commands
have no reply, so each is followed by ``ERR?`` and a non-zero code raises
:class:`StageError` with PI's error text.

Several axes of one controller share one serial connection (:class:`GCSController`,
reference-counted per port): a C-884 with axis 1 = stage z and axis 2 = focus is two
devices, one cable.
"""
from __future__ import annotations

import threading

from .base import DeviceInfo
from .capabilities import AxisCaps
from .errors import ProtocolError, StageError
from .serial_link import SerialLink
from .stage import FocusDrive, LinearStage

__all__ = ["GCSController", "GCSStage", "GCSFocus", "GCS_ERRORS"]

#: GCS error codes used by this driver and its emulator (PI GCS error list)
GCS_ERRORS = {
    0: "No error",
    1: "Parameter syntax error",
    2: "Unknown command",
    5: "Unallowable move attempted on unreferenced axis, or move attempted with servo off",
    7: "Position out of limits",
    8: "Velocity out of limits",
    10: "Controller was stopped by command",
    15: "Invalid axis identifier",
    17: "Parameter out of range",
}


class GCSController:
    """One serial connection to a GCS controller, shared by its axes."""

    _registry: dict[str, "GCSController"] = {}
    _registry_lock = threading.Lock()

    def __init__(self, port: str, baudrate: int = 115200, timeout_s: float = 1.0):
        self.link = SerialLink(port, baudrate, timeout_s, name=f"gcs:{port}")
        self.lock = threading.RLock()
        self.refs = 0
        self.idn = ""

    @classmethod
    def acquire(cls, port: str, baudrate: int = 115200, timeout_s: float = 1.0) -> "GCSController":
        with cls._registry_lock:
            ctl = cls._registry.get(port)
            if ctl is None:
                ctl = cls(port, baudrate, timeout_s)
                cls._registry[port] = ctl
            with ctl.lock:
                if ctl.refs == 0:
                    ctl.link.open()
                    try:
                        ctl.link.discard_input()
                        ctl.idn = ctl.link.query("*IDN?")
                        ctl.check("open")
                    except BaseException:
                        ctl.link.close()
                        cls._registry.pop(port, None)
                        raise
                ctl.refs += 1
            return ctl

    def release(self) -> None:
        with GCSController._registry_lock, self.lock:
            self.refs -= 1
            if self.refs <= 0:
                self.refs = 0
                self.link.close()
                GCSController._registry.pop(self.link.port, None)

    # -- wire ----------------------------------------------------------------------------
    def error_code(self) -> int:
        with self.lock:
            r = self.link.query("ERR?")
        try:
            return int(r.strip())
        except ValueError:
            raise ProtocolError(f"GCS {self.link.port}: malformed ERR? reply {r!r}") from None

    def check(self, what: str) -> None:
        code = self.error_code()
        if code:
            raise StageError(f"GCS {self.link.port}: {what} failed: error {code} "
                             f"({GCS_ERRORS.get(code, 'see the PI GCS error list')})")

    def send(self, cmd: str) -> None:
        """A set command (no reply), checked with ``ERR?``."""
        with self.lock:
            self.link.discard_input()
            self.link.write_line(cmd)
            self.check(cmd)

    def query_axis(self, cmd: str, axis: str) -> str:
        with self.lock:
            r = self.link.query(f"{cmd} {axis}")
        key, sep, val = r.partition("=")
        if not sep or key.strip() != axis:
            raise ProtocolError(f"GCS {self.link.port}: unexpected reply {r!r} to {cmd} {axis}")
        return val.strip()

    def query_float(self, cmd: str, axis: str) -> float:
        v = self.query_axis(cmd, axis)
        try:
            return float(v)
        except ValueError:
            raise ProtocolError(f"GCS {self.link.port}: non-numeric reply {v!r} to {cmd}") from None

    def motion_mask(self) -> int:
        with self.lock:
            self.link.discard_input()
            self.link.write(b"\x05")
            r = self.link.read_line(what="reply to #5")
        try:
            return int(r.strip(), 16)
        except ValueError:
            raise ProtocolError(f"GCS {self.link.port}: malformed #5 reply {r!r}") from None


class _GCSAxis:
    """Mixin implementing the LinearAxis hooks over a :class:`GCSController` axis."""

    driver = "pi-gcs"

    def _gcs_init(self, port: str, axis: str, baudrate: int, timeout_s: float,
                  home_on_open: bool, axis_index: int | None):
        self.port = str(port)
        self.axis = str(axis)
        self.baudrate = int(baudrate)
        self.timeout_s = float(timeout_s)
        self.home_on_open = bool(home_on_open)
        # bit of this axis in the #5 mask (controllers number their axes in order)
        self.axis_index = int(axis_index) if axis_index is not None else None
        self._ctl: GCSController | None = None
        self._lim = (0.0, 0.0)

    def capabilities(self) -> AxisCaps:
        return AxisCaps.HOME | AxisCaps.VELOCITY | AxisCaps.LIMITS | AxisCaps.STOP

    def info(self) -> DeviceInfo:
        parts = self._ctl.idn.split(",") if self._ctl else []
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name,
                          model=parts[1].strip() if len(parts) > 1 else "",
                          serial=parts[2].strip() if len(parts) > 2 else "",
                          firmware=parts[3].strip() if len(parts) > 3 else "",
                          extra={"port": self.port, "axis": self.axis})

    @property
    def _c(self) -> GCSController:
        if self._ctl is None:
            raise StageError(f"{self.role} {self.name!r}: not connected")
        return self._ctl

    def _do_open(self) -> None:
        self._ctl = GCSController.acquire(self.port, self.baudrate, self.timeout_s)
        try:
            self._c.send(f"SVO {self.axis} 1")
            self._lim = (self._c.query_float("TMN?", self.axis),
                         self._c.query_float("TMX?", self.axis))
            if self.home_on_open and self._c.query_axis("FRF?", self.axis) != "1":
                self._do_home()
                self._wait_not_busy(None, "homing")
        except BaseException:
            self._ctl.release()
            self._ctl = None
            raise

    def _do_release(self) -> None:
        if self._ctl is not None:
            self._ctl.release()
            self._ctl = None

    def _do_limits(self) -> tuple[float, float]:
        return self._lim

    def _do_position(self) -> float:
        return self._c.query_float("POS?", self.axis)

    def _do_busy(self) -> bool:
        if self.axis_index is not None:
            return bool(self._c.motion_mask() & (1 << self.axis_index))
        return self._c.query_axis("ONT?", self.axis) != "1" and self._moving_by_position()

    def _moving_by_position(self) -> bool:
        p1 = self._do_position()
        p2 = self._do_position()
        return abs(p2 - p1) > 1e-9

    def _do_move(self, position_mm: float) -> None:
        self._c.send(f"MOV {self.axis} {position_mm:.6f}")

    def _do_home(self) -> None:
        self._c.send(f"FRF {self.axis}")

    def _do_stop(self) -> None:
        if self._ctl is None or not self._ctl.link.is_open:
            return
        with self._c.lock:
            self._c.link.discard_input()
            self._c.link.write_line(f"HLT {self.axis}")
            code = self._c.error_code()       # 10 = stopped by command: expected here
        if code not in (0, 10):
            raise StageError(f"{self.role} {self.name!r}: HLT failed: error {code} "
                             f"({GCS_ERRORS.get(code, '?')})")

    def _do_get_velocity(self) -> float:
        return self._c.query_float("VEL?", self.axis)

    def _do_set_velocity(self, mm_per_s: float) -> None:
        self._c.send(f"VEL {self.axis} {mm_per_s:.6f}")

    def _do_check_error(self) -> str:
        code = self._c.error_code()
        if code:
            return f"error {code} ({GCS_ERRORS.get(code, '?')})"
        return ""


class GCSStage(_GCSAxis, LinearStage):
    def __init__(self, port: str, axis: str = "1", baudrate: int = 115200,
                 timeout_s: float = 1.0, home_on_open: bool = True,
                 axis_index: int | None = 0, name: str | None = None, **kw):
        LinearStage.__init__(self, name or "stage", **kw)
        self._gcs_init(port, axis, baudrate, timeout_s, home_on_open, axis_index)


class GCSFocus(_GCSAxis, FocusDrive):
    def __init__(self, port: str, axis: str = "2", baudrate: int = 115200,
                 timeout_s: float = 1.0, home_on_open: bool = True,
                 axis_index: int | None = 1, name: str | None = None, **kw):
        FocusDrive.__init__(self, name or "focus", **kw)
        self._gcs_init(port, axis, baudrate, timeout_s, home_on_open, axis_index)
