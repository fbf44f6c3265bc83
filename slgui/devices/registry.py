"""Build the devices a rig profile names: driver registry, parameter checks, device sets.

``check_profile(profile)`` verifies every driver name and parameter without touching
hardware; ``build_devices(profile)`` constructs a :class:`DeviceSet` (not yet opened).
Drivers per role:

=========  ==========================================================================
camera     ``twin`` · ``gentl`` (harvesters)
projector  ``twin`` · ``hdmi`` (presenter window) · ``dlpc350`` (USB-HID) ·
           ``emulated-dlpc350`` (the DLPC350 driver on its byte-level fake, lit into the twin)
trigger    ``twin`` · ``serial`` (slgui trigger firmware) · ``emulated-serial`` (the driver
           on the firmware emulator, its pulses wired to the twin)
stage      ``twin`` · ``pi-gcs`` · ``emulated-gcs`` (the GCS driver on the pty emulator)
focus      ``twin`` · ``pi-gcs`` · ``emulated-gcs``
=========  ==========================================================================
"""
from __future__ import annotations

import inspect
import logging
from dataclasses import dataclass, field
from typing import Callable

from ..io.profiles import ROLES, RigProfile
from .camera import Camera
from .projector import Projector
from .stage import FocusDrive, LinearStage
from .trigger import TriggerController

__all__ = ["DeviceSet", "build_devices", "check_profile", "DRIVERS", "make_twin"]

log = logging.getLogger("slgui.devices.registry")


class _Ctx:
    """What factories share while one profile is being built."""

    def __init__(self, profile: RigProfile):
        self.profile = profile
        self._bench = None
        self.emulators: list = []
        self.gcs_emulator = None

    @property
    def bench(self):
        if self._bench is None:
            from .twin import TwinBench

            tw = self.profile.twin or {}
            twin, scene = make_twin(self.profile)
            self._bench = TwinBench(twin, scene=scene,
                                    exposure_ref_us=float(tw.get("exposure_ref_us", 4800.0)))
        return self._bench

    def gcs(self):
        if self.gcs_emulator is None:
            from .emulators.gcs_stage import GCSStageEmulator

            self.gcs_emulator = GCSStageEmulator(time_scale=0.01).start()
            self.emulators.append(self.gcs_emulator)
            emu, bench = self.gcs_emulator, self.bench

            def pos(axis):
                def f():
                    with emu._lock:
                        a = emu.axes[axis]
                        emu._update(a)
                        return a.pos
                return f

            bench.position_sources["stage_z"] = pos("1")
            bench.position_sources["focus"] = pos("2")
        return self.gcs_emulator


def make_twin(profile: RigProfile):
    """The digital twin and scene of a profile's ``[twin]`` table."""
    from ..sim import TwinRig, scenes

    tw = dict(profile.twin or {})
    kind = tw.get("kind", "macro")
    kw = {k: tuple(v) if isinstance(v, list) else v for k, v in tw.get("params", {}).items()}
    if "seed" in tw:
        kw.setdefault("seed", tw["seed"])
    if kind == "macro":
        if "camera" in tw:
            kw.setdefault("camera", tw["camera"])
        twin = TwinRig.macro(**kw)
    else:
        twin = TwinRig.micro(**kw)
    scene = None
    if tw.get("scene"):
        try:
            scene = scenes.make(tw["scene"], micro=(kind == "micro"), **tw.get("scene_params", {}))
        except (TypeError, ValueError) as e:
            raise ValueError(f"[twin].scene {tw['scene']!r}: {e}") from None
    return twin, scene


# -- factories (keyword parameters = the profile keys they accept) ------------------------------
def _twin_camera(ctx, num_buffers: int = 16, frame_period_s: float = 0.0,
                 exposure_us: float | None = None, name: str | None = None):
    from .twin import TwinCamera

    return TwinCamera(ctx.bench, num_buffers=num_buffers, frame_period_s=frame_period_s,
                      exposure_us=exposure_us, name=name)


def _gentl_camera(ctx, producers: list | None = None, serial: str | None = None,
                  device_id: str | None = None, index: int | None = None,
                  pixel_format: str | None = None, hardware_line: str = "Line0",
                  num_buffers: int = 8, frame_rate_hz: float | None = None, name: str | None = None):
    from .gentl_camera import GenTLCamera

    ctis = [str(ctx.profile.resolve(p)) for p in producers] if producers else None
    return GenTLCamera(ctis, serial=serial, device_id=device_id, index=index,
                       pixel_format=pixel_format, hardware_line=hardware_line,
                       num_buffers=num_buffers, frame_rate_hz=frame_rate_hz, name=name)


def _twin_projector(ctx, name: str | None = None):
    from .twin import TwinProjector

    return TwinProjector(ctx.bench, name=name)


def _hdmi_projector(ctx, resolution: list = (1024, 768), screen: int | str | None = None,
                    settle_s: float = 0.0, bit_depth: int = 8, name: str | None = None):
    from .presenter import PresenterProjector

    return PresenterProjector(tuple(resolution), screen=screen, settle_s=settle_s,
                              bit_depth=bit_depth, name=name)


def _load_flash(ctx, folder: str | None):
    import cv2

    if not folder:
        return []
    p = ctx.profile.resolve(folder)
    files = sorted(p.glob("*.png")) + sorted(p.glob("*.bmp"))
    if not files:
        raise ValueError(f"[projector].flash_images: no .png/.bmp images in {p}")
    out = []
    for f in files:
        im = cv2.imread(str(f), cv2.IMREAD_COLOR)
        if im is None:
            raise ValueError(f"[projector].flash_images: cannot read {f}")
        out.append(im[..., ::-1].copy())     # BGR -> RGB
    return out


def _dlpc350_projector(ctx, path: str | None = None, serial: str | None = None,
                       resolution: list = (912, 1140), flash_images: str | None = None,
                       bit_depth: int = 8, led: str = "white", timeout_s: float = 1.0,
                       name: str | None = None):
    from .dlpc350 import DLPC350Projector

    return DLPC350Projector(path=path, serial=serial, resolution=tuple(resolution),
                            flash_images=_load_flash(ctx, flash_images), bit_depth=bit_depth,
                            led=led, timeout_s=timeout_s, name=name)


def _emulated_dlpc350(ctx, flash_preset: str = "multifreq", preset_params: dict | None = None,
                      led: str = "white", timeout_s: float = 1.0, name: str | None = None):
    from ..core.patterns import make_preset, render_all
    from .dlpc350 import DLPC350Projector
    from .dlpc350.packing import pack_patterns
    from .emulators.dlpc350_fake import FakeDLPC350

    bench = ctx.bench
    w, h = bench.rig.projector.width, bench.rig.projector.height
    ps = make_preset(flash_preset, w, h, **(preset_params or {}))
    rgb, _ = pack_patterns(render_all(ps), 8)
    fake = FakeDLPC350(rgb)
    fake.add_listener(lambda img: bench.project(img))
    bench.connect("proj", lambda i: fake.trigger_in())
    pj = DLPC350Projector(fake, resolution=(w, h), flash_images=rgb, bit_depth=8, led=led,
                          timeout_s=timeout_s, name=name or "dlpc350-emulated")
    pj.fake = fake
    pj.flash_pattern_set = ps
    return pj


def _twin_trigger(ctx, time_scale: float = 0.0, name: str | None = None):
    from .twin import TwinTrigger

    return TwinTrigger(ctx.bench, time_scale=time_scale, name=name)


def _serial_trigger(ctx, port: str, baudrate: int = 115200, timeout_s: float = 1.0,
                    boot_wait_s: float = 2.0, name: str | None = None):
    from .serial_trigger import SerialTrigger

    return SerialTrigger(port, baudrate=baudrate, timeout_s=timeout_s, boot_wait_s=boot_wait_s,
                         name=name)


def _emulated_serial_trigger(ctx, time_scale: float = 0.05, timeout_s: float = 1.0,
                             name: str | None = None):
    from .emulators.trigger_firmware import TriggerFirmwareEmulator
    from .serial_trigger import SerialTrigger

    emu = TriggerFirmwareEmulator(time_scale=time_scale).start()
    ctx.emulators.append(emu)
    bench = ctx.bench
    emu.add_listener(lambda ch, i: bench.pulse(ch, i))
    t = SerialTrigger(emu.port, timeout_s=timeout_s, boot_wait_s=0.0, name=name)
    t.emulator = emu
    return t


def _axis_kw(tolerance_mm, move_timeout_s):
    return dict(tolerance_mm=tolerance_mm, move_timeout_s=move_timeout_s)


def _twin_stage(ctx, limits: list = (-10.0, 10.0), velocity: float = 5.0, time_scale: float = 0.0,
                position: float = 0.0, tolerance_mm: float = 1e-3, move_timeout_s: float = 30.0,
                name: str | None = None):
    from .twin import TwinStage

    return TwinStage(ctx.bench, limits=tuple(limits), velocity=velocity, time_scale=time_scale,
                     position=position, name=name, **_axis_kw(tolerance_mm, move_timeout_s))


def _twin_focus(ctx, limits: list = (-1.0, 1.0), velocity: float = 1.0, time_scale: float = 0.0,
                position: float = 0.0, tolerance_mm: float = 1e-4, move_timeout_s: float = 30.0,
                name: str | None = None):
    from .twin import TwinFocus

    return TwinFocus(ctx.bench, limits=tuple(limits), velocity=velocity, time_scale=time_scale,
                     position=position, name=name, **_axis_kw(tolerance_mm, move_timeout_s))


def _gcs_stage(ctx, port: str, axis: str = "1", baudrate: int = 115200, timeout_s: float = 1.0,
               home_on_open: bool = True, axis_index: int | None = 0, tolerance_mm: float = 1e-3,
               move_timeout_s: float = 30.0, name: str | None = None):
    from .gcs_stage import GCSStage

    return GCSStage(port, axis=axis, baudrate=baudrate, timeout_s=timeout_s,
                    home_on_open=home_on_open, axis_index=axis_index, name=name,
                    **_axis_kw(tolerance_mm, move_timeout_s))


def _gcs_focus(ctx, port: str, axis: str = "2", baudrate: int = 115200, timeout_s: float = 1.0,
               home_on_open: bool = True, axis_index: int | None = 1, tolerance_mm: float = 1e-4,
               move_timeout_s: float = 30.0, name: str | None = None):
    from .gcs_stage import GCSFocus

    return GCSFocus(port, axis=axis, baudrate=baudrate, timeout_s=timeout_s,
                    home_on_open=home_on_open, axis_index=axis_index, name=name,
                    **_axis_kw(tolerance_mm, move_timeout_s))


def _emulated_gcs_stage(ctx, tolerance_mm: float = 1e-3, move_timeout_s: float = 30.0,
                        name: str | None = None):
    return _gcs_stage(ctx, ctx.gcs().port, axis="1", axis_index=0, tolerance_mm=tolerance_mm,
                      move_timeout_s=move_timeout_s, name=name)


def _emulated_gcs_focus(ctx, tolerance_mm: float = 1e-4, move_timeout_s: float = 30.0,
                        name: str | None = None):
    return _gcs_focus(ctx, ctx.gcs().port, axis="2", axis_index=1, tolerance_mm=tolerance_mm,
                      move_timeout_s=move_timeout_s, name=name)


DRIVERS: dict[str, dict[str, Callable]] = {
    "camera": {"twin": _twin_camera, "gentl": _gentl_camera},
    "projector": {"twin": _twin_projector, "hdmi": _hdmi_projector, "dlpc350": _dlpc350_projector,
                  "emulated-dlpc350": _emulated_dlpc350},
    "trigger": {"twin": _twin_trigger, "serial": _serial_trigger,
                "emulated-serial": _emulated_serial_trigger},
    "stage": {"twin": _twin_stage, "pi-gcs": _gcs_stage, "emulated-gcs": _emulated_gcs_stage},
    "focus": {"twin": _twin_focus, "pi-gcs": _gcs_focus, "emulated-gcs": _emulated_gcs_focus},
}


def check_profile(profile: RigProfile) -> None:
    """Every driver exists and accepts exactly the parameters given (no hardware touched)."""
    where = str(profile.path) if profile.path else profile.name
    for role in ROLES:
        drv = profile.driver(role)
        if drv == "none":
            continue
        table = DRIVERS[role]
        if drv not in table:
            raise ValueError(f"{where}: [{role}] unknown driver {drv!r} "
                             f"(known: {', '.join(sorted(table))}, none)")
        sig = inspect.signature(table[drv])
        allowed = [p for p in sig.parameters if p != "ctx"]
        params = profile.params(role)
        for k in params:
            if k not in allowed:
                raise ValueError(f"{where}: [{role}] driver {drv!r} has no parameter {k!r} "
                                 f"(allowed: {', '.join(allowed)})")
        missing = [p.name for p in sig.parameters.values()
                   if p.name != "ctx" and p.default is inspect.Parameter.empty and p.name not in params]
        if missing:
            raise ValueError(f"{where}: [{role}] driver {drv!r} needs {', '.join(missing)}")


@dataclass
class DeviceSet:
    """The devices of one rig (open them with ``open()`` or a ``with`` block)."""

    profile: RigProfile
    camera: Camera
    projector: Projector
    trigger: TriggerController | None = None
    stage: LinearStage | None = None
    focus: FocusDrive | None = None
    bench: object | None = None           # TwinBench when the twin is involved
    rig: object | None = None             # calibration (slgui.core.rig.Rig)
    emulators: list = field(default_factory=list)

    def devices(self) -> list:
        return [d for d in (self.camera, self.projector, self.trigger, self.stage, self.focus)
                if d is not None]

    def open(self) -> "DeviceSet":
        opened = []
        try:
            for d in self.devices():
                d.open()
                opened.append(d)
        except BaseException:
            for d in reversed(opened):
                try:
                    d.close()
                except Exception as e:  # keep closing the rest
                    log.warning("closing %s after a failed open: %s", d, e)
            self._stop_emulators()
            raise
        return self

    def close(self) -> None:
        errors = []
        for d in reversed(self.devices()):
            try:
                d.close()
            except Exception as e:
                errors.append(f"{d.role}: {e}")
        self._stop_emulators()
        if errors:
            log.warning("errors while closing devices: %s", "; ".join(errors))

    def _stop_emulators(self) -> None:
        for emu in reversed(self.emulators):
            try:
                emu.stop()
            except Exception:
                pass
        self.emulators.clear()

    def __enter__(self):
        return self.open()

    def __exit__(self, *exc):
        self.close()
        return False


def build_devices(profile: RigProfile, bench=None) -> DeviceSet:
    """Construct (not open) the profile's devices. ``bench`` reuses an existing TwinBench."""
    check_profile(profile)
    ctx = _Ctx(profile)
    if bench is not None:
        ctx._bench = bench
    made = {}
    try:
        for role in ROLES:
            drv = profile.driver(role)
            if drv != "none":
                made[role] = DRIVERS[role][drv](ctx, **profile.params(role))
    except BaseException:
        for emu in ctx.emulators:
            emu.stop()
        raise
    rig_spec = profile.calibration.get("rig", "twin" if profile.uses_twin else None)
    if rig_spec == "twin":
        rig = ctx.bench.rig
    else:
        from ..io.rigfile import load_rig

        rig = load_rig(profile.resolve(rig_spec))
    return DeviceSet(profile=profile, camera=made["camera"], projector=made["projector"],
                     trigger=made.get("trigger"), stage=made.get("stage"), focus=made.get("focus"),
                     bench=ctx._bench, rig=rig, emulators=ctx.emulators)
