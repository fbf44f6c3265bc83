"""Trigger controller protocol: a pulse train to camera and projector (thesis 5.2.3, 6.1).

The thesis' chipKIT Max32 sends one synchronised pulse per frame to the camera and the
projector: 10 µs wide, 6250 µs period (160 Hz, micro rig) or 9800 µs (102 Hz, macro rig).
``count = 0`` means run until stopped. ``delay_us`` delays the projector output against
the camera output (Table 16 "triggering delay time").
"""
from __future__ import annotations

import abc
import time
from dataclasses import dataclass

from .base import Device, check_timeout, locked
from .capabilities import TriggerCaps
from .errors import DeviceStateError, DeviceTimeout

__all__ = ["TriggerController", "TriggerConfig", "TriggerStatus", "TriggerState",
           "PULSE_WIDTH_RANGE_US", "PERIOD_RANGE_US", "MAX_COUNT"]

PULSE_WIDTH_RANGE_US = (1, 100_000)
PERIOD_RANGE_US = (100, 10_000_000)
MAX_COUNT = 1_000_000_000


class TriggerState:
    IDLE = "IDLE"
    ARMED = "ARMED"
    RUNNING = "RUNNING"
    DONE = "DONE"
    ALL = (IDLE, ARMED, RUNNING, DONE)


@dataclass(frozen=True)
class TriggerConfig:
    width_us: int = 10
    period_us: int = 6250
    count: int = 0
    delay_us: int = 0

    def __post_init__(self):
        for k in ("width_us", "period_us", "count", "delay_us"):
            v = getattr(self, k)
            if isinstance(v, bool) or int(v) != v:
                raise ValueError(f"trigger {k} must be an integer, got {v!r}")
            object.__setattr__(self, k, int(v))
        lo, hi = PULSE_WIDTH_RANGE_US
        if not lo <= self.width_us <= hi:
            raise ValueError(f"trigger pulse width {self.width_us} us outside {lo}..{hi} us")
        lo, hi = PERIOD_RANGE_US
        if not lo <= self.period_us <= hi:
            raise ValueError(f"trigger period {self.period_us} us outside {lo}..{hi} us")
        if self.width_us >= self.period_us:
            raise ValueError(f"trigger pulse width {self.width_us} us must be shorter than "
                             f"the period {self.period_us} us")
        if not 0 <= self.count <= MAX_COUNT:
            raise ValueError(f"trigger count {self.count} outside 0..{MAX_COUNT} (0 = endless)")
        if not 0 <= self.delay_us <= self.period_us - self.width_us:
            raise ValueError(f"trigger delay {self.delay_us} us outside 0..period-width")

    @property
    def frequency_hz(self) -> float:
        return 1e6 / self.period_us

    @property
    def duration_s(self) -> float | None:
        return None if self.count == 0 else self.count * self.period_us / 1e6


@dataclass(frozen=True)
class TriggerStatus:
    state: str
    sent: int
    config: TriggerConfig
    error: str = ""

    @property
    def running(self) -> bool:
        return self.state in (TriggerState.RUNNING, TriggerState.ARMED)


class TriggerController(Device):
    role = "trigger"

    def __init__(self, name: str | None = None):
        super().__init__(name)
        self._config = TriggerConfig()

    @abc.abstractmethod
    def capabilities(self) -> TriggerCaps: ...

    @property
    def config(self) -> TriggerConfig:
        return self._config

    @locked
    def configure(self, width_us: int = 10, period_us: int = 6250, count: int = 0,
                  delay_us: int = 0) -> TriggerConfig:
        """Set the pulse train (only while stopped)."""
        self._require_open()
        cfg = TriggerConfig(width_us, period_us, count, delay_us)
        if cfg.delay_us and TriggerCaps.DELAY not in self.capabilities():
            raise ValueError(f"trigger {self.name!r} has no projector delay output")
        st = self._do_status()
        if st.state in (TriggerState.RUNNING, TriggerState.ARMED):
            raise DeviceStateError(f"trigger {self.name!r}: stop before reconfiguring")
        self.log.debug("configure %s", cfg)
        self._do_configure(cfg)
        self._config = cfg
        return cfg

    @locked
    def arm(self) -> None:
        """Prepare outputs; the train starts on :meth:`start` (or an external start edge)."""
        self._require_open()
        if TriggerCaps.ARM not in self.capabilities():
            raise ValueError(f"trigger {self.name!r} cannot be armed")
        self._do_arm()

    @locked
    def start(self) -> None:
        self._require_open()
        self.log.debug("start")
        self._do_start()

    @locked
    def stop(self) -> None:
        """Stop pulsing now. Safe in any state (also when closed: does nothing)."""
        if self._opened:
            self.log.debug("stop")
            self._do_stop()

    @locked
    def status(self) -> TriggerStatus:
        self._require_open()
        return self._do_status()

    def wait_done(self, timeout_s: float, poll_s: float = 0.005) -> TriggerStatus:
        """Wait until a counted train has been sent completely."""
        t = check_timeout(timeout_s)
        deadline = time.monotonic() + t
        while True:
            st = self.status()
            if st.state in (TriggerState.DONE, TriggerState.IDLE):
                return st
            if time.monotonic() >= deadline:
                raise DeviceTimeout(f"trigger {self.name!r}: train not finished within {t:g} s "
                                    f"({st.sent} of {st.config.count} pulses)")
            time.sleep(poll_s)

    def _do_close(self) -> None:
        try:
            self._do_stop()
        finally:
            self._do_release()

    # -- hooks -------------------------------------------------------------------------
    @abc.abstractmethod
    def _do_configure(self, cfg: TriggerConfig) -> None: ...

    def _do_arm(self) -> None:
        raise NotImplementedError

    @abc.abstractmethod
    def _do_start(self) -> None: ...

    @abc.abstractmethod
    def _do_stop(self) -> None: ...

    @abc.abstractmethod
    def _do_status(self) -> TriggerStatus: ...

    @abc.abstractmethod
    def _do_release(self) -> None: ...
