"""A line-oriented serial connection that drivers *hold* (they are not Serial subclasses).

Wraps pyserial (``serial.serial_for_url``: device paths, ``socket://``, ``rfc2217://``)
with timeouts on every read and write and with errors mapped to :mod:`.errors`:
no reply -> :class:`DeviceTimeout`, port gone -> :class:`DeviceDisconnected`, bytes
that are not ASCII text -> :class:`ProtocolError`.
"""
from __future__ import annotations

import logging
import time

import serial

from .base import check_timeout
from .errors import DeviceDisconnected, DeviceNotFound, DeviceTimeout, ProtocolError

__all__ = ["SerialLink"]


class SerialLink:
    def __init__(self, port: str, baudrate: int = 115200, timeout_s: float = 1.0,
                 eol: bytes = b"\n", name: str = "serial"):
        if not port:
            raise ValueError(f"{name}: serial port is empty")
        self.port = str(port)
        self.baudrate = int(baudrate)
        self.timeout_s = check_timeout(timeout_s)
        self.eol = eol
        self.name = name
        self._ser: serial.SerialBase | None = None
        self.log = logging.getLogger(f"slgui.devices.serial.{name}")

    @property
    def is_open(self) -> bool:
        return self._ser is not None and self._ser.is_open

    def open(self) -> None:
        if self.is_open:
            return
        try:
            self._ser = serial.serial_for_url(self.port, baudrate=self.baudrate,
                                              timeout=self.timeout_s,
                                              write_timeout=self.timeout_s)
        except (serial.SerialException, OSError, ValueError) as e:
            raise DeviceNotFound(f"{self.name}: cannot open serial port {self.port}: {e}") from None

    def close(self) -> None:
        ser, self._ser = self._ser, None
        if ser is not None:
            try:
                ser.close()
            except (serial.SerialException, OSError):
                pass

    def _s(self) -> serial.SerialBase:
        if self._ser is None:
            raise DeviceDisconnected(f"{self.name}: serial port {self.port} is not open")
        return self._ser

    def discard_input(self) -> int:
        """Drop bytes already received (line noise, late replies); returns how many."""
        ser = self._s()
        try:
            n = ser.in_waiting
            if n:
                junk = ser.read(n)
                self.log.debug("discarded %r", junk[:64])
            ser.reset_input_buffer()
            return int(n)
        except (serial.SerialException, OSError) as e:
            raise DeviceDisconnected(f"{self.name}: {self.port} vanished: {e}") from None

    def write(self, data: bytes) -> None:
        ser = self._s()
        try:
            ser.write(data)
            ser.flush()
        except serial.SerialTimeoutException:
            raise DeviceTimeout(f"{self.name}: write to {self.port} timed out") from None
        except (serial.SerialException, OSError) as e:
            raise DeviceDisconnected(f"{self.name}: {self.port} vanished: {e}") from None

    def write_line(self, text: str) -> None:
        self.log.debug("> %s", text)
        self.write(text.encode("ascii") + self.eol)

    def read_line(self, timeout_s: float | None = None, what: str = "reply") -> str:
        ser = self._s()
        t = self.timeout_s if timeout_s is None else check_timeout(timeout_s)
        deadline = time.monotonic() + t
        buf = b""
        try:
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                ser.timeout = remaining
                chunk = ser.read_until(self.eol)
                buf += chunk
                if buf.endswith(self.eol):
                    break
        except (serial.SerialException, OSError) as e:
            raise DeviceDisconnected(f"{self.name}: {self.port} vanished while waiting "
                                     f"for a {what}: {e}") from None
        finally:
            try:
                ser.timeout = self.timeout_s
            except (serial.SerialException, OSError):
                pass
        if not buf.endswith(self.eol):
            extra = f" (partial {buf[:40]!r})" if buf else ""
            raise DeviceTimeout(f"{self.name}: no {what} from {self.port} within {t:g} s{extra}")
        line = buf[: -len(self.eol)].rstrip(b"\r")
        try:
            text = line.decode("ascii")
        except UnicodeDecodeError:
            raise ProtocolError(f"{self.name}: garbage from {self.port}: {line[:40]!r}") from None
        if any(ord(c) < 32 for c in text):
            raise ProtocolError(f"{self.name}: garbage from {self.port}: {line[:40]!r}")
        self.log.debug("< %s", text)
        return text

    def query(self, text: str, timeout_s: float | None = None) -> str:
        """Discard stale input, send ``text``, return the reply line."""
        self.discard_input()
        self.write_line(text)
        return self.read_line(timeout_s, what=f"reply to {text!r}")
