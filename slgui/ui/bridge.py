"""EngineBridge: the one Qt object between the GUI and the Qt-free acquisition engine.

Every panel, the calibration wizard and the diagnostics widgets talk to the rig only through
an :class:`EngineBridge` (``bridge``). It owns (or wraps) a :class:`slgui.engine.engine.Engine`
and guarantees three things:

1. **The GUI thread never waits on hardware.** Every command returns at once. Commands the
   engine refuses straight away (bad sequence, engine busy, not connected) are reported on
   :attr:`error` and the method returns ``False``/``None``; results of accepted commands come
   back later on the GUI thread, through the optional ``done`` callback and the signals.
2. **Signals are emitted on the GUI thread.** Engine events (worker thread) are queued to the
   bridge's thread and re-emitted as typed signals, so slots may touch widgets directly.
3. **The preview shows the latest frame.** A ~30 Hz ``QTimer`` reads the engine's single-slot
   latest-frame buffer and emits :attr:`previewFrame` only when a new frame arrived; frames
   taken during a run show up there too. Individual ``FrameAcquired`` events are *not*
   forwarded (a fast hardware-timed scan would flood the GUI); use ``SequenceData`` /
   ``ScanFramesReady`` for sequence results.

Signals (all on the GUI thread)
-------------------------------
===========================================  =================================================
``connectedChanged(bool)``                   connected / disconnected
``stateChanged(RunState, object, str)``      run state, FinishReason or None, message
``busyChanged(bool)``                        a run (or connect) is in progress
``progress(int, int, str)``                  frames done, frames total, label (coalesced
                                             to <= 20 Hz; a run's last update always comes)
``scanFramesReady(object)``                  :class:`~slgui.engine.events.ScanFramesReady`
``decoded(object)``                          :class:`~slgui.core.decode.Correspondence`
``pointCloudReady(object, dict)``            :class:`~slgui.core.pipeline.ScanResult`, info
``sequenceData(str, int, dict)``             kind, index, data (sweep points, trials, poses)
``awaitingUser(str)``                        the run paused itself: call :meth:`resume`
``runFinished(object)``                      :class:`~slgui.engine.state.RunResult`
``previewFrame(object)``                     newest :class:`~slgui.devices.camera.Frame`
``fpsChanged(float)``                        measured camera frame rate (frames/s, 1 s window)
``logMessage(int, str)``                     logging level, text
``error(str, str)``                          *source*, message — shown where it happened
``event(object)``                            every forwarded engine event, unchanged
===========================================  =================================================

Error sources are ``"connect"``, ``"disconnect"``, ``"run"`` (refused or ended ERRORED/TIMEOUT;
the message starts with the sequence kind), ``"preview"``, ``"projector"``, ``"camera"``,
``"stage"``, ``"focus"`` and ``"twin"``; a panel shows the errors of its own sources.

Example (a diagnostics panel)::

    def start(self):
        seq = IntensitySweep(levels=tuple(range(40, 211, 10)))
        if self.bridge.run(seq, done=self._on_result) is None:
            return                              # refused: the message went to bridge.error
    def _on_result(self, res):                  # RunResult, on the GUI thread
        if res.ok:
            self.plot(res.data)                 # IntensityCurve

    bridge.sequenceData.connect(panel.on_point)  # live points while the sweep runs

Tests and the app construct it as ``EngineBridge()`` (a new engine) and connect with
``bridge.connect_profile("macro-twin")`` or a :class:`~slgui.io.profiles.RigProfile`.
Call :meth:`shutdown` when the window closes.
"""
from __future__ import annotations

import collections
import logging
import time
from typing import Any, Callable

from PySide6.QtCore import QObject, Qt, QTimer, Signal, Slot

from ..engine.engine import Engine, EngineBusy, EngineClosed
from ..engine.events import (AwaitingUser, Decoded, FrameAcquired, LogMessage,
                             PointCloudReady, Progress, RunFinished, ScanFramesReady,
                             SequenceData, StateChanged)
from ..engine.state import EngineStatus, FinishReason, RunResult, RunState

__all__ = ["EngineBridge", "PREVIEW_HZ"]

log = logging.getLogger("slgui.ui.bridge")

PREVIEW_HZ = 30.0
#: Progress repaints are synchronous in Qt: at most one every PROGRESS_MS milliseconds.
PROGRESS_MS = 50
#: Exceptions a command may raise synchronously; they become ``error`` signals.
_REFUSALS = (ValueError, EngineBusy, EngineClosed, FileNotFoundError, RuntimeError)


class EngineBridge(QObject):
    """Qt facade of an :class:`Engine` (see the module docstring for the contract)."""

    connectedChanged = Signal(bool)
    stateChanged = Signal(object, object, str)
    busyChanged = Signal(bool)
    progress = Signal(int, int, str)
    scanFramesReady = Signal(object)
    decoded = Signal(object)
    pointCloudReady = Signal(object, dict)
    sequenceData = Signal(str, int, dict)
    awaitingUser = Signal(str)
    runFinished = Signal(object)
    previewFrame = Signal(object)
    fpsChanged = Signal(float)
    logMessage = Signal(int, str)
    error = Signal(str, str)
    event = Signal(object)

    # internal: worker thread -> GUI thread
    _incoming = Signal(object)
    _futureDone = Signal(object, object, object)

    def __init__(self, engine: Engine | None = None, parent: QObject | None = None,
                 preview_hz: float = PREVIEW_HZ):
        super().__init__(parent)
        self._own_engine = engine is None
        self._engine = engine if engine is not None else Engine()
        self._profile = None
        self._connected = self._engine.devices is not None
        self._busy = self._engine.state.busy
        self._closed = False
        self._last_seq = 0
        self._last_frame = None
        self._arrivals: collections.deque[float] = collections.deque()
        self._fps = 0.0
        self._pending_progress: tuple | None = None
        self._progress_timer = QTimer(self)
        self._progress_timer.setSingleShot(True)
        self._progress_timer.setInterval(PROGRESS_MS)
        self._progress_timer.timeout.connect(self._flush_progress)
        self._incoming.connect(self._dispatch, Qt.ConnectionType.QueuedConnection)
        self._futureDone.connect(self._finish_future, Qt.ConnectionType.QueuedConnection)
        self._token = self._engine.subscribe(self._from_worker)
        self._timer = QTimer(self)
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._timer.setInterval(max(1, int(round(1000.0 / preview_hz))))
        self._timer.timeout.connect(self._poll_frame)
        self._timer.start()

    # ============================================================== properties ====
    @property
    def engine(self) -> Engine:
        """The wrapped engine (read its ``rig``, ``devices``, ``bench``, ``status()``; act on
        it through the bridge so refusals and results reach the GUI thread)."""
        return self._engine

    @property
    def profile(self):
        """The :class:`~slgui.io.profiles.RigProfile` of the current/last connection."""
        return self._profile

    @property
    def rig(self):
        """The connected rig's calibration (:class:`~slgui.core.rig.Rig`) or None."""
        return self._engine.rig

    @property
    def devices(self):
        return self._engine.devices

    @property
    def bench(self):
        """The digital twin bench (twin / emulated rigs) or None."""
        return self._engine.bench

    @property
    def is_connected(self) -> bool:
        return self._connected

    @property
    def is_busy(self) -> bool:
        return self._busy

    @property
    def state(self) -> RunState:
        return self._engine.state

    @property
    def fps(self) -> float:
        return self._fps

    @property
    def latest_frame(self):
        """The newest frame the preview timer has seen (``Frame`` or None)."""
        return self._last_frame

    def status(self) -> EngineStatus:
        return self._engine.status()

    def capabilities(self) -> dict:
        """``{role: capability Flag}`` of the connected devices (empty when disconnected)."""
        devs = self._engine.devices
        return {} if devs is None else {d.role: d.capabilities() for d in devs.devices()}

    # ================================================================ commands ====
    def connect_profile(self, profile="macro-twin", bench=None,
                        done: Callable[[None], None] | None = None) -> bool:
        """Connect the rig of ``profile`` (name, path or RigProfile); ``connectedChanged``
        follows. Already connected to another rig: disconnect first."""
        from ..io.profiles import RigProfile, load_profile

        try:
            prof = profile if isinstance(profile, RigProfile) else load_profile(profile)
            fut = self._engine.connect(prof, bench=bench)
        except _REFUSALS as e:
            self._refused("connect", e)
            return False
        self._profile = prof
        self._watch(fut, "connect", done, on_ok=self._connected_ok)
        return True

    def disconnect_rig(self, done: Callable[[None], None] | None = None) -> bool:
        try:
            fut = self._engine.disconnect()
        except _REFUSALS as e:
            self._refused("disconnect", e)
            return False
        self._watch(fut, "disconnect", done, on_ok=lambda _: self._set_connected(False))
        return True

    def run(self, sequence, done: Callable[[RunResult], None] | None = None) -> int | None:
        """Start a sequence (:mod:`slgui.engine.sequences`); returns its run id, or None if
        refused (reason on ``error("run", ...)``). ``done(RunResult)`` runs on the GUI thread
        whatever the finish reason; ERRORED/TIMEOUT runs also go to ``error``."""
        try:
            fut = self._engine.run(sequence)
        except _REFUSALS as e:
            self._refused("run", e, prefix=getattr(sequence, "kind", "run"))
            return None
        run_id = self._engine.status().run_id
        self._set_busy(True)
        self._watch(fut, "run", done)
        return run_id

    def cancel(self) -> None:
        """Cancel the current run at the next frame boundary (no-op when idle)."""
        self._engine.cancel()

    def pause(self) -> None:
        self._engine.pause()

    def resume(self) -> None:
        self._engine.resume()

    def start_preview(self, done=None) -> bool:
        return self._command("preview", lambda: self._engine.start_preview(), done)

    def stop_preview(self, done=None) -> bool:
        return self._command("preview", lambda: self._engine.stop_preview(), done)

    def snap(self, done: Callable[[Any], None] | None = None) -> bool:
        """One frame now (``done(Frame)``); it also lands in the preview."""
        return self._command("camera", lambda: self._engine.snap(), done)

    def show_image(self, image, done=None) -> bool:
        """Project an arbitrary ``(H, W)`` command image (projector resolution)."""
        return self._command("projector", lambda: self._engine.show(image), done)

    def show_pattern(self, patterns, name: str, done=None) -> bool:
        """Project frame ``name`` of a :class:`~slgui.core.patterns.PatternSet`."""
        return self._command("projector", lambda: self._engine.show_pattern(patterns, name), done)

    def blank(self, done=None) -> bool:
        return self._command("projector", lambda: self._engine.blank(), done)

    def set_exposure(self, exposure_us: float, done=None) -> bool:
        return self._command("camera", lambda: self._engine.set_exposure(exposure_us), done)

    def move_stage(self, z_mm: float, done=None) -> bool:
        return self._command("stage", lambda: self._engine.move_stage(z_mm), done)

    def move_focus(self, position_mm: float, done=None) -> bool:
        return self._command("focus", lambda: self._engine.move_focus(position_mm), done)

    def set_rig(self, rig, done=None) -> bool:
        """Use calibration ``rig`` for the following scans (errors: ``error("calibration", ...)``)."""
        return self._command("calibration", lambda: self._engine.set_rig(rig), done)

    def set_twin_scene(self, name: str, **params) -> bool:
        """Twin rigs: put scene ``name`` (``slgui.sim.scenes.NAMES``) under the sensor."""
        bench = self._engine.bench
        if bench is None:
            self.error.emit("twin", "this rig has no digital twin: scenes apply to twin rigs only")
            return False
        from ..sim import scenes

        micro = bool(self._profile is not None and (self._profile.twin or {}).get("kind") == "micro")
        try:
            bench.set_scene(scenes.make(name, micro=micro, **params))
        except (ValueError, TypeError) as e:
            self.error.emit("twin", f"scene {name!r}: {e}")
            return False
        return True

    def shutdown(self) -> None:
        """Stop the preview timer, detach from the engine and (if owned) shut it down."""
        if self._closed:
            return
        self._closed = True
        self._timer.stop()
        self._engine.unsubscribe(self._token)
        if self._own_engine:
            self._engine.shutdown()

    # ============================================================== internals ====
    def _refused(self, source: str, exc: BaseException, prefix: str | None = None) -> None:
        msg = str(exc) or type(exc).__name__
        if prefix:
            msg = f"{prefix}: {msg}"
        log.info("%s refused: %s", source, msg)
        self.error.emit(source, msg)

    def _command(self, source: str, start: Callable, done) -> bool:
        try:
            fut = start()
        except _REFUSALS as e:
            self._refused(source, e)
            return False
        self._watch(fut, source, done)
        return True

    def _watch(self, fut, source: str, done, on_ok=None) -> None:
        """Deliver the future's outcome to the GUI thread (``_finish_future``)."""
        ctx = (source, done, on_ok)
        fut.add_done_callback(lambda f, c=ctx: self._post_future(c, f))

    def _post_future(self, ctx, fut) -> None:
        if not self._closed:
            self._futureDone.emit(ctx, fut, None)

    @Slot(object, object, object)
    def _finish_future(self, ctx, fut, _unused) -> None:
        source, done, on_ok = ctx
        if fut.cancelled():
            return
        exc = fut.exception()
        if exc is not None:
            self.error.emit(source, str(exc) or type(exc).__name__)
            if source == "connect":
                self._set_connected(False)
            return
        result = fut.result()
        if on_ok is not None:
            on_ok(result)
        if source == "run" and isinstance(result, RunResult):
            if result.reason in (FinishReason.ERRORED, FinishReason.TIMEOUT):
                self.error.emit("run", f"{result.kind}: {result.message}")
            self._set_busy(self._engine.state.busy)
        if done is not None:
            try:
                done(result)
            except Exception:       # a slot must never take the GUI down
                log.exception("bridge callback for %s failed", source)
                self.error.emit(source, "internal error in the result handler (see the log)")

    def _connected_ok(self, _result) -> None:
        self._set_connected(True)

    def _set_connected(self, on: bool) -> None:
        if on != self._connected:
            self._connected = on
            if not on:
                self._fps = 0.0
                self._arrivals.clear()
                self.fpsChanged.emit(0.0)
            self.connectedChanged.emit(on)

    def _set_busy(self, on: bool) -> None:
        if on != self._busy:
            self._busy = on
            self.busyChanged.emit(on)

    # -- engine events (worker thread -> GUI thread) ------------------------------------
    def _from_worker(self, ev) -> None:
        """Runs on the engine's worker thread: queue everything but raw frames."""
        if self._closed or isinstance(ev, FrameAcquired):
            return
        self._incoming.emit(ev)

    @Slot(object)
    def _dispatch(self, ev) -> None:
        if self._closed:
            return
        self.event.emit(ev)
        if isinstance(ev, Progress):
            self._pending_progress = (ev.done, ev.total, ev.label)
            if ev.total and ev.done >= ev.total:
                self._flush_progress()
            elif not self._progress_timer.isActive():
                self._progress_timer.start()
            return
        if isinstance(ev, (RunFinished, StateChanged)):
            self._flush_progress()       # progress never arrives after its run ended
        if isinstance(ev, StateChanged):
            self.stateChanged.emit(ev.state, ev.reason, ev.message)
            self._set_busy(ev.state.busy)
            if ev.state in (RunState.DISCONNECTED, RunState.CLOSED):
                self._set_connected(False)
        elif isinstance(ev, ScanFramesReady):
            self.scanFramesReady.emit(ev)
        elif isinstance(ev, Decoded):
            self.decoded.emit(ev.corr)
        elif isinstance(ev, PointCloudReady):
            self.pointCloudReady.emit(ev.result, dict(ev.info))
        elif isinstance(ev, SequenceData):
            self.sequenceData.emit(ev.kind, ev.index, dict(ev.data))
        elif isinstance(ev, AwaitingUser):
            self.awaitingUser.emit(ev.message)
        elif isinstance(ev, RunFinished):
            self.runFinished.emit(ev.result)
        elif isinstance(ev, LogMessage):
            self.logMessage.emit(int(ev.level), ev.message)
            if ev.level >= logging.ERROR and ev.message.startswith("preview"):
                self.error.emit("preview", ev.message)

    def _flush_progress(self) -> None:
        self._progress_timer.stop()
        p, self._pending_progress = self._pending_progress, None
        if p is not None and not self._closed:
            self.progress.emit(*p)

    # -- preview --------------------------------------------------------------------------
    @Slot()
    def _poll_frame(self) -> None:
        frame, seq = self._engine.latest()
        now = time.monotonic()
        if seq != self._last_seq and frame is not None:
            n = seq - self._last_seq if seq > self._last_seq else 1
            self._last_seq = seq
            self._last_frame = frame
            self._arrivals.extend([now] * min(n, 1000))
            self.previewFrame.emit(frame)
        while self._arrivals and now - self._arrivals[0] > 1.0:
            self._arrivals.popleft()
        fps = float(len(self._arrivals))
        if abs(fps - self._fps) >= 0.5 or (fps == 0.0 and self._fps != 0.0):
            self._fps = fps
            self.fpsChanged.emit(fps)
