"""Linear stage and focus drive protocol: move, home, position, busy, limits, velocity.

Positions in mm. ``move_to(..., wait=True)`` waits (with a timeout) until the controller
reports on-target *and* the position is within ``tolerance_mm`` of the target; a stage
that stops elsewhere raises :class:`StageError` naming target and actual position.
The thesis moves a flat plane along z in 0.1 mm (macro) / 0.01 mm (micro) steps (4.1, 6.3).
"""
from __future__ import annotations

import abc
import math
import time

from .base import Device, check_timeout, locked
from .capabilities import AxisCaps
from .errors import DeviceTimeout, StageError

__all__ = ["LinearAxis", "LinearStage", "FocusDrive"]


class LinearAxis(Device):
    role = "axis"

    def __init__(self, name: str | None = None, tolerance_mm: float = 1e-3,
                 move_timeout_s: float = 30.0, poll_s: float = 0.005):
        super().__init__(name)
        if not tolerance_mm > 0:
            raise ValueError(f"tolerance_mm must be > 0, got {tolerance_mm!r}")
        self.tolerance_mm = float(tolerance_mm)
        self.move_timeout_s = check_timeout(move_timeout_s, "move_timeout_s")
        self.poll_s = float(poll_s)
        self._target: float | None = None

    @abc.abstractmethod
    def capabilities(self) -> AxisCaps: ...

    # -- state -------------------------------------------------------------------------
    @property
    def limits(self) -> tuple[float, float]:
        with self._lock:
            self._require_open()
            return self._do_limits()

    @property
    def position(self) -> float:
        with self._lock:
            self._require_open()
            return float(self._do_position())

    @property
    def busy(self) -> bool:
        with self._lock:
            self._require_open()
            return bool(self._do_busy())

    @property
    def target(self) -> float | None:
        return self._target

    @property
    def velocity(self) -> float:
        with self._lock:
            self._require_open()
            return float(self._do_get_velocity())

    @locked
    def set_velocity(self, mm_per_s: float) -> None:
        self._require_open()
        if AxisCaps.VELOCITY not in self.capabilities():
            raise ValueError(f"{self.role} {self.name!r} has no settable velocity")
        v = float(mm_per_s)
        if not (v > 0 and math.isfinite(v)):
            raise ValueError(f"velocity must be > 0 mm/s, got {mm_per_s!r}")
        self._do_set_velocity(v)

    # -- motion ------------------------------------------------------------------------
    def move_to(self, position_mm: float, wait: bool = True, timeout_s: float | None = None) -> float:
        """Move to ``position_mm``; with ``wait`` returns the settled position."""
        p = float(position_mm)
        with self._lock:
            self._require_open()
            lo, hi = self._do_limits()
            if not (math.isfinite(p) and lo <= p <= hi):
                raise ValueError(f"{self.role} {self.name!r}: target {p:g} mm outside limits "
                                 f"{lo:g}..{hi:g} mm")
            self.log.debug("move to %.6f mm", p)
            self._do_move(p)
            self._target = p
        if wait:
            return self.wait_settled(timeout_s)
        return p

    def move_by(self, delta_mm: float, wait: bool = True, timeout_s: float | None = None) -> float:
        with self._lock:
            base = self._target if self._target is not None else self.position
        return self.move_to(base + float(delta_mm), wait=wait, timeout_s=timeout_s)

    def home(self, wait: bool = True, timeout_s: float | None = None) -> None:
        with self._lock:
            self._require_open()
            if AxisCaps.HOME not in self.capabilities():
                raise ValueError(f"{self.role} {self.name!r} cannot home")
            self.log.debug("home")
            self._do_home()
            self._target = None
        if wait:
            self._wait_not_busy(timeout_s, "homing")

    @locked
    def stop(self) -> None:
        if self._opened:
            self._do_stop()

    def wait_settled(self, timeout_s: float | None = None) -> float:
        """Wait until on target within tolerance; raise :class:`StageError` otherwise."""
        self._wait_not_busy(timeout_s, "move")
        pos = self.position
        tgt = self._target
        if tgt is not None and abs(pos - tgt) > self.tolerance_mm:
            raise StageError(f"{self.role} {self.name!r} did not reach target {tgt:.6f} mm "
                             f"(stopped at {pos:.6f} mm, tolerance {self.tolerance_mm:g} mm)")
        return pos

    def _wait_not_busy(self, timeout_s: float | None, what: str) -> None:
        t = check_timeout(self.move_timeout_s if timeout_s is None else timeout_s)
        deadline = time.monotonic() + t
        while True:
            with self._lock:
                if not self._do_busy():
                    break
            if time.monotonic() >= deadline:
                with self._lock:
                    pos = self._do_position()
                    self._do_stop()
                raise DeviceTimeout(f"{self.role} {self.name!r}: {what} not finished within "
                                    f"{t:g} s (at {pos:.6f} mm, target {self._target})")
            time.sleep(self.poll_s)
        with self._lock:
            err = self._do_check_error()
        if err:
            raise StageError(f"{self.role} {self.name!r}: controller error after {what}: {err}")

    def _do_close(self) -> None:
        try:
            self._do_stop()
        finally:
            self._do_release()

    # -- hooks -------------------------------------------------------------------------
    @abc.abstractmethod
    def _do_limits(self) -> tuple[float, float]: ...

    @abc.abstractmethod
    def _do_position(self) -> float: ...

    @abc.abstractmethod
    def _do_busy(self) -> bool: ...

    @abc.abstractmethod
    def _do_move(self, position_mm: float) -> None: ...

    def _do_home(self) -> None:
        raise NotImplementedError

    @abc.abstractmethod
    def _do_stop(self) -> None: ...

    def _do_get_velocity(self) -> float:
        return float("nan")

    def _do_set_velocity(self, mm_per_s: float) -> None:
        raise NotImplementedError

    def _do_check_error(self) -> str:
        """Controller error text after a move ('' = none)."""
        return ""

    @abc.abstractmethod
    def _do_release(self) -> None: ...


class LinearStage(LinearAxis):
    """Linear stage moving the part (or the rig) along z (thesis 4.1.1, 6.3)."""

    role = "stage"


class FocusDrive(LinearAxis):
    """Focus drive of the microscope optics (thesis 5.4.2 focus stacks)."""

    role = "focus"
