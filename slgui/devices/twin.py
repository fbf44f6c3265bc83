"""Twin devices: every role backed by the digital twin (``slgui.sim``), sharing one bench.

:class:`TwinBench` is the optical table: the twin renderer (``TwinRig``: ``rig``,
``view(scene, stage_z=...)``, ``capture(view, pattern, exposure=..., focus=..., rng=...)``),
the scene, what the projector emits now, the stage z and the focus position. The twin
devices change that state and render from it, so they behave like the real ones:

* :class:`TwinCamera` exposes a frame per software trigger, per camera pulse (hardware
  mode) or continuously (free run, paced by ``frame_period_s``); frames wait in a bounded
  buffer (overflow drops the oldest and is counted, as a real camera's would).
* :class:`TwinProjector` shows images at once (confirmation is immediate), or runs a
  preloaded sequence advanced by projector pulses (external) or by its own clock.
* :class:`TwinTrigger` sends pulse trains — projector pulse, then camera pulse — paced in
  real time times ``time_scale`` (0 = as fast as the camera renders).
* :class:`TwinStage` / :class:`TwinFocus` move at their velocity within limits.

Exposure model: the twin's ``exposure`` is relative; a frame's value is
``exposure_us / exposure_ref_us * power * lit_fraction`` where ``lit_fraction`` is the part
of the exposure the projector illuminates (thesis 6.1: 1400 µs light in 6250 µs exposure).
Faults for tests: camera ``stall_after`` (stops delivering: grabs time out) and ``vanish``;
stage ``stall``/``hang``.
"""
from __future__ import annotations

import collections
import threading
import time
from typing import Callable

import numpy as np

from .base import DeviceInfo
from .camera import Camera, Frame, TriggerMode
from .capabilities import AxisCaps, CameraCaps, ProjectorCaps, TriggerCaps
from .errors import DeviceDisconnected, DeviceError, DeviceTimeout
from .projector import Projector, SequenceTrigger
from .stage import FocusDrive, LinearStage
from .trigger import TriggerConfig, TriggerController, TriggerState, TriggerStatus

__all__ = ["TwinBench", "TwinCamera", "TwinProjector", "TwinTrigger", "TwinStage", "TwinFocus"]


class TwinBench:
    """Shared state of the twin devices (thread-safe)."""

    def __init__(self, twin, scene=None, exposure_ref_us: float = 4800.0, seed: int | None = None,
                 stage_z: float = 0.0, focus: float | None = None):
        self.twin = twin
        self.rig = twin.rig
        self.exposure_ref_us = float(exposure_ref_us)
        # None: the twin's own reproducible per-frame noise stream (TwinRig seed), so frames
        # equal twin.capture_set() of a twin with the same seed; an int: a bench generator
        self.rng = None if seed is None else np.random.default_rng(seed)
        self.lock = threading.RLock()
        self._scene = scene
        self.stage_z = float(stage_z)
        self.focus = focus
        w, h = self.rig.projector.width, self.rig.projector.height
        self._black = np.zeros((h, w), np.uint8)
        self._image: np.ndarray | None = None
        self.projector_seq = 0          # increments at every change of the projected image
        self.projector_label = -1       # index of the shown image in a preloaded set, or -1
        self.projector_power = 1.0
        self.illumination_us: float | None = None
        self._views: dict = {}
        self._listeners: dict[str, list[Callable[[int], None]]] = {"proj": [], "cam": []}
        self.pulses = 0
        self.renders = 0
        #: optional callables overriding stage_z / focus (e.g. an emulated controller's axis)
        self.position_sources: dict[str, Callable[[], float]] = {}

    # -- scene and geometry ------------------------------------------------------------
    @property
    def scene(self):
        return self._scene

    def set_scene(self, scene) -> None:
        with self.lock:
            self._scene = scene
            self._views.clear()

    def _sync_positions(self) -> None:
        src = self.position_sources
        if "stage_z" in src:
            self.stage_z = float(src["stage_z"]())
        if "focus" in src:
            self.focus = float(src["focus"]())

    def view(self):
        with self.lock:
            self._sync_positions()
            if self._scene is None:
                raise ValueError("twin bench has no scene: call set_scene() (or pick one in "
                                 "the rig profile's [twin] table)")
            key = (id(self._scene), round(self.stage_z, 9))
            v = self._views.get(key)
            if v is None:
                if len(self._views) > 8:
                    self._views.clear()
                v = self._views[key] = self.twin.view(self._scene, stage_z=self.stage_z)
            return v

    # -- projector output ----------------------------------------------------------------
    def project(self, image: np.ndarray | None, label: int = -1) -> int:
        with self.lock:
            self._image = image
            self.projector_label = label if image is not None else -1
            self.projector_seq += 1
            return self.projector_seq

    @property
    def projected(self) -> np.ndarray | None:
        return self._image

    # -- pulses ("cables") -----------------------------------------------------------------
    def connect(self, channel: str, fn: Callable[[int], None]) -> None:
        self._listeners[channel].append(fn)

    def disconnect(self, channel: str, fn) -> None:
        if fn in self._listeners[channel]:
            self._listeners[channel].remove(fn)

    def pulse(self, channel: str, index: int) -> None:
        if channel == "cam":
            self.pulses += 1
        for fn in list(self._listeners[channel]):
            fn(index)

    # -- rendering -------------------------------------------------------------------------
    def render(self, exposure_us: float) -> tuple[np.ndarray, dict]:
        with self.lock:
            view = self.view()
            img = self._image if self._image is not None else self._black
            lit = 1.0
            if self.illumination_us is not None and exposure_us > 0:
                lit = min(1.0, self.illumination_us / exposure_us)
            rel = exposure_us / self.exposure_ref_us * self.projector_power * lit
            meta = {"projector_seq": self.projector_seq, "projector_label": self.projector_label,
                    "stage_z": self.stage_z, "focus": self.focus, "exposure_rel": rel}
            rng = self.rng
            focus = self.focus
        frame = self.twin.capture(view, img, exposure=rel, focus=focus, rng=rng)
        self.renders += 1
        return np.asarray(frame), meta


class TwinCamera(Camera):
    driver = "twin"

    def __init__(self, bench: TwinBench, num_buffers: int = 16, frame_period_s: float = 0.0,
                 exposure_us: float | None = None, bit_depth: int | None = None,
                 name: str | None = None):
        super().__init__(name or "twin-camera")
        self.bench = bench
        if int(num_buffers) < 1:
            raise ValueError("num_buffers must be >= 1")
        self._buf: collections.deque[Frame] = collections.deque(maxlen=int(num_buffers))
        self._cv = threading.Condition()
        self.frame_period_s = float(frame_period_s)
        self._exposure = float(exposure_us if exposure_us is not None else bench.exposure_ref_us)
        self._gain = 1.0
        self._depth = bit_depth
        self._frame_no = 0
        self.dropped = 0
        self.delivered = 0
        self._run_thread: threading.Thread | None = None
        self._run_id = 0
        self._stall_after: int | None = None
        self._gone = False
        self._run_error: BaseException | None = None   # a free-run render failure

    # -- faults --------------------------------------------------------------------------
    def stall_after(self, n: int | None) -> None:
        """Deliver ``n`` more frames, then nothing (grabs time out); ``None`` = normal."""
        self._stall_after = None if n is None else self.delivered + int(n)

    def vanish(self) -> None:
        """The camera disappears: every further call fails with DeviceDisconnected."""
        self._gone = True
        with self._cv:
            self._cv.notify_all()

    # -- description -----------------------------------------------------------------------
    def capabilities(self) -> CameraCaps:
        return (CameraCaps.FREE_RUN | CameraCaps.SOFTWARE_TRIGGER | CameraCaps.HARDWARE_TRIGGER |
                CameraCaps.EXPOSURE | CameraCaps.TIMESTAMPS)

    @property
    def sensor_shape(self) -> tuple[int, int]:
        return self.bench.rig.camera.shape

    @property
    def bit_depth(self) -> int:
        if self._depth is None:
            sensor = getattr(self.bench.twin, "sensor", None)
            self._depth = int(getattr(sensor, "bit_depth", 8))
        return self._depth

    def info(self) -> DeviceInfo:
        h, w = self.sensor_shape
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name,
                          model=f"twin camera {w}x{h}", extra={"bit_depth": self.bit_depth})

    # -- hooks ---------------------------------------------------------------------------------
    def _check(self) -> None:
        if self._gone:
            raise DeviceDisconnected(f"camera {self.name!r}: device vanished")

    def _do_open(self) -> None:
        self._check()
        self.bench.connect("cam", self._on_pulse)

    def _do_release(self) -> None:
        self.bench.disconnect("cam", self._on_pulse)

    def _do_get_exposure(self) -> float:
        return self._exposure

    def _do_set_exposure(self, exposure_us: float) -> float:
        self._check()
        self._exposure = float(exposure_us)
        return self._exposure

    def _do_get_gain(self) -> float:
        return self._gain

    def _do_set_trigger_mode(self, mode: TriggerMode) -> None:
        self._check()

    def _do_start(self) -> None:
        self._check()
        if self._mode is TriggerMode.FREE_RUN:
            self._run_id += 1
            self._run_thread = threading.Thread(target=self._free_run, args=(self._run_id,),
                                                name=f"{self.name}-freerun", daemon=True)
            self._run_thread.start()

    def _do_stop(self) -> None:
        self._run_id += 1
        t, self._run_thread = self._run_thread, None
        if t is not None and t is not threading.current_thread():
            t.join(timeout=5.0)

    def _do_flush(self) -> int:
        with self._cv:
            n = len(self._buf)
            self._buf.clear()
            return n

    def _do_trigger(self) -> None:
        self._check()
        self._expose()

    def _do_grab(self, timeout_s: float) -> Frame:
        self._check()
        deadline = time.monotonic() + timeout_s
        with self._cv:
            while not self._buf:
                left = deadline - time.monotonic()
                if left <= 0 or self._gone or self._run_error is not None:
                    break
                self._cv.wait(left)
            self._check()
            if not self._buf and self._run_error is not None:
                e, self._run_error = self._run_error, None
                raise DeviceError(f"camera {self.name!r}: free-run rendering failed: {e}") from e
            if not self._buf:
                raise DeviceTimeout(f"camera {self.name!r}: no frame within {timeout_s:g} s "
                                    f"({self._mode.value} trigger)")
            return self._buf.popleft()

    # -- exposure --------------------------------------------------------------------------------
    def _expose(self) -> None:
        if self._gone or (self._stall_after is not None and self.delivered >= self._stall_after):
            return
        img, meta = self.bench.render(self._exposure)
        self._frame_no += 1
        f = Frame(image=img, frame_id=self._frame_no, timestamp_s=time.monotonic(),
                  exposure_us=self._exposure, gain=self._gain, trigger_mode=self._mode,
                  bit_depth=self.bit_depth, meta=meta)
        with self._cv:
            if len(self._buf) == self._buf.maxlen:
                self.dropped += 1
            self._buf.append(f)
            self.delivered += 1
            self._cv.notify_all()

    def _on_pulse(self, index: int) -> None:
        if self._acquiring and self._mode is TriggerMode.HARDWARE:
            self._expose()

    def _free_run(self, run_id: int) -> None:
        nxt = time.monotonic()
        while self._run_id == run_id and not self._gone:
            try:
                self._expose()
            except Exception as e:           # surfaced by the next grab()
                self._run_error = e
                with self._cv:
                    self._cv.notify_all()
                return
            period = max(self.frame_period_s, self._exposure * 1e-6 if self.frame_period_s else 0)
            nxt += period
            dt = nxt - time.monotonic()
            if dt > 0:
                time.sleep(dt)
            else:
                nxt = time.monotonic()
                time.sleep(0.0005)     # yield: never spin


class TwinProjector(Projector):
    driver = "twin"

    def __init__(self, bench: TwinBench, name: str | None = None):
        super().__init__(name or "twin-projector")
        self.bench = bench
        self._order: list[int] = []
        self._pos = -1
        self._repeat = False
        self._internal_run = 0
        self._internal: threading.Thread | None = None
        self._illum: tuple[float, float] | None = None
        self._power = 1.0
        self.shown = 0

    def capabilities(self) -> ProjectorCaps:
        return (ProjectorCaps.SHOW_IMAGE | ProjectorCaps.PRESENT_CONFIRM | ProjectorCaps.PRELOAD |
                ProjectorCaps.SEQUENCE | ProjectorCaps.TRIGGER_INPUT |
                ProjectorCaps.ILLUMINATION_TIME | ProjectorCaps.POWER)

    @property
    def resolution(self) -> tuple[int, int]:
        p = self.bench.rig.projector
        return (p.width, p.height)

    @property
    def position(self) -> int:
        """Index into the running sequence's order (-1 before the first pulse)."""
        return self._pos

    def info(self) -> DeviceInfo:
        w, h = self.resolution
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name,
                          model=f"twin projector {w}x{h}")

    def _do_open(self) -> None:
        self.bench.connect("proj", self._on_pulse)
        self.bench.project(None)

    def _do_release(self) -> None:
        self.bench.disconnect("proj", self._on_pulse)

    def _do_show(self, image: np.ndarray, timeout_s: float) -> None:
        self.bench.project(image)
        self.shown += 1

    def _do_show_index(self, index: int, timeout_s: float) -> None:
        self.bench.project(self._preloaded[index], label=index)
        self.shown += 1

    def _do_blank(self, timeout_s: float) -> None:
        self.bench.project(None)

    def _do_start_sequence(self, order: list[int], trigger: str, repeat: bool) -> None:
        self._order = list(order)
        self._pos = -1
        self._repeat = repeat
        self.bench.project(None)
        if trigger == SequenceTrigger.INTERNAL:
            self._internal_run += 1
            self._internal = threading.Thread(target=self._clock, args=(self._internal_run,),
                                              name=f"{self.name}-clock", daemon=True)
            self._internal.start()

    def _do_stop_sequence(self) -> None:
        self._internal_run += 1
        t, self._internal = self._internal, None
        if t is not None and t is not threading.current_thread():
            t.join(timeout=2.0)
        self._order = []
        self._pos = -1

    def _advance(self) -> None:
        if not self._order:
            return
        nxt = self._pos + 1
        if nxt >= len(self._order):
            if not self._repeat:
                self._order = []
                self.bench.project(None)
                return
            nxt = 0
        self._pos = nxt
        idx = self._order[nxt]
        self.bench.project(self._preloaded[idx], label=idx)
        self.shown += 1

    def _on_pulse(self, index: int) -> None:
        if self._sequence_running and self._internal is None:
            self._advance()

    def _clock(self, run_id: int) -> None:
        period = (self._illum[1] if self._illum else 16667.0) * 1e-6
        while self._internal_run == run_id and self._order:
            self._advance()
            time.sleep(period)

    def _do_get_illumination(self) -> float | None:
        return None if self._illum is None else self._illum[0]

    def _do_set_illumination(self, illumination_us: float, period_us: float) -> None:
        self._illum = (illumination_us, period_us)
        self.bench.illumination_us = illumination_us

    def _do_get_power(self) -> float:
        return self._power

    def _do_set_power(self, fraction: float) -> None:
        self._power = fraction
        self.bench.projector_power = fraction


class TwinTrigger(TriggerController):
    driver = "twin"

    def __init__(self, bench: TwinBench, time_scale: float = 0.0, name: str | None = None):
        super().__init__(name or "twin-trigger")
        self.bench = bench
        if time_scale < 0:
            raise ValueError("time_scale must be >= 0 (0 = as fast as the camera renders)")
        self.time_scale = float(time_scale)
        self._state = TriggerState.IDLE
        self._sent = 0
        self._run_id = 0
        self._thread: threading.Thread | None = None
        self._slock = threading.Lock()
        self._wake = threading.Event()          # interrupts the wait for the next pulse

    def capabilities(self) -> TriggerCaps:
        return TriggerCaps.PULSE_TRAIN | TriggerCaps.ARM | TriggerCaps.STATUS | TriggerCaps.DELAY

    def info(self) -> DeviceInfo:
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name, model="twin trigger")

    def _do_open(self) -> None:
        pass

    def _do_release(self) -> None:
        pass

    def _do_configure(self, cfg: TriggerConfig) -> None:
        pass

    def _do_arm(self) -> None:
        self._halt()
        self._state = TriggerState.ARMED

    def _do_start(self) -> None:
        self._halt()
        with self._slock:
            self._run_id += 1
            self._sent = 0
            self._state = TriggerState.RUNNING
            self._thread = threading.Thread(target=self._train, args=(self._run_id, self._config),
                                            name=f"{self.name}-pulses", daemon=True)
            self._thread.start()

    def _halt(self) -> None:
        with self._slock:
            self._run_id += 1
            t, self._thread = self._thread, None
            self._wake.set()
        if t is not None and t is not threading.current_thread():
            t.join(timeout=10.0)
        self._wake.clear()

    def _do_stop(self) -> None:
        self._halt()
        self._state = TriggerState.IDLE

    def _do_status(self) -> TriggerStatus:
        return TriggerStatus(state=self._state, sent=self._sent, config=self._config)

    def _train(self, run_id: int, cfg: TriggerConfig) -> None:
        t0 = time.monotonic()
        period = cfg.period_us * 1e-6 * self.time_scale
        n = 0
        while self._run_id == run_id:
            if period > 0:
                dt = t0 + n * period - time.monotonic()
                if dt > 0:
                    self._wake.wait(dt)
                if self._run_id != run_id:
                    return
            self.bench.pulse("proj", n)
            self.bench.pulse("cam", n)
            n += 1
            self._sent = n
            if cfg.count and n >= cfg.count:
                if self._run_id == run_id:
                    self._state = TriggerState.DONE
                return


class _TwinAxis:
    """Mixin: a simulated axis moving at its velocity, writing its position to the bench."""

    driver = "twin"

    def _twin_init(self, bench: TwinBench, attr: str, limits, velocity: float,
                   time_scale: float, position: float):
        lo, hi = float(limits[0]), float(limits[1])
        if not lo < hi:
            raise ValueError(f"axis limits must satisfy lo < hi, got {limits}")
        self.bench = bench
        self._attr = attr
        self._lim = (lo, hi)
        self._vel = float(velocity)
        self.time_scale = float(time_scale)
        self._pos = float(position)
        self._goal = self._pos
        self._t0 = 0.0
        self._p0 = self._pos
        self._moving = False
        self._stall: float | None = None
        self._hang = False

    def stall(self, fraction: float | None = 0.5) -> None:
        """Following moves stop at ``fraction`` of the way (``None`` clears)."""
        self._stall = fraction

    def hang(self, on: bool = True) -> None:
        self._hang = on

    def capabilities(self) -> AxisCaps:
        return AxisCaps.HOME | AxisCaps.VELOCITY | AxisCaps.LIMITS | AxisCaps.STOP

    def info(self) -> DeviceInfo:
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name,
                          model=f"twin {self.role}", extra={"limits": list(self._lim)})

    def _update(self) -> None:
        if self._moving and not self._hang:
            dist = self._goal - self._p0
            if self.time_scale <= 0:
                travel = abs(dist)
            else:
                travel = self._vel * (time.monotonic() - self._t0) / self.time_scale
            if travel >= abs(dist):
                self._pos = self._goal
                self._moving = False
            else:
                self._pos = self._p0 + (travel if dist >= 0 else -travel)
        with self.bench.lock:
            if self._attr == "stage_z":
                self.bench.stage_z = self._pos
            else:
                self.bench.focus = self._pos

    def _do_open(self) -> None:
        self._update()

    def _do_release(self) -> None:
        pass

    def _do_limits(self):
        return self._lim

    def _do_position(self) -> float:
        self._update()
        return self._pos

    def _do_busy(self) -> bool:
        self._update()
        return self._moving

    def _do_move(self, position_mm: float) -> None:
        self._update()
        self._p0 = self._pos
        self._t0 = time.monotonic()
        self._goal = position_mm if self._stall is None else \
            self._pos + self._stall * (position_mm - self._pos)
        self._moving = True
        self._update()

    def _do_home(self) -> None:
        lo, hi = self._lim
        self._do_move(min(max(0.0, lo), hi))

    def _do_stop(self) -> None:
        self._update()
        self._moving = False

    def _do_get_velocity(self) -> float:
        return self._vel

    def _do_set_velocity(self, mm_per_s: float) -> None:
        self._vel = mm_per_s


class TwinStage(_TwinAxis, LinearStage):
    def __init__(self, bench: TwinBench, limits=(-10.0, 10.0), velocity: float = 5.0,
                 time_scale: float = 0.0, position: float = 0.0, name: str | None = None, **kw):
        LinearStage.__init__(self, name or "twin-stage", **kw)
        self._twin_init(bench, "stage_z", limits, velocity, time_scale, position)


class TwinFocus(_TwinAxis, FocusDrive):
    def __init__(self, bench: TwinBench, limits=(-1.0, 1.0), velocity: float = 1.0,
                 time_scale: float = 0.0, position: float = 0.0, name: str | None = None, **kw):
        FocusDrive.__init__(self, name or "twin-focus", **kw)
        self._twin_init(bench, "focus", limits, velocity, time_scale, position)
