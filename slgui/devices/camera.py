"""Camera protocol: exposure, gain, pixel format, ROI, trigger mode, start/stop, grab.

Drivers implement the ``_do_*`` hooks; the public methods validate, lock and log. A grab
always has a timeout and returns a :class:`Frame` whose ``image`` the caller owns (drivers
copy out of their buffers). Trigger modes:

``FREE_RUN``  the camera runs continuously; ``grab`` returns the next frame.
``SOFTWARE``  each :meth:`Camera.trigger` exposes one frame.
``HARDWARE``  each pulse on the trigger line exposes one frame (thesis 5.2.3 / 6.1).
"""
from __future__ import annotations

import abc
import enum
from dataclasses import dataclass, field

import numpy as np

from .base import Device, DeviceInfo, check_timeout, locked
from .capabilities import CameraCaps
from .errors import DeviceStateError

__all__ = ["Camera", "Frame", "Roi", "TriggerMode"]


class TriggerMode(enum.Enum):
    FREE_RUN = "free_run"
    SOFTWARE = "software"
    HARDWARE = "hardware"

    @classmethod
    def parse(cls, value) -> "TriggerMode":
        if isinstance(value, cls):
            return value
        try:
            return cls(str(value).lower())
        except ValueError:
            raise ValueError(f"unknown trigger mode {value!r} "
                             f"(use {', '.join(m.value for m in cls)})") from None


@dataclass(frozen=True)
class Roi:
    """Sensor region ``(x, y, width, height)`` in pixels."""

    x: int
    y: int
    width: int
    height: int

    def __post_init__(self):
        if min(self.x, self.y) < 0 or min(self.width, self.height) <= 0:
            raise ValueError(f"bad ROI {self}")


@dataclass(frozen=True, eq=False)
class Frame:
    """One camera frame. ``image`` is ``(H, W)`` (mono) owned by the caller."""

    image: np.ndarray
    frame_id: int
    timestamp_s: float
    exposure_us: float
    gain: float = 0.0
    trigger_mode: TriggerMode = TriggerMode.FREE_RUN
    bit_depth: int = 8
    meta: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.image.shape


class Camera(Device):
    role = "camera"

    def __init__(self, name: str | None = None):
        super().__init__(name)
        self._acquiring = False
        self._mode = TriggerMode.FREE_RUN

    # -- description -------------------------------------------------------------------
    @abc.abstractmethod
    def capabilities(self) -> CameraCaps: ...

    def info(self) -> DeviceInfo:
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name)

    @property
    @abc.abstractmethod
    def sensor_shape(self) -> tuple[int, int]:
        """Full sensor ``(height, width)``."""

    @property
    def bit_depth(self) -> int:
        return 8

    @property
    def max_level(self) -> int:
        return (1 << self.bit_depth) - 1

    def exposure_range_us(self) -> tuple[float, float]:
        return (1.0, 10_000_000.0)

    # -- settings ----------------------------------------------------------------------
    @property
    def exposure_us(self) -> float:
        with self._lock:
            self._require_open()
            return float(self._do_get_exposure())

    @exposure_us.setter
    def exposure_us(self, value: float) -> None:
        self.set_exposure(value)

    @locked
    def set_exposure(self, exposure_us: float) -> float:
        """Set the exposure (integration) time in µs; returns the value the device took."""
        self._require_open()
        lo, hi = self.exposure_range_us()
        e = float(exposure_us)
        if not (lo <= e <= hi):
            raise ValueError(f"camera {self.name!r}: exposure {e:g} us outside {lo:g}..{hi:g} us")
        self.log.debug("exposure %.1f us", e)
        return float(self._do_set_exposure(e))

    @property
    def gain(self) -> float:
        with self._lock:
            self._require_open()
            return float(self._do_get_gain())

    @locked
    def set_gain(self, gain: float) -> float:
        self._require_open()
        if not (CameraCaps.GAIN in self.capabilities()):
            raise ValueError(f"camera {self.name!r} has no settable gain")
        g = float(gain)
        if not np.isfinite(g) or g < 0:
            raise ValueError(f"gain must be a finite value >= 0, got {gain!r}")
        return float(self._do_set_gain(g))

    @property
    def trigger_mode(self) -> TriggerMode:
        return self._mode

    @locked
    def set_trigger_mode(self, mode) -> None:
        """Choose free-run, software or hardware triggering (only while stopped)."""
        self._require_open()
        mode = TriggerMode.parse(mode)
        need = {TriggerMode.FREE_RUN: CameraCaps.FREE_RUN,
                TriggerMode.SOFTWARE: CameraCaps.SOFTWARE_TRIGGER,
                TriggerMode.HARDWARE: CameraCaps.HARDWARE_TRIGGER}[mode]
        if need not in self.capabilities():
            raise ValueError(f"camera {self.name!r} does not support {mode.value} triggering")
        if self._acquiring:
            raise DeviceStateError(f"camera {self.name!r}: stop acquisition before "
                                   f"changing the trigger mode")
        self.log.debug("trigger mode %s", mode.value)
        self._do_set_trigger_mode(mode)
        self._mode = mode

    def pixel_formats(self) -> tuple[str, ...]:
        """Pixel formats the camera offers (GenICam names, e.g. ``Mono8``, ``Mono12``)."""
        return (self.pixel_format,)

    @property
    def pixel_format(self) -> str:
        return f"Mono{self.bit_depth}"

    @locked
    def set_pixel_format(self, fmt: str) -> None:
        """Choose the pixel format (and with it the bit depth), only while stopped."""
        self._require_open()
        offered = self.pixel_formats()
        if fmt not in offered:
            raise ValueError(f"camera {self.name!r}: pixel format {fmt!r} not offered "
                             f"(offered: {', '.join(offered)})")
        if fmt == self.pixel_format:
            return
        if CameraCaps.PIXEL_FORMAT not in self.capabilities():
            raise ValueError(f"camera {self.name!r} has no settable pixel format")
        if self._acquiring:
            raise DeviceStateError(f"camera {self.name!r}: stop acquisition before changing "
                                   f"the pixel format")
        self._do_set_pixel_format(fmt)

    def _do_set_pixel_format(self, fmt: str) -> None:
        raise NotImplementedError

    @locked
    def set_roi(self, roi: Roi | None) -> None:
        """Restrict the sensor to ``roi`` (``None`` = full sensor), only while stopped."""
        self._require_open()
        if CameraCaps.ROI not in self.capabilities():
            raise ValueError(f"camera {self.name!r} has no settable ROI")
        if self._acquiring:
            raise DeviceStateError(f"camera {self.name!r}: stop acquisition before changing ROI")
        if roi is not None:
            h, w = self.sensor_shape
            if roi.x + roi.width > w or roi.y + roi.height > h:
                raise ValueError(f"ROI {roi} exceeds the {w}x{h} sensor")
        self._do_set_roi(roi)

    # -- acquisition -------------------------------------------------------------------
    @property
    def is_acquiring(self) -> bool:
        return self._acquiring

    @locked
    def start(self) -> None:
        """Start acquisition; stale frames from an earlier run are drained first."""
        self._require_open()
        if self._acquiring:
            return
        self._do_start()
        self._acquiring = True
        n = self._do_flush()
        if n:
            self.log.debug("drained %d stale frame(s) at start", n)

    @locked
    def stop(self) -> None:
        if not self._acquiring:
            return
        try:
            self._do_stop()
        finally:
            self._acquiring = False

    @locked
    def flush(self) -> int:
        """Drop every frame already delivered but not grabbed; returns how many."""
        self._require_open()
        return int(self._do_flush()) if self._acquiring else 0

    @locked
    def trigger(self) -> None:
        """Expose one frame now (software trigger)."""
        self._require_open()
        if self._mode is not TriggerMode.SOFTWARE:
            raise DeviceStateError(f"camera {self.name!r}: trigger() needs software trigger "
                                   f"mode, not {self._mode.value}")
        if not self._acquiring:
            raise DeviceStateError(f"camera {self.name!r}: trigger() before start()")
        self._do_trigger()

    def grab(self, timeout_s: float) -> Frame:
        """Next frame, or :class:`DeviceTimeout` after ``timeout_s`` seconds."""
        t = check_timeout(timeout_s)
        with self._lock:
            self._require_open()
            if not self._acquiring:
                raise DeviceStateError(f"camera {self.name!r}: grab() before start()")
            return self._do_grab(t)

    def snap(self, timeout_s: float) -> Frame:
        """Convenience: one frame in the current mode (starts/stops if needed)."""
        with self._lock:
            started = not self._acquiring
            if started:
                self.start()
            try:
                if self._mode is TriggerMode.SOFTWARE:
                    self.trigger()
                elif self._mode is TriggerMode.FREE_RUN:
                    self.flush()
                return self.grab(timeout_s)
            finally:
                if started:
                    self.stop()

    def _do_close(self) -> None:  # default: stop if needed, then driver close
        if self._acquiring:
            try:
                self._do_stop()
            finally:
                self._acquiring = False
        self._do_release()

    # -- hooks -------------------------------------------------------------------------
    @abc.abstractmethod
    def _do_get_exposure(self) -> float: ...

    @abc.abstractmethod
    def _do_set_exposure(self, exposure_us: float) -> float: ...

    def _do_get_gain(self) -> float:
        return 0.0

    def _do_set_gain(self, gain: float) -> float:
        raise NotImplementedError

    @abc.abstractmethod
    def _do_set_trigger_mode(self, mode: TriggerMode) -> None: ...

    def _do_set_roi(self, roi: Roi | None) -> None:
        raise NotImplementedError

    @abc.abstractmethod
    def _do_start(self) -> None: ...

    @abc.abstractmethod
    def _do_stop(self) -> None: ...

    @abc.abstractmethod
    def _do_flush(self) -> int: ...

    @abc.abstractmethod
    def _do_trigger(self) -> None: ...

    @abc.abstractmethod
    def _do_grab(self, timeout_s: float) -> Frame: ...

    @abc.abstractmethod
    def _do_release(self) -> None: ...

