"""Run states, finish reasons and the status snapshot the GUI polls.

State machine (one run at a time)::

    DISCONNECTED --connect--> CONNECTING --ok--> IDLE --run--> RUNNING <--> PAUSED
         ^                        |                              |  cancel
         |<-------- failed -------+                          CANCELING
         |<------------ disconnect (IDLE/FINISHED) --------------+--> FINISHED --run--> RUNNING

A run ends in FINISHED with a :class:`FinishReason`: COMPLETED, CANCELED, ERRORED (with the
error message) or TIMEOUT (the sequence's own deadline passed).
"""
from __future__ import annotations

import enum
from dataclasses import dataclass, field

__all__ = ["RunState", "FinishReason", "EngineStatus", "RunResult"]


class RunState(enum.Enum):
    DISCONNECTED = "disconnected"
    CONNECTING = "connecting"
    IDLE = "idle"
    RUNNING = "running"
    PAUSED = "paused"
    CANCELING = "canceling"
    FINISHED = "finished"
    CLOSED = "closed"

    @property
    def busy(self) -> bool:
        return self in (RunState.RUNNING, RunState.PAUSED, RunState.CANCELING, RunState.CONNECTING)


class FinishReason(enum.Enum):
    COMPLETED = "completed"
    CANCELED = "canceled"
    ERRORED = "errored"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class EngineStatus:
    """A consistent snapshot (safe to read from any thread)."""

    state: RunState
    connected: bool = False
    profile: str | None = None
    run_id: int = 0
    sequence: str | None = None
    progress_done: int = 0
    progress_total: int = 0
    progress_label: str = ""
    finish_reason: FinishReason | None = None
    last_error: str | None = None
    previewing: bool = False
    frames_acquired: int = 0
    sync_mode: str | None = None
    capabilities: dict = field(default_factory=dict)
    message: str = ""

    @property
    def progress(self) -> float:
        return self.progress_done / self.progress_total if self.progress_total else 0.0


@dataclass(frozen=True)
class RunResult:
    """What ``Engine.run(...).result()`` returns."""

    run_id: int
    kind: str
    reason: FinishReason
    message: str = ""
    data: object = None
    duration_s: float = 0.0
    sequence: object = None           # the sequence that ran (frozen dataclass)

    @property
    def ok(self) -> bool:
        return self.reason is FinishReason.COMPLETED
