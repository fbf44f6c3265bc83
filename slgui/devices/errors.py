"""Device errors: what failed, on which device, in one line a user can act on.

Bad *input* (a value out of range, an unknown option) raises ``ValueError`` like the rest
of slgui. Hardware trouble raises a :class:`DeviceError` subclass: the device did not
answer in time, answered nonsense, vanished, or refused a command.
"""
from __future__ import annotations

__all__ = ["DeviceError", "DeviceTimeout", "DeviceNotFound", "DeviceDisconnected",
           "ProtocolError", "DeviceStateError", "StageError"]


class DeviceError(RuntimeError):
    """A device failed (not a bad argument). The message names the device."""


class DeviceTimeout(DeviceError, TimeoutError):
    """A device did not answer or deliver within its timeout."""


class DeviceNotFound(DeviceError):
    """No device matched the requested id/serial/port."""


class DeviceDisconnected(DeviceError):
    """The device vanished (port closed, cable pulled, producer gone)."""


class ProtocolError(DeviceError):
    """The device answered something the protocol does not allow (garbage, bad reply)."""


class DeviceStateError(DeviceError):
    """The call is not allowed in the device's current state (e.g. grab before start)."""


class StageError(DeviceError):
    """A stage or focus drive did not reach its target, hit a limit, or reported an error."""
