"""Shared pieces of the diagnostics panels and the calibration wizard (Qt side).

* field factories with units and tooltips (:func:`dspin`, :func:`ispin`);
* :class:`Banner` -- errors and notes shown where they happened;
* :class:`Jobs` -- runs Qt-free library calls off the GUI thread, results back on it;
* :class:`RunControl` -- starts engine sequences through the ``EngineBridge`` for one
  panel: progress bar, cancel, refusals and run errors into the panel's banner;
* :class:`FrameTap` -- keeps what a run's raw ``FrameAcquired`` events carry (the bridge
  does not forward raw frames), reduced on the worker thread by a callable;
* :func:`plot` -- a consistently styled pyqtgraph plot.
"""
from __future__ import annotations

import concurrent.futures as cf
import itertools
import logging
import threading
from typing import Any, Callable

import pyqtgraph as pg
from PySide6.QtCore import QObject, Qt, Signal, Slot
from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import (QDoubleSpinBox, QFormLayout, QHBoxLayout, QLabel, QProgressBar,
                               QPushButton, QSpinBox, QWidget)

__all__ = ["dspin", "ispin", "form", "Banner", "Jobs", "RunControl", "FrameTap", "plot", "button",
           "install_shortcuts",
           "PEN", "COLORS", "MARGIN", "SPACING"]

log = logging.getLogger("slgui.ui.diagnostics")

MARGIN = 8
SPACING = 6
#: plot colours (colour-blind safe, Okabe-Ito)
COLORS = {"data": "#0072B2", "fit": "#D55E00", "band": "#009E73", "alt": "#CC79A7",
          "warn": "#E69F00", "grey": "#777777", "ok": "#009E73", "bad": "#D55E00"}


def PEN(name: str, width: float = 1.6, style=Qt.PenStyle.SolidLine):
    return pg.mkPen(COLORS.get(name, name), width=width, style=style)


FIELD_WIDTH = 128


def form(parent: QWidget | None = None) -> QFormLayout:
    """A form layout with the panels' spacing; fields keep their size (unit suffixes
    line up) and labels are right-aligned next to them."""
    f = QFormLayout(parent)
    f.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.FieldsStayAtSizeHint)
    f.setLabelAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    f.setHorizontalSpacing(10)
    f.setVerticalSpacing(SPACING)
    f.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
    return f


def dspin(value: float, lo: float, hi: float, step: float = 1.0, suffix: str = "",
          decimals: int = 2, tip: str = "", special: str | None = None) -> QDoubleSpinBox:
    """A double spin box with a unit suffix (leading space added) and a tooltip.

    ``special``: text shown at the minimum value (e.g. "profile default")."""
    w = QDoubleSpinBox()
    w.setDecimals(decimals)
    w.setRange(lo, hi)
    w.setSingleStep(step)
    w.setValue(value)
    if suffix:
        w.setSuffix(f" {suffix}")
    if special:
        w.setSpecialValueText(special)
    w.setToolTip(tip)
    w.setKeyboardTracking(False)
    w.setAlignment(Qt.AlignmentFlag.AlignRight)
    w.setMinimumWidth(FIELD_WIDTH)
    return w


def ispin(value: int, lo: int, hi: int, step: int = 1, suffix: str = "", tip: str = "",
          special: str | None = None) -> QSpinBox:
    w = QSpinBox()
    w.setRange(lo, hi)
    w.setSingleStep(step)
    w.setValue(value)
    if suffix:
        w.setSuffix(f" {suffix}")
    if special:
        w.setSpecialValueText(special)
    w.setToolTip(tip)
    w.setKeyboardTracking(False)
    w.setAlignment(Qt.AlignmentFlag.AlignRight)
    w.setMinimumWidth(FIELD_WIDTH)
    return w


def button(text: str, tip: str = "", shortcut: str | None = None, slot=None,
           parent: QWidget | None = None) -> QPushButton:
    """A push button; ``shortcut`` (shown in the tooltip) becomes active once the owning
    panel calls :func:`install_shortcuts` -- scoped to that panel, so two docked panels
    may both use F8."""
    b = QPushButton(text, parent)
    if shortcut:
        seq = QKeySequence(shortcut)
        b.setProperty("slgui_shortcut", seq.toString())
        key = seq.toString(QKeySequence.SequenceFormat.NativeText)
        tip = f"{tip} ({key})" if tip else key
    b.setToolTip(tip)
    if slot is not None:
        b.clicked.connect(lambda _checked=False: slot())
    return b


def install_shortcuts(root: QWidget) -> list[QShortcut]:
    """Give every :func:`button` below ``root`` its key, active while the focus is inside
    ``root``; a key only clicks a button that is visible and enabled.

    The keys avoid the main window's (Ctrl+R/S/O/E, Ctrl+1..3, F5-F7, Esc): F8 runs a
    panel's or page's measurement, Ctrl+Alt+S/O save/open its files, Alt+1..3 switch its
    tabs. Esc stays the main window's: it cancels whatever the engine runs."""
    out = []
    for b in root.findChildren(QPushButton):
        key = b.property("slgui_shortcut")
        if not key:
            continue
        sc = QShortcut(QKeySequence(key), root)
        sc.setContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        sc.activated.connect(lambda b=b: b.click() if b.isEnabled() and b.isVisible() else None)
        out.append(sc)
    return out


def plot(title: str, xlabel: str, xunit: str | None, ylabel: str, yunit: str | None,
         legend: bool = True) -> pg.PlotWidget:
    """A white-background plot with grid, axis labels with units and an optional legend."""
    w = pg.PlotWidget(background="w")
    pi = w.getPlotItem()
    pi.setTitle(title, color="#222", size="10pt")
    for ax in ("left", "bottom"):
        a = pi.getAxis(ax)
        a.setPen(pg.mkPen("#444"))
        a.setTextPen(pg.mkPen("#222"))
    pi.setLabel("bottom", xlabel, units=xunit)
    pi.setLabel("left", ylabel, units=yunit)
    # grey levels, px and % must not get SI prefixes ("kpx")
    for ax in ("left", "bottom"):
        pi.getAxis(ax).enableAutoSIPrefix(False)
    pi.showGrid(x=True, y=True, alpha=0.25)
    if legend:
        pi.addLegend(offset=(10, 10), labelTextColor="#222", brush=pg.mkBrush(255, 255, 255, 220))
    w.setMinimumSize(240, 180)
    return w


class Banner(QLabel):
    """One line of status under a panel: errors red, warnings amber, notes grey."""

    _STYLES = {"error": "background:#fdecea;color:#8a1c12;border:1px solid #f5c2bd;",
               "warn": "background:#fff4e0;color:#7a4b00;border:1px solid #f3d49b;",
               "ok": "background:#e8f5ee;color:#185c37;border:1px solid #b7dfc7;",
               "note": "background:transparent;color:#555;border:1px solid transparent;"}

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setWordWrap(True)
        self.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.kind = "note"
        self.note("")

    def _set(self, kind: str, text: str) -> None:
        self.kind = kind
        self.setStyleSheet(f"QLabel{{{self._STYLES[kind]}border-radius:3px;padding:4px 6px;}}")
        self.setText(text)
        self.setVisible(bool(text))

    def error(self, text: str) -> None:
        self._set("error", text)

    def warn(self, text: str) -> None:
        self._set("warn", text)

    def ok(self, text: str) -> None:
        self._set("ok", text)

    def note(self, text: str) -> None:
        self._set("note", text)

    def clear(self) -> None:    # noqa: D102 - QLabel.clear, also resets the style
        self._set("note", "")


class Jobs(QObject):
    """Run Qt-free calls on one background thread; ``done``/``failed`` run on the GUI thread.

    One thread per owner keeps the calls of a panel in order; a failure's message goes to
    ``failed(message)`` (``ValueError`` text as is, other exceptions with their type).
    """

    _finished = Signal(int, object, object)

    def __init__(self, parent: QObject | None = None, name: str = "slgui-ui-job"):
        super().__init__(parent)
        self._pool = cf.ThreadPoolExecutor(max_workers=1, thread_name_prefix=name)
        self._ids = itertools.count(1)
        self._pending: dict[int, tuple] = {}
        self._lock = threading.Lock()
        self._closed = False
        self._finished.connect(self._deliver, Qt.ConnectionType.QueuedConnection)
        self.destroyed.connect(lambda *_: self._pool.shutdown(wait=False, cancel_futures=True))

    @property
    def busy(self) -> bool:
        with self._lock:
            return bool(self._pending)

    def submit(self, fn: Callable, *args, done: Callable[[Any], None] | None = None,
               failed: Callable[[str], None] | None = None, **kw) -> int:
        if self._closed:
            raise RuntimeError("jobs are shut down")
        jid = next(self._ids)
        with self._lock:
            self._pending[jid] = (done, failed)
        fut = self._pool.submit(fn, *args, **kw)
        fut.add_done_callback(lambda f, j=jid: self._post(j, f))
        return jid

    def _post(self, jid: int, fut: cf.Future) -> None:
        if self._closed:
            return
        if fut.cancelled():
            return
        exc = fut.exception()
        try:
            self._finished.emit(jid, None if exc else fut.result(), exc)
        except RuntimeError:        # the owner was deleted meanwhile
            pass

    @Slot(int, object, object)
    def _deliver(self, jid: int, result, exc) -> None:
        with self._lock:
            done, failed = self._pending.pop(jid, (None, None))
        try:
            if exc is not None:
                msg = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
                if not isinstance(exc, ValueError):
                    log.error("background job failed", exc_info=exc)
                if failed is not None:
                    failed(msg)
            elif done is not None:
                done(result)
        except Exception:      # a slot must never take the GUI down
            log.exception("job result handler failed")

    def shutdown(self, wait: bool = False) -> None:
        self._closed = True
        self._pool.shutdown(wait=wait, cancel_futures=True)


class FrameTap:
    """Collect ``reduce(frame)`` of every raw frame of one run (engine worker thread).

    ``arm(engine)`` before ``bridge.run(...)``: frames of the next run id are kept, in
    order, as ``(name, reduce(frame_image))``; ``disarm()`` unsubscribes and returns them.
    """

    def __init__(self, reduce: Callable[[str, Any], Any]):
        self.reduce = reduce
        self.items: list = []
        self._engine = None
        self._token = None
        self._run_id = None
        self._lock = threading.Lock()

    def arm(self, engine) -> None:
        from ...engine.events import FrameAcquired

        self.disarm()
        self.items = []
        self._engine = engine
        self._run_id = engine.status().run_id + 1
        self._token = engine.subscribe(self._on_event, kinds=(FrameAcquired,))

    def _on_event(self, ev) -> None:
        if ev.run_id != self._run_id:
            return
        item = self.reduce(ev.name, ev.frame.image)
        with self._lock:
            self.items.append((ev.name, item))

    def disarm(self) -> list:
        if self._engine is not None and self._token is not None:
            self._engine.unsubscribe(self._token)
        self._token = None
        with self._lock:
            return list(self.items)


class RunControl(QWidget):
    """Progress bar + Cancel for the sequences one panel starts through the bridge.

    ``start(seq, done)`` returns True if the engine accepted the run; a refusal or an
    ERRORED/TIMEOUT run goes to ``banner``; ``done(RunResult)`` gets every finished run.
    ``runningChanged(bool)`` lets the panel enable/disable its controls.
    """

    runningChanged = Signal(bool)

    def __init__(self, bridge, banner: Banner, parent: QWidget | None = None):
        super().__init__(parent)
        self.bridge = bridge
        self.banner = banner
        self.run_id: int | None = None
        self._done: Callable | None = None
        self._refusal: str | None = None
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(SPACING)
        self.bar = QProgressBar()
        self.bar.setTextVisible(True)
        self.bar.setFormat("idle")
        self.bar.setValue(0)
        self.bar.setToolTip("Frames acquired by the running sequence")
        self.cancel_button = button("Cancel", "Stop the running sequence at the next frame",
                                    None, self.cancel)
        self.cancel_button.setEnabled(False)
        lay.addWidget(self.bar, 1)
        lay.addWidget(self.cancel_button)
        bridge.progress.connect(self._on_progress)

    @property
    def running(self) -> bool:
        return self.run_id is not None

    def _catch(self, source: str, msg: str) -> None:
        if source == "run":
            self._refusal = msg

    def start(self, seq, done: Callable | None = None) -> bool:
        if self.running:
            self.banner.warn("a sequence of this panel is still running: cancel it first")
            return False
        self._refusal = None
        self.bridge.error.connect(self._catch)
        try:
            rid = self.bridge.run(seq, done=self._finished)
        finally:
            self.bridge.error.disconnect(self._catch)
        if rid is None:
            self.banner.error(self._refusal or f"{seq.kind}: the engine refused the run")
            return False
        self.run_id = rid
        self._done = done
        self.bar.setRange(0, max(1, seq.frame_count()))
        self.bar.setValue(0)
        self.bar.setFormat(f"{seq.kind.replace('_', ' ')}: %v / %m frames")
        self.cancel_button.setEnabled(True)
        self.runningChanged.emit(True)
        return True

    def cancel(self) -> None:
        if self.running:
            self.bridge.cancel()
            self.bar.setFormat("canceling ...")

    @Slot(int, int, str)
    def _on_progress(self, done: int, total: int, label: str) -> None:
        if self.running and total:
            self.bar.setRange(0, total)
            self.bar.setValue(done)

    def _finished(self, res) -> None:
        done, self._done = self._done, None
        self.run_id = None
        self.cancel_button.setEnabled(False)
        self.bar.setFormat(f"{res.kind.replace('_', ' ')} {res.reason.value} "
                           f"({res.duration_s:.1f} s)")
        if not res.ok and res.reason.value == "canceled":
            self.banner.warn(f"{res.kind.replace('_', ' ')} canceled")
        elif not res.ok:
            self.banner.error(f"{res.kind.replace('_', ' ')} {res.reason.value}: {res.message}")
        self.runningChanged.emit(False)
        if done is not None:
            done(res)
