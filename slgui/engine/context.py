"""Per-run context: cancel/pause/deadline checkpoints, progress and event emission.

Cancel is a ``threading.Event`` checked between frames (:meth:`RunContext.checkpoint`);
pause blocks at the next checkpoint until resumed (hardware-timed acquisition first
stops its pulse train through the ``on_pause`` hook, and re-arms after). Every sleep is
sliced so cancel stays responsive.
"""
from __future__ import annotations

import threading
import time
from typing import Callable

from .events import AwaitingUser, Progress
from .state import RunState

__all__ = ["RunContext", "Canceled", "DeadlineExceeded"]


class Canceled(Exception):
    """The run was canceled (raised at a checkpoint)."""


class DeadlineExceeded(Exception):
    """The sequence's own ``timeout_s`` passed."""


class RunContext:
    def __init__(self, engine, run_id: int, kind: str, total_frames: int,
                 deadline: float | None):
        self.engine = engine
        self.run_id = run_id
        self.kind = kind
        self.total = int(total_frames)
        self.done = 0
        self.deadline = deadline
        self.cancel_event: threading.Event = engine._cancel
        self.pause_event: threading.Event = engine._pause
        self.t0 = time.monotonic()
        self.frames_after_cancel = 0

    # -- control -----------------------------------------------------------------------
    @property
    def canceled(self) -> bool:
        return self.cancel_event.is_set()

    def checkpoint(self, on_pause: Callable[[], None] | None = None) -> bool:
        """Raise on cancel/deadline; block while paused. Returns True if it paused."""
        if self.cancel_event.is_set():
            raise Canceled()
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise DeadlineExceeded()
        if not self.pause_event.is_set():
            return False
        if on_pause is not None:
            on_pause()
        self.engine._set_state(RunState.PAUSED)
        while self.pause_event.is_set():
            if self.cancel_event.wait(0.02):
                raise Canceled()
        self.engine._set_state(RunState.RUNNING)
        return True

    def sleep(self, seconds: float) -> None:
        """Interruptible sleep (cancel/pause/deadline honoured every 20 ms)."""
        end = time.monotonic() + max(0.0, float(seconds))
        while True:
            self.checkpoint()
            left = end - time.monotonic()
            if left <= 0:
                return
            self.cancel_event.wait(min(left, 0.02))

    def await_user(self, message: str) -> None:
        """Pause the run and ask the user (``engine.resume()`` continues)."""
        self.pause_event.set()
        self.emit(AwaitingUser(run_id=self.run_id, message=message))
        self.engine._set_message(message)
        self.checkpoint()
        self.engine._set_message("")

    # -- reporting ---------------------------------------------------------------------
    def emit(self, event) -> None:
        self.engine.bus.emit(event)

    def progress(self, n: int = 1, label: str = "") -> None:
        self.done += n
        self.engine._set_progress(self.done, self.total, label)
        self.emit(Progress(run_id=self.run_id, done=self.done, total=self.total, label=label))
