"""Camera-projector synchronisation planner (thesis 5.2.3, Table 16, 6.1 Table 19).

One trigger pulse starts a camera exposure and a projector illumination at the same time
(the projector optionally ``trigger_delay_us`` later). A plan is valid when

* the pulse is shorter than the period,
* the projector's illumination window ``[delay, delay + illumination]`` lies inside the
  camera exposure window ``[0, exposure]`` (the camera sees the whole pattern and nothing
  of the next one),
* the camera can take the next trigger: ``exposure + readout <= period`` for a sensor that
  cannot read out while exposing (the thesis' Prosilica GE680: 4800 µs exposure + 5000 µs
  readout = 9800 µs period), ``max(exposure, readout) <= period`` with overlapped readout,
* the projector can take the next trigger: ``illumination + projector_gap <= period`` (a
  DLPC350 needs the exposure equal to the period or 230 µs shorter).

Thesis figures: micro rig 1400 µs illumination, 6250 µs exposure, 10 µs pulses every
6250 µs = 160 Hz; macro rig 4800 µs exposure and illumination, 10 µs pulses every
9800 µs = 102 Hz. (The thesis also quotes "4800 µs periods ... 205 Hz" in 3.2.1; a
4800 µs period is 208.3 Hz — and could not fit the 5000 µs readout.)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["SyncPlan", "plan_sync", "fastest_plan", "THESIS_MICRO", "THESIS_MACRO"]


@dataclass(frozen=True)
class SyncPlan:
    exposure_us: float
    illumination_us: float
    pulse_width_us: float
    period_us: float
    trigger_delay_us: float = 0.0
    readout_us: float = 0.0
    overlapped_readout: bool = True
    projector_gap_us: float = 0.0
    violations: tuple[str, ...] = field(default=())
    notes: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def frame_rate_hz(self) -> float:
        """System frame rate: one frame per trigger period."""
        return 1e6 / self.period_us

    @property
    def pulse_duty(self) -> float:
        return self.pulse_width_us / self.period_us

    @property
    def camera_duty(self) -> float:
        """Fraction of each period the camera integrates."""
        return self.exposure_us / self.period_us

    @property
    def projector_duty(self) -> float:
        """Fraction of each period the projector illuminates."""
        return self.illumination_us / self.period_us

    @property
    def light_efficiency(self) -> float:
        """Fraction of the exposure window that is lit (ambient light rejection)."""
        return self.illumination_us / self.exposure_us

    @property
    def idle_us(self) -> float:
        """Slack left in each period after the camera's exposure (+ readout if serial)."""
        busy = (max(self.exposure_us, self.readout_us) if self.overlapped_readout
                else self.exposure_us + self.readout_us)
        return self.period_us - busy

    def check(self) -> "SyncPlan":
        """Raise ``ValueError`` listing every violated constraint."""
        if self.violations:
            raise ValueError("synchronisation plan invalid: " + "; ".join(self.violations))
        return self

    def to_dict(self) -> dict:
        return {"exposure_us": self.exposure_us, "illumination_us": self.illumination_us,
                "pulse_width_us": self.pulse_width_us, "period_us": self.period_us,
                "trigger_delay_us": self.trigger_delay_us, "readout_us": self.readout_us,
                "overlapped_readout": self.overlapped_readout,
                "projector_gap_us": self.projector_gap_us,
                "frame_rate_hz": self.frame_rate_hz, "camera_duty": self.camera_duty,
                "projector_duty": self.projector_duty, "pulse_duty": self.pulse_duty,
                "ok": self.ok, "violations": list(self.violations), "notes": list(self.notes)}

    def summary(self) -> str:
        lines = [f"frame rate     {self.frame_rate_hz:.2f} Hz (period {self.period_us:g} us)",
                 f"pulse          {self.pulse_width_us:g} us (duty {100 * self.pulse_duty:.2f} %)",
                 f"camera         exposure {self.exposure_us:g} us (duty {100 * self.camera_duty:.1f} %)"
                 f", readout {self.readout_us:g} us{' overlapped' if self.overlapped_readout else ''}",
                 f"projector      illumination {self.illumination_us:g} us "
                 f"(duty {100 * self.projector_duty:.1f} %), delay {self.trigger_delay_us:g} us",
                 f"slack          {self.idle_us:g} us per period"]
        lines += [f"VIOLATION      {v}" for v in self.violations]
        lines += [f"note           {n}" for n in self.notes]
        return "\n".join(lines)


def _positive(name: str, v) -> float:
    x = float(v)
    if not (x > 0 and math.isfinite(x)):
        raise ValueError(f"{name} must be a positive number of microseconds, got {v!r}")
    return x


def _nonneg(name: str, v) -> float:
    x = float(v)
    if not (x >= 0 and math.isfinite(x)):
        raise ValueError(f"{name} must be >= 0 microseconds, got {v!r}")
    return x


def plan_sync(exposure_us, illumination_us, pulse_width_us, period_us, *,
              trigger_delay_us=0.0, readout_us=0.0, overlapped_readout=True,
              projector_gap_us=0.0, camera_min_period_us=None,
              projector_min_period_us=None) -> SyncPlan:
    """Check a camera/projector/trigger timing; see the module doc for the constraints."""
    e = _positive("exposure_us", exposure_us)
    il = _positive("illumination_us", illumination_us)
    w = _positive("pulse_width_us", pulse_width_us)
    p = _positive("period_us", period_us)
    d = _nonneg("trigger_delay_us", trigger_delay_us)
    r = _nonneg("readout_us", readout_us)
    g = _nonneg("projector_gap_us", projector_gap_us)
    v: list[str] = []
    notes: list[str] = []
    if w >= p:
        v.append(f"pulse width {w:g} us is not shorter than the period {p:g} us")
    if d + il > e:
        v.append(f"projector illumination [{d:g}, {d + il:g}] us extends beyond the camera "
                 f"exposure [0, {e:g}] us")
    cam_busy = max(e, r) if overlapped_readout else e + r
    if cam_busy > p:
        how = "max(exposure, readout)" if overlapped_readout else "exposure + readout"
        v.append(f"camera cannot follow: {how} = {cam_busy:g} us exceeds the period {p:g} us")
    if il + g > p:
        v.append(f"projector cannot follow: illumination {il:g} us + gap {g:g} us exceeds "
                 f"the period {p:g} us")
    if camera_min_period_us is not None and p < float(camera_min_period_us):
        v.append(f"period {p:g} us below the camera's minimum {float(camera_min_period_us):g} us")
    if projector_min_period_us is not None and p < float(projector_min_period_us):
        v.append(f"period {p:g} us below the projector's minimum "
                 f"{float(projector_min_period_us):g} us")
    if il < e:
        notes.append(f"camera integrates {e - il:g} us of unlit time per frame "
                     f"(ambient light; thesis 6.1 accepts this to limit specular effects)")
    return SyncPlan(e, il, w, p, d, r, bool(overlapped_readout), g, tuple(v), tuple(notes))


def fastest_plan(exposure_us, illumination_us=None, pulse_width_us=10.0, *, trigger_delay_us=0.0,
                 readout_us=0.0, overlapped_readout=True, projector_gap_us=0.0,
                 camera_min_period_us=None, projector_min_period_us=None,
                 granularity_us=1.0) -> SyncPlan:
    """The shortest period satisfying every constraint (rounded up to ``granularity_us``)."""
    e = _positive("exposure_us", exposure_us)
    il = e if illumination_us is None else _positive("illumination_us", illumination_us)
    w = _positive("pulse_width_us", pulse_width_us)
    r = _nonneg("readout_us", readout_us)
    g = _nonneg("projector_gap_us", projector_gap_us)
    need = [w + granularity_us, max(e, r) if overlapped_readout else e + r, il + g]
    if camera_min_period_us is not None:
        need.append(float(camera_min_period_us))
    if projector_min_period_us is not None:
        need.append(float(projector_min_period_us))
    q = _positive("granularity_us", granularity_us)
    p = math.ceil(max(need) / q - 1e-9) * q
    return plan_sync(e, il, w, p, trigger_delay_us=trigger_delay_us, readout_us=r,
                     overlapped_readout=overlapped_readout, projector_gap_us=g,
                     camera_min_period_us=camera_min_period_us,
                     projector_min_period_us=projector_min_period_us)


#: thesis 6.1, Table 19 (Adimec Quartz Q-4A180 + DLP Light Commander, chipKIT Max32)
THESIS_MICRO = dict(exposure_us=6250, illumination_us=1400, pulse_width_us=10, period_us=6250)
#: thesis 3.1 (Prosilica GE680 + DLP LightCrafter): 5000 µs readout after each exposure
THESIS_MACRO = dict(exposure_us=4800, illumination_us=4800, pulse_width_us=10, period_us=9800,
                    readout_us=5000, overlapped_readout=False)
