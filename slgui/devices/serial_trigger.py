"""Driver of the slgui trigger firmware (``resources/firmware/slgui_trigger``, protocol v1).

Every command gets one ``OK ...`` or ``ERR <code> <text>`` line (PROTOCOL.md). The driver
checks the identity and protocol version on open, validates values before sending them,
and turns a silent board into :class:`DeviceTimeout`, line noise into
:class:`ProtocolError` (after which the next command resynchronises) and a vanished port
into :class:`DeviceDisconnected`. A failing driver stops the train on close.
"""
from __future__ import annotations

import time

from .base import DeviceInfo
from .capabilities import TriggerCaps
from .errors import DeviceError, ProtocolError
from .serial_link import SerialLink
from .trigger import TriggerConfig, TriggerController, TriggerState, TriggerStatus

__all__ = ["SerialTrigger", "FirmwareError", "PROTOCOL_VERSION"]

PROTOCOL_VERSION = 1


class FirmwareError(DeviceError):
    """The firmware refused a command (``ERR <code> <text>``)."""

    def __init__(self, message: str, code: int):
        super().__init__(message)
        self.code = code


class SerialTrigger(TriggerController):
    driver = "serial-trigger"

    def __init__(self, port: str, baudrate: int = 115200, timeout_s: float = 1.0,
                 boot_wait_s: float = 0.0, name: str | None = None):
        super().__init__(name or "trigger")
        self.link = SerialLink(port, baudrate, timeout_s, name=self.name)
        self.boot_wait_s = float(boot_wait_s)
        self._idn = ""
        self._version = ""

    def capabilities(self) -> TriggerCaps:
        return TriggerCaps.PULSE_TRAIN | TriggerCaps.DELAY | TriggerCaps.ARM | TriggerCaps.STATUS

    def info(self) -> DeviceInfo:
        parts = self._idn.split(",") if self._idn else []
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name,
                          model=parts[1] if len(parts) > 1 else "",
                          serial=parts[2] if len(parts) > 2 else "",
                          firmware=self._version, extra={"port": self.link.port})

    # -- wire ----------------------------------------------------------------------------
    def _cmd(self, text: str) -> str:
        reply = self.link.query(text)
        if reply == "OK":
            return ""
        if reply.startswith("OK "):
            return reply[3:]
        if reply.startswith("ERR "):
            code_s, _, msg = reply[4:].partition(" ")
            try:
                code = int(code_s)
            except ValueError:
                raise ProtocolError(f"trigger {self.name!r}: malformed error reply {reply!r}") from None
            raise FirmwareError(f"trigger {self.name!r}: firmware refused {text!r}: "
                                f"error {code} ({msg})", code)
        raise ProtocolError(f"trigger {self.name!r}: unexpected reply {reply!r} to {text!r}")

    def _int(self, text: str) -> int:
        v = self._cmd(text)
        try:
            return int(v)
        except ValueError:
            raise ProtocolError(f"trigger {self.name!r}: non-integer reply {v!r} to {text!r}") from None

    # -- hooks -------------------------------------------------------------------------
    def _do_open(self) -> None:
        self.link.open()
        try:
            if self.boot_wait_s > 0:       # boards that reset when the port opens (DTR)
                time.sleep(self.boot_wait_s)
            self.link.discard_input()
            idn = self._cmd("*IDN?")
            if not idn.startswith("slgui-trigger,"):
                raise ProtocolError(f"trigger {self.name!r}: {self.link.port} is not an slgui "
                                    f"trigger (identifies as {idn!r})")
            proto = self._int("PROTO?")
            if proto != PROTOCOL_VERSION:
                raise ProtocolError(f"trigger {self.name!r}: firmware speaks protocol {proto}, "
                                    f"driver needs {PROTOCOL_VERSION}; reflash "
                                    f"resources/firmware/slgui_trigger")
            self._idn = idn
            self._version = self._cmd("VER?")
            self._cmd("STOP")
            self._config = TriggerConfig(self._int("WIDTH?"), self._int("PERIOD?"),
                                         self._int("COUNT?"), self._int("DELAY?"))
        except BaseException:
            self.link.close()
            raise

    def _do_release(self) -> None:
        self.link.close()

    def _do_configure(self, cfg: TriggerConfig) -> None:
        # order matters on the board: shrink before grow keeps width < period throughout
        self._cmd("DELAY 0")
        if cfg.period_us > self._config.period_us:
            self._cmd(f"PERIOD {cfg.period_us}")
            self._cmd(f"WIDTH {cfg.width_us}")
        else:
            self._cmd(f"WIDTH {cfg.width_us}")
            self._cmd(f"PERIOD {cfg.period_us}")
        self._cmd(f"COUNT {cfg.count}")
        self._cmd(f"DELAY {cfg.delay_us}")

    def _do_arm(self) -> None:
        self._cmd("ARM")

    def _do_start(self) -> None:
        self._cmd("START")

    def _do_stop(self) -> None:
        if self.link.is_open:
            self._cmd("STOP")

    def _do_status(self) -> TriggerStatus:
        v = self._cmd("STATUS?").split()
        if len(v) != 6 or v[0] not in TriggerState.ALL:
            raise ProtocolError(f"trigger {self.name!r}: malformed status {' '.join(v)!r}")
        try:
            sent, count, width, period, delay = (int(x) for x in v[1:])
            cfg = TriggerConfig(width, period, count, delay)
        except ValueError as e:
            raise ProtocolError(f"trigger {self.name!r}: malformed status {' '.join(v)!r}: {e}") from None
        return TriggerStatus(state=v[0], sent=sent, config=cfg)

    def _do_close(self) -> None:
        try:
            if self.link.is_open:
                self._cmd("STOP")
        except DeviceError as e:
            self.log.warning("could not stop the train on close: %s", e)
        finally:
            self._do_release()
