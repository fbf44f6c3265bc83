"""Frame acquisition against the devices: hardware-timed, software-stepped or free-run.

``hardware``  the projector runs a preloaded sequence, one pattern per trigger pulse; the
              camera is in hardware-trigger mode; the trigger controller sends
              ``len(patterns) * averages`` pulses at the planned period (thesis 5.2.3).
``software``  per pattern: ``projector.show`` (returns once presented), then per frame a
              camera software trigger — or a single hardware pulse when the camera only
              has a trigger line and a trigger controller is fitted.
``freerun``   per pattern: show, drop stale and ``settle_frames`` frames, take the next.

``auto`` picks the first mode the capabilities allow, in that order. A mode that cannot
work names the missing capability (``ValueError``). Frames are checked for drops
(consecutive ids) and shape; every raw frame is pushed to the engine's ring buffer and
latest-frame slot and emitted as :class:`~.events.FrameAcquired`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..devices.camera import TriggerMode
from ..devices.capabilities import CameraCaps, ProjectorCaps
from ..devices.errors import DeviceError, DeviceTimeout
from ..devices.projector import SequenceTrigger
from ..devices.sync import SyncPlan, plan_sync
from .context import Canceled
from .events import FrameAcquired
from .noise import average_frames, read_noise_map

__all__ = ["Acquirer", "AcqSettings", "Capture", "choose_mode", "MODES"]

MODES = ("hardware", "software", "freerun")


@dataclass(frozen=True)
class AcqSettings:
    mode: str = "auto"
    frame_timeout_s: float = 2.0
    present_timeout_s: float = 2.0
    settle_frames: int = 1
    sync: dict = field(default_factory=dict)

    @classmethod
    def from_profile(cls, profile) -> "AcqSettings":
        a = profile.acquisition
        return cls(mode=a.get("mode", "auto"), frame_timeout_s=a.get("frame_timeout_s", 2.0),
                   present_timeout_s=a.get("present_timeout_s", 2.0),
                   settle_frames=a.get("settle_frames", 1), sync=dict(profile.sync))


@dataclass
class Capture:
    """Frames of one pattern list at one exposure."""

    exposure_us: float
    frames: dict                      # name -> raw frame (averages == 1) or float32 mean
    raw_max: np.ndarray               # per-pixel max over every raw frame (saturation test)
    noise_map: np.ndarray | None      # thesis read-noise map (max over patterns), averages >= 2
    n_frames: int
    duration_s: float
    mode: str
    plan: SyncPlan | None


def _need(devs) -> dict:
    cam, pj, trig = devs.camera.capabilities(), devs.projector.capabilities(), devs.trigger
    return {
        "hardware": [m for ok, m in (
            (trig is not None, "a trigger controller"),
            (CameraCaps.HARDWARE_TRIGGER in cam, "a camera hardware trigger"),
            (ProjectorCaps.SEQUENCE in pj and ProjectorCaps.TRIGGER_INPUT in pj
             and ProjectorCaps.PRELOAD in pj, "a projector sequencer with trigger input"),
        ) if not ok],
        "software": [m for ok, m in (
            (ProjectorCaps.SHOW_IMAGE in pj, "a projector that shows images on request"),
            (CameraCaps.SOFTWARE_TRIGGER in cam or
             (CameraCaps.HARDWARE_TRIGGER in cam and trig is not None),
             "a camera software trigger (or hardware trigger + trigger controller)"),
        ) if not ok],
        "freerun": [m for ok, m in (
            (ProjectorCaps.SHOW_IMAGE in pj, "a projector that shows images on request"),
            (CameraCaps.FREE_RUN in cam, "a free-running camera"),
        ) if not ok],
    }


def choose_mode(devs, requested: str = "auto") -> str:
    """The acquisition mode for ``requested`` given the devices' capabilities."""
    need = _need(devs)
    if requested == "auto":
        for m in MODES:
            if not need[m]:
                return m
        raise ValueError("no acquisition mode possible: " +
                         "; ".join(f"{m} needs {', '.join(need[m])}" for m in MODES))
    if requested not in MODES:
        raise ValueError(f"unknown acquisition mode {requested!r} (auto, {', '.join(MODES)})")
    if need[requested]:
        raise ValueError(f"{requested} acquisition needs {', '.join(need[requested])}")
    return requested


class Acquirer:
    def __init__(self, engine, devs, ctx, settings: AcqSettings):
        self.engine = engine
        self.devs = devs
        self.ctx = ctx
        self.s = settings
        self._preloaded_key = None
        self._last_seq = None
        self._frame_index = 0

    # -- timing ------------------------------------------------------------------------
    def plan(self, exposure_us: float) -> SyncPlan:
        """Sync plan at ``exposure_us``: the profile's timing, period stretched if needed."""
        s = self.s.sync
        e = float(exposure_us)
        # illumination follows the exposure at the profile's duty ratio (thesis 6.1: 1400 us
        # of light in a 6250 us exposure), so HDR exposures change the light dose too
        ratio = 1.0
        if "illumination_us" in s and s.get("exposure_us"):
            ratio = min(1.0, float(s["illumination_us"]) / float(s["exposure_us"]))
        illum = e * ratio
        delay = float(s.get("trigger_delay_us", 0.0))
        readout = float(s.get("readout_us", 0.0))
        overlapped = bool(s.get("overlapped_readout", True))
        gap = float(s.get("projector_gap_us", 0.0))
        width = float(s.get("pulse_width_us", 10.0))
        need = max(max(e, readout) if overlapped else e + readout, illum + gap + delay, width + 1)
        period = max(float(s.get("period_us", 0.0)), float(np.ceil(need)))
        return plan_sync(e, illum, width, period, trigger_delay_us=delay, readout_us=readout,
                         overlapped_readout=overlapped, projector_gap_us=gap)

    def default_exposure(self) -> float:
        e = self.s.sync.get("exposure_us")
        if e:
            return float(e)
        return float(self.devs.camera.exposure_us)

    def apply_exposure(self, exposure_us: float) -> SyncPlan:
        """Set camera exposure and projector illumination/period for ``exposure_us``."""
        cam, pj = self.devs.camera, self.devs.projector
        plan = self.plan(exposure_us).check()
        if CameraCaps.EXPOSURE in cam.capabilities():
            cam.set_exposure(plan.exposure_us)
        if ProjectorCaps.ILLUMINATION_TIME in pj.capabilities():
            il, p = plan.illumination_us, plan.period_us
            if not (il == p or p - il >= plan.projector_gap_us):
                p = il
            pj.set_illumination(il, p)
        return plan

    # -- frames ------------------------------------------------------------------------------
    def _accept(self, frame, name: str) -> None:
        """Check for drops and shape, then buffer and emit the raw frame."""
        seq = frame.meta.get("device_frame_id", frame.frame_id) if frame.meta else frame.frame_id
        if self._last_seq is not None and isinstance(seq, int) and seq > self._last_seq + 1:
            raise DeviceError(f"camera dropped {seq - self._last_seq - 1} frame(s) before "
                              f"{name!r} (buffer overrun: lower the frame rate or add buffers)")
        self._last_seq = seq if isinstance(seq, int) else None
        if frame.image.shape != tuple(self.devs.camera.sensor_shape):
            raise DeviceError(f"camera delivered a {frame.image.shape} frame, expected "
                              f"{tuple(self.devs.camera.sensor_shape)}")
        self.engine._on_frame(frame)
        self.ctx.emit(FrameAcquired(run_id=self.ctx.run_id, index=self._frame_index, name=name,
                                    frame=frame))
        self._frame_index += 1
        if self.ctx.canceled:
            self.ctx.frames_after_cancel += 1
        self.ctx.progress(1, name)

    def _camera_mode(self, mode: TriggerMode) -> None:
        cam = self.devs.camera
        if cam.trigger_mode is not mode or not cam.is_acquiring:
            cam.stop()
            if cam.trigger_mode is not mode:
                cam.set_trigger_mode(mode)
            cam.start()
        self._last_seq = None

    def capture(self, images: Sequence[np.ndarray], names: Sequence[str], averages: int,
                exposure_us: float, mode: str, key=None) -> Capture:
        """Acquire ``averages`` frames of every image; returns per-name frames (module doc)."""
        if len(images) != len(names) or not images:
            raise ValueError("capture needs one name per image")
        t0 = time.monotonic()
        if self.devs.bench is not None:
            self.devs.bench.view()      # twin: build the geometry now, not in the first frame
        plan = self.apply_exposure(exposure_us)
        raws: dict[str, list[np.ndarray]] = {n: [] for n in names}
        if mode == "hardware":
            self._hardware(images, names, averages, plan, raws, key)
        elif mode == "software":
            self._software(images, names, averages, raws)
        elif mode == "freerun":
            self._freerun(images, names, averages, raws)
        else:
            raise ValueError(f"unknown acquisition mode {mode!r}")
        frames, noise, raw_max = {}, None, None
        for n in names:
            fs = raws[n]
            m = np.max(np.stack(fs), axis=0) if len(fs) > 1 else fs[0]
            raw_max = m.copy() if raw_max is None else np.maximum(raw_max, m)
            frames[n] = fs[0] if averages == 1 else average_frames(fs)
            if averages >= 2:
                nm = read_noise_map(fs)
                noise = nm if noise is None else np.maximum(noise, nm)
        return Capture(exposure_us=plan.exposure_us, frames=frames, raw_max=raw_max,
                       noise_map=noise, n_frames=len(names) * averages,
                       duration_s=time.monotonic() - t0, mode=mode, plan=plan)

    def _grab(self):
        """Next frame within ``frame_timeout_s``, waiting in 5 ms slices so a cancel lands
        even while the camera waits for its trigger (the frame in flight is abandoned)."""
        cam = self.devs.camera
        t = self.s.frame_timeout_s
        deadline = time.monotonic() + t
        while True:
            left = deadline - time.monotonic()
            try:
                return cam.grab(max(min(left, 0.005), 0.001))
            except DeviceTimeout:
                if self.ctx.canceled:
                    raise Canceled() from None
                if time.monotonic() >= deadline:
                    raise DeviceTimeout(f"camera {cam.name!r}: no frame within {t:g} s "
                                        f"({cam.trigger_mode.value} trigger)") from None

    def _hardware(self, images, names, averages, plan: SyncPlan, raws, key) -> None:
        cam, pj, trig = self.devs.camera, self.devs.projector, self.devs.trigger
        pkey = key if key is not None else tuple(id(im) for im in images)
        if self._preloaded_key != pkey or pj.preloaded_count != len(images):
            pj.preload(list(images))
            self._preloaded_key = pkey
        order = [i for i in range(len(images)) for _ in range(averages)]
        width, period = int(round(plan.pulse_width_us)), int(round(plan.period_us))
        k = 0

        def halt():
            trig.stop()
            pj.stop_sequence()

        while k < len(order):
            rest = order[k:]
            self._camera_mode(TriggerMode.HARDWARE)
            cam.flush()
            self._last_seq = None
            pj.start_sequence(rest, SequenceTrigger.EXTERNAL, repeat=False)
            trig.configure(width_us=width, period_us=period, count=len(rest))
            trig.start()
            try:
                resumed = False
                while k < len(order):
                    if self.ctx.checkpoint(on_pause=halt):
                        resumed = True
                        break
                    f = self._grab()
                    n = names[order[k]]
                    raws[n].append(f.image)
                    self._accept(f, n)
                    k += 1
                if not resumed:
                    trig.wait_done(max(1.0, 2 * period * 1e-6 * len(rest)))
            finally:
                trig.stop()
                pj.stop_sequence()

    def _software(self, images, names, averages, raws) -> None:
        cam, pj, trig = self.devs.camera, self.devs.projector, self.devs.trigger
        sw = CameraCaps.SOFTWARE_TRIGGER in cam.capabilities()
        self._camera_mode(TriggerMode.SOFTWARE if sw else TriggerMode.HARDWARE)
        if not sw:
            plan = self.plan(self.default_exposure())
            trig.configure(width_us=int(plan.pulse_width_us), period_us=int(plan.period_us), count=1)
        for img, n in zip(images, names):
            self.ctx.checkpoint()
            pj.show(img, timeout_s=self.s.present_timeout_s)
            cam.flush()
            self._last_seq = None
            for _ in range(averages):
                self.ctx.checkpoint()
                if sw:
                    cam.trigger()
                else:
                    trig.start()
                f = self._grab()
                raws[n].append(f.image)
                self._accept(f, n)

    def _freerun(self, images, names, averages, raws) -> None:
        cam, pj = self.devs.camera, self.devs.projector
        self._camera_mode(TriggerMode.FREE_RUN)
        for img, n in zip(images, names):
            self.ctx.checkpoint()
            pj.show(img, timeout_s=self.s.present_timeout_s)
            cam.flush()
            for _ in range(self.s.settle_frames):     # frames that may predate the pattern
                self._grab()
            self._last_seq = None
            for _ in range(averages):
                self.ctx.checkpoint()
                f = self._grab()
                raws[n].append(f.image)
                self._accept(f, n)
