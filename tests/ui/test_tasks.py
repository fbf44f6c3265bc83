"""Background tasks: results on the GUI thread, errors as messages, dropped when the widget
that asked is gone."""
from __future__ import annotations

import threading
import time

from PySide6.QtWidgets import QWidget

from slgui.ui.tasks import active_tasks, run_task


def test_result_and_error_on_the_gui_thread(qtbot):
    got, errs = [], []
    run_task(lambda a, b: (a + b, threading.current_thread().name), 2, 3,
             done=lambda r: got.append((r, threading.current_thread().name)))
    run_task(lambda: 1 / 0, failed=errs.append)
    qtbot.waitUntil(lambda: bool(got) and bool(errs), timeout=5000)
    (value, worker), gui = got[0]
    assert value == 5 and worker.startswith("slgui-") and gui == threading.main_thread().name
    assert "division" in errs[0]
    qtbot.waitUntil(lambda: active_tasks() == 0, timeout=5000)


def test_outcome_dropped_when_the_owner_was_deleted(qtbot):
    owner = QWidget()
    got = []
    gate = threading.Event()
    run_task(lambda: gate.wait(5) or "late", done=got.append, owner=owner)
    owner.deleteLater()
    qtbot.wait(50)
    gate.set()
    time.sleep(0.05)
    qtbot.wait(200)
    assert got == []
