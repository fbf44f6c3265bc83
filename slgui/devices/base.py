"""Common base of every device: one lock, logging, open/close, context manager.

Public methods validate their arguments, take the device's lock and log; drivers implement
small ``_do_*`` hooks that only talk to the hardware. A device is not thread-affine, but
every public call is serialised by its own ``threading.RLock``.
"""
from __future__ import annotations

import abc
import functools
import logging
import threading
from dataclasses import dataclass, field

from .errors import DeviceError, DeviceStateError

__all__ = ["Device", "DeviceInfo", "locked", "check_timeout"]


@dataclass(frozen=True)
class DeviceInfo:
    """What a device says about itself (for the UI and session files)."""

    role: str
    driver: str
    name: str
    model: str = ""
    serial: str = ""
    firmware: str = ""
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"role": self.role, "driver": self.driver, "name": self.name,
                "model": self.model, "serial": self.serial, "firmware": self.firmware,
                **({"extra": dict(self.extra)} if self.extra else {})}


def locked(method):
    """Run ``method`` under the device's lock (public methods only)."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        with self._lock:
            return method(self, *args, **kwargs)

    return wrapper


def check_timeout(timeout_s, what: str = "timeout_s") -> float:
    """Every wait has a finite, positive timeout."""
    try:
        t = float(timeout_s)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number of seconds, got {timeout_s!r}") from None
    if not (t > 0) or t == float("inf"):
        raise ValueError(f"{what} must be positive and finite, got {timeout_s!r}")
    return t


class Device(abc.ABC):
    """Base of all roles. Subclasses set ``role`` and implement ``_do_open``/``_do_close``."""

    role: str = "device"
    driver: str = "abstract"

    def __init__(self, name: str | None = None):
        self.name = name or self.driver
        self._lock = threading.RLock()
        self._opened = False
        self.log = logging.getLogger(f"slgui.devices.{self.role}.{self.name}")

    # -- lifecycle ---------------------------------------------------------------------
    @locked
    def open(self) -> "Device":
        if not self._opened:
            self.log.debug("open")
            self._do_open()
            self._opened = True
        return self

    @locked
    def close(self) -> None:
        """Close; a device that already vanished is logged, not raised (close leaves it safe)."""
        if self._opened:
            self.log.debug("close")
            try:
                self._do_close()
            except DeviceError as e:
                self.log.warning("%s %r: error while closing (ignored): %s", self.role, self.name, e)
            finally:
                self._opened = False

    @property
    def is_open(self) -> bool:
        return self._opened

    def __enter__(self):
        return self.open()

    def __exit__(self, *exc):
        self.close()
        return False

    def _require_open(self) -> None:
        if not self._opened:
            raise DeviceStateError(f"{self.role} {self.name!r} is not open")

    # -- description -------------------------------------------------------------------
    @abc.abstractmethod
    def capabilities(self):
        """The role's capability flags this driver supports."""

    def info(self) -> DeviceInfo:
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name)

    # -- hooks -------------------------------------------------------------------------
    @abc.abstractmethod
    def _do_open(self) -> None: ...

    @abc.abstractmethod
    def _do_close(self) -> None: ...

    def __repr__(self) -> str:
        state = "open" if self._opened else "closed"
        return f"<{type(self).__name__} {self.name!r} {state}>"
