"""HID transports: the real one over hidapi, and the interface the byte-level fake serves.

A transport moves 64-byte reports: ``write(report)`` (the transport adds the report id)
and ``read(timeout_s) -> report | None``. The driver never touches hidapi directly, so
the same driver code runs against :class:`~slgui.devices.emulators.dlpc350_fake.FakeDLPC350`.
"""
from __future__ import annotations

import abc

from ..errors import DeviceDisconnected, DeviceNotFound
from .protocol import PID, REPORT_SIZE, VID

__all__ = ["HidTransport", "HidapiTransport", "list_dlpc350"]


class HidTransport(abc.ABC):
    @abc.abstractmethod
    def open(self) -> None: ...

    @abc.abstractmethod
    def close(self) -> None: ...

    @abc.abstractmethod
    def write(self, report: bytes) -> None:
        """Send one 64-byte report."""

    @abc.abstractmethod
    def read(self, timeout_s: float) -> bytes | None:
        """One 64-byte report, or ``None`` after ``timeout_s``."""

    def describe(self) -> str:
        return type(self).__name__


def list_dlpc350() -> list[dict]:
    """Connected LightCrafter 4500 boards (hidapi enumeration; empty without hardware)."""
    import hid

    out = []
    for d in hid.enumerate(VID, PID):
        if d.get("interface_number", 0) in (0, -1):
            out.append({"path": d["path"].decode() if isinstance(d["path"], bytes) else d["path"],
                        "serial": d.get("serial_number") or "",
                        "product": d.get("product_string") or ""})
    return out


class HidapiTransport(HidTransport):
    """hidapi (``pip install hidapi``) to VID 0x0451 / PID 0x6401, or an explicit path."""

    def __init__(self, path: str | None = None, serial: str | None = None):
        self.path = path
        self.serial = serial
        self._dev = None

    def describe(self) -> str:
        return f"hid:{self.path or f'{VID:04x}:{PID:04x}'}"

    def open(self) -> None:
        import hid

        dev = hid.device()
        try:
            if self.path:
                dev.open_path(self.path.encode())
            else:
                dev.open(VID, PID, self.serial) if self.serial else dev.open(VID, PID)
        except (OSError, IOError) as e:
            raise DeviceNotFound(f"DLPC350: cannot open {self.describe()}: {e} "
                                 f"(connected boards: {list_dlpc350() or 'none'})") from None
        dev.set_nonblocking(0)
        self._dev = dev

    def close(self) -> None:
        dev, self._dev = self._dev, None
        if dev is not None:
            dev.close()

    def write(self, report: bytes) -> None:
        if self._dev is None:
            raise DeviceDisconnected("DLPC350: HID device not open")
        try:
            n = self._dev.write(b"\x00" + bytes(report).ljust(REPORT_SIZE, b"\0"))
        except (OSError, IOError, ValueError) as e:
            raise DeviceDisconnected(f"DLPC350: HID write failed: {e}") from None
        if n < 0:
            raise DeviceDisconnected("DLPC350: HID write failed (device gone?)")

    def read(self, timeout_s: float) -> bytes | None:
        if self._dev is None:
            raise DeviceDisconnected("DLPC350: HID device not open")
        try:
            data = self._dev.read(REPORT_SIZE, max(1, int(timeout_s * 1000)))
        except (OSError, IOError, ValueError) as e:
            raise DeviceDisconnected(f"DLPC350: HID read failed: {e}") from None
        return bytes(data) if data else None
