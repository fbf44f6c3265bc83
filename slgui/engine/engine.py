"""The acquisition engine: one worker thread owning projector, camera, trigger, stage, focus.

Typed API, usable from a GUI thread without blocking — every call returns at once:

====================================  =========================================================
``connect(profile)``                  build and open the rig's devices -> ``Future[None]``
``disconnect()``                      close them -> ``Future[None]``
``run(sequence)``                     run a sequence -> ``Future[RunResult]`` (one at a time)
``cancel()`` / ``pause()`` / ``resume()``  immediate flags, honoured between frames
``start_preview()`` / ``stop_preview()``   ~30 Hz frames into ``latest_frame()``
``snap()``, ``show(image)``, ``blank()``,  manual control while idle -> ``Future``
``set_exposure(us)``, ``move_stage(z)``,
``move_focus(p)``
``status()``                          :class:`~.state.EngineStatus` snapshot
``subscribe(callback, kinds)``        events (:mod:`.events`) on the worker thread
====================================  =========================================================

Whatever happens in a run, ``finally`` blanks the projector, stops the trigger and stops
camera acquisition. Device errors end the run as ERRORED with their message; the
engine stays usable. Raw frames land in a bounded ring (``recent_frames``).
"""
from __future__ import annotations

import concurrent.futures as cf
import logging
import queue
import threading
import time

import numpy as np

from ..core.patterns import PatternSet, render_all, render_frame
from ..devices.camera import Frame, TriggerMode
from ..devices.capabilities import CameraCaps
from .acquire import Acquirer, AcqSettings, choose_mode
from .buffers import FrameRing, LatestFrame
from .context import Canceled, DeadlineExceeded, RunContext
from .events import EventBus, LogMessage, RunFinished, StateChanged
from .noise import NoiseProfile
from .runners import RUNNERS, check_requirements
from .state import EngineStatus, FinishReason, RunResult, RunState

__all__ = ["Engine", "EngineBusy", "EngineClosed"]

log = logging.getLogger("slgui.engine")
_STOP = object()


class EngineBusy(RuntimeError):
    """The engine is running a sequence (or connecting) and cannot take this command."""


class EngineClosed(RuntimeError):
    """The engine was shut down."""


class Engine:
    def __init__(self, ring_frames: int = 64, preview_hz: float = 30.0, name: str = "slgui-engine"):
        self.bus = EventBus()
        self.ring = FrameRing(ring_frames)
        self._latest = LatestFrame()
        self.noise = NoiseProfile()
        self.preview_period_s = 1.0 / float(preview_hz)
        self._cmds: queue.Queue = queue.Queue()
        self._lock = threading.RLock()
        self._cancel = threading.Event()
        self._pause = threading.Event()
        self._state = RunState.DISCONNECTED
        self._devs = None
        self._profile = None
        self._settings = AcqSettings()
        self._settings_averages = 1
        self._run_id = 0
        self._run_pending = False
        self._sequence: str | None = None
        self._progress = (0, 0, "")
        self._finish: FinishReason | None = None
        self._last_error: str | None = None
        self._message = ""
        self._frames = 0
        self._preview = False
        self._preview_mode: TriggerMode | None = None
        self._sync_mode: str | None = None
        self._render_cache: dict = {}
        self._closed = False
        self._thread = threading.Thread(target=self._worker, name=name, daemon=True)
        self._thread.start()

    # ================================================================== public API ====
    # -- lifecycle ---------------------------------------------------------------------
    def connect(self, profile="macro-twin", bench=None) -> cf.Future:
        """Load ``profile`` (name, path or RigProfile), build and open its devices."""
        from ..devices.registry import check_profile
        from ..io.profiles import RigProfile, load_profile

        prof = profile if isinstance(profile, RigProfile) else load_profile(profile)
        check_profile(prof)
        with self._lock:
            if self._closed:
                raise EngineClosed("engine is shut down")
            if self._state.busy or self._run_pending:
                raise EngineBusy(f"engine is {self._state.value}: cannot connect now")
            if self._devs is not None:
                raise EngineBusy("already connected: disconnect() first")
            prev, self._state = self._state, RunState.CONNECTING
        self.bus.emit(StateChanged(run_id=self._run_id, state=RunState.CONNECTING, previous=prev))
        return self._submit(self._do_connect, prof, bench)

    def disconnect(self) -> cf.Future:
        with self._lock:
            if self._state.busy or self._run_pending:
                raise EngineBusy(f"engine is {self._state.value}: cancel the run first")
        return self._submit(self._do_disconnect)

    def shutdown(self, timeout_s: float = 10.0) -> None:
        """Cancel any run, close the devices and stop the worker thread."""
        if self._closed:
            return
        self._cancel.set()
        self._pause.clear()
        self._closed = True
        self._cmds.put(_STOP)
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            log.error("engine worker did not stop within %.1f s", timeout_s)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.shutdown()
        return False

    # -- runs ----------------------------------------------------------------------------
    def run(self, sequence) -> cf.Future:
        """Start ``sequence``; the future resolves to a :class:`RunResult` (never raises for
        device trouble: those end the run ERRORED). Bad sequences raise ``ValueError`` here."""
        if type(sequence) not in RUNNERS:
            raise ValueError(f"not a sequence: {type(sequence).__name__}")
        with self._lock:
            self._require_connected()
            sequence = self._resolve(sequence)
            if self._state.busy or self._run_pending:
                raise EngineBusy(f"engine is {self._state.value}: one run at a time")
            check_requirements(sequence, self._devs, self)
            self._run_pending = True
            self._run_id += 1
            run_id = self._run_id
        return self._submit(self._do_run, sequence, run_id)

    def cancel(self) -> None:
        """Cancel the current run at the next frame boundary (no-op when idle)."""
        prev = None
        with self._lock:
            if self._state in (RunState.RUNNING, RunState.PAUSED) or self._run_pending:
                self._cancel.set()
                if self._state in (RunState.RUNNING, RunState.PAUSED):
                    prev, self._state = self._state, RunState.CANCELING
        if prev is not None:
            self.bus.emit(StateChanged(run_id=self._run_id, state=RunState.CANCELING, previous=prev))

    def pause(self) -> None:
        with self._lock:
            if self._state is RunState.RUNNING:
                self._pause.set()

    def resume(self) -> None:
        self._pause.clear()

    # -- preview and manual control ----------------------------------------------------
    def start_preview(self) -> cf.Future:
        with self._lock:
            self._require_connected()
        return self._submit(self._set_preview, True)

    def stop_preview(self) -> cf.Future:
        return self._submit(self._set_preview, False)

    def latest_frame(self) -> Frame | None:
        return self._latest.get()[0]

    def latest(self) -> tuple[Frame | None, int]:
        """``(frame, sequence_number)``: the number changes with every new frame."""
        return self._latest.get()

    def recent_frames(self, n: int | None = None) -> list:
        return self.ring.recent(n)

    def snap(self, timeout_s: float | None = None) -> cf.Future:
        return self._idle_cmd(self._do_snap, timeout_s)

    def show(self, image) -> cf.Future:
        return self._idle_cmd(lambda im: self._devs.projector.show(
            im, timeout_s=self._settings.present_timeout_s), np.asarray(image))

    def show_pattern(self, ps: PatternSet, name: str) -> cf.Future:
        return self.show(render_frame(ps, name))

    def blank(self) -> cf.Future:
        return self._idle_cmd(lambda: self._devs.projector.blank())

    def set_exposure(self, exposure_us: float) -> cf.Future:
        return self._idle_cmd(lambda e: self._devs.camera.set_exposure(e), float(exposure_us))

    def move_stage(self, z_mm: float, timeout_s: float | None = None) -> cf.Future:
        with self._lock:
            self._require_connected()
            if self._devs.stage is None:
                raise ValueError("this rig has no stage")
        return self._idle_cmd(lambda z: self._devs.stage.move_to(z, timeout_s=timeout_s), float(z_mm))

    def move_focus(self, position_mm: float, timeout_s: float | None = None) -> cf.Future:
        with self._lock:
            self._require_connected()
            if self._devs.focus is None:
                raise ValueError("this rig has no focus drive")
        return self._idle_cmd(lambda p: self._devs.focus.move_to(p, timeout_s=timeout_s),
                              float(position_mm))

    def set_rig(self, rig) -> cf.Future:
        """Use calibration ``rig`` (:class:`~slgui.core.rig.Rig`) for the scans from now on,
        e.g. the one the calibration wizard just saved; sizes must match the devices."""
        from ..core.rig import Rig

        if not isinstance(rig, Rig):
            raise ValueError(f"set_rig needs a slgui.core.rig.Rig, got {type(rig).__name__}")

        def apply(r):
            cam, prj = self._devs.camera, self._devs.projector
            if tuple(prj.resolution) != (r.projector.width, r.projector.height):
                raise ValueError(f"calibration is for a {r.projector.width}x{r.projector.height} "
                                 f"projector but the rig's is {prj.resolution[0]}x{prj.resolution[1]}")
            h, w = cam.sensor_shape
            if (w, h) != (r.camera.width, r.camera.height):
                raise ValueError(f"calibration is for a {r.camera.width}x{r.camera.height} camera "
                                 f"but the rig's is {w}x{h}")
            self._devs.rig = r

        return self._idle_cmd(apply, rig)

    # -- state -------------------------------------------------------------------------
    def status(self) -> EngineStatus:
        with self._lock:
            done, total, label = self._progress
            caps = {}
            if self._devs is not None:
                for d in self._devs.devices():
                    caps[d.role] = str(d.capabilities())
            return EngineStatus(state=self._state, connected=self._devs is not None,
                                profile=self._profile.name if self._profile else None,
                                run_id=self._run_id, sequence=self._sequence,
                                progress_done=done, progress_total=total, progress_label=label,
                                finish_reason=self._finish, last_error=self._last_error,
                                previewing=self._preview, frames_acquired=self._frames,
                                sync_mode=self._sync_mode, capabilities=caps,
                                message=self._message)

    @property
    def state(self) -> RunState:
        return self._state

    @property
    def devices(self):
        """The connected :class:`~slgui.devices.registry.DeviceSet` (None when disconnected).
        Use the engine's methods to act on it; reading its properties is safe."""
        return self._devs

    @property
    def rig(self):
        return None if self._devs is None else self._devs.rig

    @property
    def bench(self):
        return None if self._devs is None else self._devs.bench

    def subscribe(self, callback, kinds=None) -> int:
        return self.bus.subscribe(callback, kinds)

    def unsubscribe(self, token: int) -> None:
        self.bus.unsubscribe(token)

    def save_session(self, path, result: RunResult, patterns: PatternSet | None = None,
                     extra: dict | None = None):
        """Write the scans of ``result`` (frames, settings, calibration) as a session folder."""
        from .session_export import save_run_session

        return save_run_session(self, path, result, patterns=patterns, extra=extra)

    # ================================================================ internals ====
    def _require_connected(self) -> None:
        if self._closed:
            raise EngineClosed("engine is shut down")
        if self._devs is None:
            raise ValueError("engine is not connected: call connect(profile) first")

    def _submit(self, fn, *args) -> cf.Future:
        if self._closed:
            raise EngineClosed("engine is shut down")
        fut: cf.Future = cf.Future()
        self._cmds.put((fn, args, fut))
        return fut

    def _idle_cmd(self, fn, *args) -> cf.Future:
        with self._lock:
            self._require_connected()
            if self._state.busy or self._run_pending:
                raise EngineBusy(f"engine is {self._state.value}: wait for the run to finish")
        return self._submit(fn, *args)

    def _set_state(self, state: RunState, reason: FinishReason | None = None, message: str = "") -> None:
        with self._lock:
            prev = self._state
            if prev is state and reason is None:
                return
            self._state = state
            run_id = self._run_id
        self.bus.emit(StateChanged(run_id=run_id, state=state, previous=prev, reason=reason,
                                   message=message))

    def _set_progress(self, done: int, total: int, label: str) -> None:
        with self._lock:
            self._progress = (done, total, label)

    def _set_message(self, msg: str) -> None:
        with self._lock:
            self._message = msg

    def _on_frame(self, frame: Frame) -> None:
        self.ring.push(frame)
        self._latest.put(frame)
        with self._lock:
            self._frames += 1

    def _rendered(self, ps: PatternSet) -> list:
        key = id(ps)
        hit = self._render_cache.get(key)
        if hit is None or hit[0] is not ps:
            if len(self._render_cache) > 8:
                self._render_cache.clear()
            hit = self._render_cache[key] = (ps, render_all(ps))
        return hit[1]

    def _resolve(self, seq):
        """Fill profile defaults into a sequence (scan ``averages``)."""
        import dataclasses

        from .sequences import ScanSequence

        n = int(self._settings_averages)
        if isinstance(seq, ScanSequence):
            return seq.resolved(n)
        inner = getattr(seq, "scan", None)
        if isinstance(inner, ScanSequence) and inner.averages is None:
            return dataclasses.replace(seq, scan=inner.resolved(n))
        return seq

    # -- worker ----------------------------------------------------------------------------
    def _worker(self) -> None:
        next_preview = time.monotonic()
        while True:
            timeout = 0.1
            if self._preview:
                timeout = max(0.0, next_preview - time.monotonic())
            try:
                item = self._cmds.get(timeout=timeout)
            except queue.Empty:
                if self._preview:
                    next_preview = time.monotonic() + self.preview_period_s
                    self._preview_step()
                continue
            if item is _STOP:
                break
            fn, args, fut = item
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                fut.set_result(fn(*args))
            except BaseException as e:   # delivered to the caller's future
                fut.set_exception(e)
        # shutdown: close devices, drain queue
        try:
            if self._devs is not None:
                self._do_disconnect()
        except Exception:
            log.exception("closing devices at shutdown")
        while True:
            try:
                item = self._cmds.get_nowait()
            except queue.Empty:
                break
            if item is not _STOP:
                item[2].set_exception(EngineClosed("engine shut down"))
        self._set_state(RunState.CLOSED)

    # -- connect / disconnect --------------------------------------------------------------
    def _do_connect(self, profile, bench) -> None:
        from ..devices.registry import build_devices

        try:
            devs = build_devices(profile, bench=bench)
            devs.open()
            try:
                devs.projector.blank()
            except Exception:
                devs.close()
                raise
        except BaseException as e:
            with self._lock:
                self._last_error = f"connect failed: {e}"
            self._set_state(RunState.DISCONNECTED, message=str(e))
            raise
        with self._lock:
            self._devs = devs
            self._profile = profile
            self._settings = AcqSettings.from_profile(profile)
            self._settings_averages = int(profile.acq("averages", 1))
            ring = profile.acq("ring_frames")
            if ring and int(ring) != self.ring.capacity:
                self.ring = FrameRing(int(ring))
            self._last_error = None
            self._render_cache.clear()
            try:
                self._sync_mode = choose_mode(devs, self._settings.mode)
            except ValueError as e:
                self._sync_mode = None
                self._last_error = str(e)
        self._set_state(RunState.IDLE)

    def _do_disconnect(self) -> None:
        self._set_preview(False)
        devs = self._devs
        with self._lock:
            self._devs = None
            self._profile = None
        if devs is not None:
            devs.close()
        self._set_state(RunState.DISCONNECTED)

    # -- preview ---------------------------------------------------------------------------
    def _set_preview(self, on: bool) -> None:
        if on == self._preview:
            return
        cam = self._devs.camera if self._devs else None
        if on:
            caps = cam.capabilities()
            mode = TriggerMode.SOFTWARE if CameraCaps.SOFTWARE_TRIGGER in caps else TriggerMode.FREE_RUN
            cam.stop()
            cam.set_trigger_mode(mode)
            cam.start()
            self._preview_mode = mode
            self._preview = True
        else:
            self._preview = False
            self._preview_mode = None
            if cam is not None and cam.is_open:
                try:
                    cam.stop()
                except Exception as e:
                    log.warning("stopping the preview: %s", e)

    def _preview_step(self) -> None:
        cam = self._devs.camera if self._devs else None
        if cam is None:
            self._preview = False
            return
        try:
            if self._preview_mode is TriggerMode.SOFTWARE:
                cam.trigger()
                f = cam.grab(self._settings.frame_timeout_s)
            else:
                f = cam.grab(max(self.preview_period_s * 3, 0.1))
            self._on_frame(f)
        except Exception as e:
            self._preview = False
            with self._lock:
                self._last_error = f"preview stopped: {e}"
            self.bus.emit(LogMessage(level=logging.ERROR, message=f"preview stopped: {e}"))
            try:
                cam.stop()
            except Exception:
                pass

    def _do_snap(self, timeout_s):
        cam = self._devs.camera
        t = timeout_s or self._settings.frame_timeout_s
        was = self._preview
        if was:
            self._set_preview(False)
        try:
            cam.stop()
            caps = cam.capabilities()
            cam.set_trigger_mode(TriggerMode.SOFTWARE if CameraCaps.SOFTWARE_TRIGGER in caps
                                 else TriggerMode.FREE_RUN)
            f = cam.snap(t)
            self._on_frame(f)
            return f
        finally:
            if was:
                self._set_preview(True)

    # -- runs ------------------------------------------------------------------------------
    def _safe_stop(self) -> list[str]:
        """Blank projector, stop trigger and acquisition; each step independent."""
        errors = []
        devs = self._devs
        if devs is None:
            return errors
        steps = [("projector blank", lambda: devs.projector.blank())]
        if devs.trigger is not None:
            steps.insert(0, ("trigger stop", lambda: devs.trigger.stop()))
        steps.append(("camera stop", lambda: devs.camera.stop()))
        for what, fn in steps:
            try:
                fn()
            except Exception as e:
                errors.append(f"{what} failed: {e}")
                log.error("%s failed after a run: %s", what, e)
        return errors

    def _do_run(self, seq, run_id: int) -> RunResult:
        was_preview = self._preview
        if was_preview:
            self._set_preview(False)
        with self._lock:
            self._run_pending = False
            self._sequence = seq.kind
            self._finish = None
            self._progress = (0, seq.frame_count(), "")
        deadline = time.monotonic() + seq.timeout_s if seq.timeout_s else None
        ctx = RunContext(self, run_id, seq.kind, seq.frame_count(), deadline)
        acq = Acquirer(self, self._devs, ctx, self._settings)
        reason, msg, data = FinishReason.COMPLETED, "", None
        t0 = time.monotonic()
        if self._cancel.is_set():
            reason, msg = FinishReason.CANCELED, "canceled before start"
        else:
            self._set_state(RunState.RUNNING)
            try:
                data = RUNNERS[type(seq)](self, ctx, acq, seq)
            except Canceled:
                reason, msg = FinishReason.CANCELED, "canceled"
            except DeadlineExceeded:
                reason, msg = FinishReason.TIMEOUT, f"{seq.kind} exceeded its {seq.timeout_s:g} s limit"
            except Exception as e:
                reason, msg = FinishReason.ERRORED, str(e) or type(e).__name__
                log.warning("%s run %d errored: %s", seq.kind, run_id, msg)
                log.debug("traceback of run %d", run_id, exc_info=True)
            finally:
                errors = self._safe_stop()
            if errors:
                msg = "; ".join(([msg] if msg else []) + errors)
                if reason is FinishReason.COMPLETED:
                    reason = FinishReason.ERRORED
        self._cancel.clear()
        self._pause.clear()
        res = RunResult(run_id=run_id, kind=seq.kind, reason=reason, message=msg, data=data,
                        duration_s=time.monotonic() - t0, sequence=seq)
        with self._lock:
            self._finish = reason
            if reason is FinishReason.ERRORED or reason is FinishReason.TIMEOUT:
                self._last_error = msg
            self._message = ""
        self._set_state(RunState.FINISHED, reason, msg)
        self.bus.emit(RunFinished(run_id=run_id, kind=seq.kind, reason=reason, message=msg,
                                  result=res))
        if was_preview and self._devs is not None:
            try:
                self._set_preview(True)
            except Exception as e:
                log.warning("could not restart the preview: %s", e)
        return res
