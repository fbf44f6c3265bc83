"""Engine events and a thread-safe event bus with a small, Qt-bridgeable interface.

Callbacks run on the engine's worker thread, synchronously and in order; they must return
quickly (copy what you need, hand heavy work elsewhere). Two state changes are immediate
and come from the calling thread instead: CONNECTING (``connect()``) and CANCELING
(``cancel()``). A callback that raises is logged
and never stops the engine. To use the engine from a Qt GUI without blocking, forward
events to a signal — Qt queues cross-thread emissions to the receiver's thread::

    class EngineBridge(QObject):
        event = Signal(object)
    bridge = EngineBridge()
    engine.subscribe(bridge.event.emit)          # worker thread -> queued -> GUI thread
    bridge.event.connect(main_window.on_engine_event)

or poll :meth:`EventBus.queue` from a timer. The preview does not use events: read
``engine.latest_frame()`` from a ~30 Hz GUI timer (a single-slot buffer, never blocks).
"""
from __future__ import annotations

import itertools
import logging
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

from .state import FinishReason, RunState

__all__ = ["Event", "StateChanged", "Progress", "FrameAcquired", "ScanFramesReady", "Decoded",
           "PointCloudReady", "SequenceData", "AwaitingUser", "LogMessage", "RunFinished",
           "EventBus"]

log = logging.getLogger("slgui.engine.events")


@dataclass(frozen=True, eq=False)
class Event:
    run_id: int = 0
    t: float = field(default_factory=time.monotonic)


@dataclass(frozen=True, eq=False)
class StateChanged(Event):
    state: RunState = RunState.IDLE
    previous: RunState = RunState.IDLE
    reason: FinishReason | None = None
    message: str = ""


@dataclass(frozen=True, eq=False)
class Progress(Event):
    done: int = 0
    total: int = 0
    label: str = ""


@dataclass(frozen=True, eq=False)
class FrameAcquired(Event):
    """One raw camera frame of a sequence (``frame`` is a ``slgui.devices.Frame``)."""

    index: int = 0
    name: str = ""
    frame: Any = None


@dataclass(frozen=True, eq=False)
class ScanFramesReady(Event):
    """All (averaged / corrected / HDR-fused) frames of one scan, by pattern name."""

    scan_index: int = 0
    frames: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Decoded(Event):
    scan_index: int = 0
    corr: Any = None


@dataclass(frozen=True, eq=False)
class PointCloudReady(Event):
    """A reconstructed scan (``result`` is a ``slgui.core.pipeline.ScanResult``)."""

    scan_index: int = 0
    result: Any = None
    info: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class SequenceData(Event):
    """A result item of a non-scan sequence (sweep point, trial, stack slice ...)."""

    kind: str = ""
    index: int = 0
    data: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class AwaitingUser(Event):
    """The run paused itself and waits for ``engine.resume()`` (e.g. move the board)."""

    message: str = ""


@dataclass(frozen=True, eq=False)
class LogMessage(Event):
    level: int = logging.INFO
    message: str = ""


@dataclass(frozen=True, eq=False)
class RunFinished(Event):
    kind: str = ""
    reason: FinishReason = FinishReason.COMPLETED
    message: str = ""
    result: Any = None


class EventBus:
    def __init__(self):
        self._lock = threading.Lock()
        self._subs: dict[int, tuple[Callable[[Event], None], tuple[type, ...] | None]] = {}
        self._ids = itertools.count(1)

    def subscribe(self, callback: Callable[[Event], None],
                  kinds: Iterable[type] | None = None) -> int:
        """Call ``callback(event)`` for every event (or only those of ``kinds``); returns a token."""
        if not callable(callback):
            raise ValueError("subscribe() needs a callable")
        ks = tuple(kinds) if kinds is not None else None
        with self._lock:
            token = next(self._ids)
            self._subs[token] = (callback, ks)
        return token

    def unsubscribe(self, token: int) -> None:
        with self._lock:
            self._subs.pop(token, None)

    def queue(self, maxsize: int = 1000, kinds: Iterable[type] | None = None) -> tuple[int, queue.Queue]:
        """A bounded queue fed with events (oldest dropped when full); ``(token, queue)``."""
        q: queue.Queue = queue.Queue(maxsize=maxsize)

        def put(ev):
            while True:
                try:
                    q.put_nowait(ev)
                    return
                except queue.Full:
                    try:
                        q.get_nowait()
                    except queue.Empty:
                        pass

        return self.subscribe(put, kinds), q

    def emit(self, event: Event) -> None:
        with self._lock:
            subs = list(self._subs.values())
        for cb, kinds in subs:
            if kinds is not None and not isinstance(event, kinds):
                continue
            try:
                cb(event)
            except Exception:
                log.exception("event callback %r failed on %s", cb, type(event).__name__)

    def clear(self) -> None:
        with self._lock:
            self._subs.clear()
