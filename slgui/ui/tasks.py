"""Background work off the GUI thread (exports, reports, sessions, re-processing).

``run_task(fn, *args, done=..., failed=..., owner=widget)`` runs ``fn`` on a worker thread
and calls ``done(result)`` or ``failed(message)`` on the GUI thread — unless ``owner`` (the
widget that asked) has been deleted meanwhile, then the outcome is dropped. The GUI stays
responsive; the task's ``running`` flag lets a panel disable its buttons meanwhile.
"""
from __future__ import annotations

import logging
import threading
from typing import Callable

import shiboken6
from PySide6.QtCore import QObject, Qt, Signal, Slot

__all__ = ["Task", "run_task", "active_tasks"]

log = logging.getLogger("slgui.ui.tasks")
_ACTIVE: set = set()


class Task(QObject):
    finished = Signal(object)        # result
    failed = Signal(str)             # message
    _done = Signal(object, object)   # worker -> GUI thread

    def __init__(self, fn: Callable, args=(), name: str = "task", parent=None, owner=None):
        super().__init__(parent)
        self.fn, self.args, self.name = fn, args, name
        self.owner = owner
        self.running = False
        self._done.connect(self._deliver, Qt.ConnectionType.QueuedConnection)

    def start(self) -> "Task":
        self.running = True
        _ACTIVE.add(self)
        threading.Thread(target=self._work, name=f"slgui-{self.name}", daemon=True).start()
        return self

    def _work(self) -> None:
        try:
            res, err = self.fn(*self.args), None
        except Exception as e:           # delivered to the GUI as a message
            log.warning("%s failed: %s", self.name, e, exc_info=True)
            res, err = None, (str(e) or type(e).__name__)
        self._done.emit(res, err)

    @Slot(object, object)
    def _deliver(self, res, err) -> None:
        self.running = False
        _ACTIVE.discard(self)
        if self.owner is not None and not shiboken6.isValid(self.owner):
            log.info("%s finished after its window closed: result dropped", self.name)
            return
        if err is None:
            self.finished.emit(res)
        else:
            self.failed.emit(err)


def run_task(fn: Callable, *args, done: Callable | None = None, failed: Callable | None = None,
             name: str = "task", owner=None) -> Task:
    t = Task(fn, args, name, owner=owner)
    if done is not None:
        t.finished.connect(done)
    if failed is not None:
        t.failed.connect(failed)
    return t.start()


def active_tasks() -> int:
    return len(_ACTIVE)
