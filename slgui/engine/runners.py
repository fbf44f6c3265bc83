"""Execution of each sequence type (called on the engine's worker thread).

Each runner takes ``(engine, ctx, acquirer, sequence)`` and returns the sequence's result
object (:mod:`.results`), emitting events as it goes. Device requirements are checked
before the run starts (:func:`check_requirements`) so a missing stage is a ``ValueError``
from ``Engine.run`` and not a failure half-way.
"""
from __future__ import annotations

import time

import numpy as np

from ..core.patterns import FrameSpec, PatternSet, render_linear
from ..devices.capabilities import CameraCaps
from .acquire import choose_mode
from .events import Decoded, PointCloudReady, ScanFramesReady, SequenceData
from .noise import DarkTable, FlatField, fuse_hdr, noisy_pixels
from .results import (CalibrationPoses, FocusStackResult, IntensityCurve, ScanOutput,
                      StabilityResult, SweepResult, VibrationResult)
from .sequences import (CalibrationCapture, DarkFrames, FlatFieldCapture, FocusStack,
                        IntensitySweep, ScanSequence, StabilitySeries, StageSweep,
                        VibrationTrials)

__all__ = ["RUNNERS", "check_requirements", "run_scan", "line_centre"]


def _check_patterns(ps: PatternSet, devs) -> None:
    w, h = devs.projector.resolution
    if (ps.width, ps.height) != (w, h):
        raise ValueError(f"pattern set is {ps.width}x{ps.height} but the projector is {w}x{h}")
    if ps.bit_depth > devs.projector.bit_depth:
        raise ValueError(f"pattern set is {ps.bit_depth}-bit, the projector shows "
                         f"{devs.projector.bit_depth}-bit")


def check_requirements(seq, devs, engine) -> None:
    """Raise ``ValueError`` if the rig cannot run ``seq`` (missing device, wrong size...)."""
    scans = [seq] if isinstance(seq, ScanSequence) else \
        [seq.scan] if isinstance(seq, (StageSweep, StabilitySeries)) else []
    for s in scans:
        _check_patterns(s.patterns, devs)
        choose_mode(devs, s.sync if s.sync != "auto" else engine._settings.mode)
        if s.reconstruct and devs.rig is None:
            raise ValueError("no calibration loaded: cannot reconstruct (set reconstruct=False)")
    if isinstance(seq, (FocusStack, CalibrationCapture)) and seq.patterns is not None:
        _check_patterns(seq.patterns, devs)
    if isinstance(seq, StageSweep) or (isinstance(seq, CalibrationCapture) and seq.stage_positions):
        if devs.stage is None:
            raise ValueError(f"{seq.kind} needs a stage, and this rig has none")
        lo, hi = devs.stage.limits
        zs = seq.positions if isinstance(seq, StageSweep) else seq.stage_positions
        bad = [z for z in zs if not lo <= z <= hi]
        if bad:
            raise ValueError(f"stage positions outside the stage limits {lo:g}..{hi:g} mm: {bad[:3]}")
    if isinstance(seq, FocusStack):
        if devs.focus is None:
            raise ValueError("a focus stack needs a focus drive, and this rig has none")
        lo, hi = devs.focus.limits
        bad = [p for p in seq.positions if not lo <= p <= hi]
        if bad:
            raise ValueError(f"focus positions outside the drive limits {lo:g}..{hi:g} mm: {bad[:3]}")
    if isinstance(seq, FlatFieldCapture) and CameraCaps.EXPOSURE not in devs.camera.capabilities() \
            and seq.exposure_us is not None:
        raise ValueError("this camera has no settable exposure")


def _mode(engine, requested: str = "auto") -> str:
    return choose_mode(engine.devices, requested if requested != "auto" else engine._settings.mode)


def _uniform(engine, level: int) -> np.ndarray:
    w, h = engine.devices.projector.resolution
    dt = np.uint8 if engine.devices.projector.bit_depth <= 8 else np.uint16
    return np.full((h, w), int(level), dt)


def _exposure(acq, e):
    return acq.default_exposure() if e is None else float(e)


# -- scan ------------------------------------------------------------------------------------
def run_scan(engine, ctx, acq, seq: ScanSequence, scan_index: int = 0, keep_frames: bool = True,
             info: dict | None = None) -> ScanOutput:
    from ..core.decode import DecodeOptions
    from ..core.pipeline import ReconstructOptions, reconstruct

    seq = seq.resolved(engine._settings_averages)
    ps = seq.patterns
    devs = engine.devices
    images = engine._rendered(ps)
    names = list(ps.names)
    mode = _mode(engine, seq.sync)
    t0 = time.monotonic()
    caps = []
    for e in seq.exposures:
        c = acq.capture(images, names, seq.averages, _exposure(acq, e), mode, key=("ps", id(ps)))
        want_dark = seq.dark_correction and engine.noise.dark is not None and engine.noise.dark.frames
        want_flat = seq.flat_field and engine.noise.flat is not None
        if want_dark or want_flat:
            c.frames = {n: engine.noise.correct(f, c.exposure_us, dark=bool(want_dark),
                                                flat=bool(want_flat)) for n, f in c.frames.items()}
        caps.append(c)
    max_level = float(devs.camera.max_level)
    hdr_choice = None
    if len(caps) > 1:
        frames, hdr_choice = fuse_hdr([(c.exposure_us, c.frames, c.raw_max) for c in caps],
                                      saturation_dn=0.98 * max_level)
    else:
        frames = caps[0].frames
    noise_map = None
    for c in caps:
        if c.noise_map is not None:
            noise_map = c.noise_map if noise_map is None else np.maximum(noise_map, c.noise_map)
    noise_mask = noisy_pixels(noise_map) if (seq.read_noise_mask and noise_map is not None) else None
    n_frames = sum(c.n_frames for c in caps)
    acq_time = sum(c.duration_s for c in caps)
    exposures = tuple(c.exposure_us for c in caps)
    meta = dict(info or {})
    meta.update(plan=caps[0].plan.to_dict() if caps[0].plan else None)
    if devs.bench is not None:
        meta.setdefault("stage_z", devs.bench.stage_z)
    ctx.emit(ScanFramesReady(run_id=ctx.run_id, scan_index=scan_index, frames=frames,
                             info={"exposures_us": exposures, "averages": seq.averages, "mode": mode}))
    result = None
    if seq.reconstruct:
        ctx.checkpoint()
        integer = all(np.issubdtype(f.dtype, np.integer) for f in frames.values())
        if integer and devs.camera.bit_depth in (8, 16):
            opts = ReconstructOptions()
        else:
            ratio = max(exposures) / min(exposures)
            opts = ReconstructOptions(decode=DecodeOptions(
                sensor_bits=devs.camera.bit_depth, saturation_level=0.98 * max_level * ratio))
        result = reconstruct(devs.rig, ps, frames, opts)
        if noise_mask is not None:
            result.valid &= ~noise_mask
            result.points[noise_mask] = np.nan
        ctx.emit(Decoded(run_id=ctx.run_id, scan_index=scan_index, corr=result.corr))
        ctx.emit(PointCloudReady(run_id=ctx.run_id, scan_index=scan_index, result=result,
                                 info={"valid": result.count}))
    return ScanOutput(frames=frames if keep_frames else {}, exposures_us=exposures,
                      averages=seq.averages, mode=mode, result=result, noise_map=noise_map,
                      noise_mask=noise_mask, hdr_choice=hdr_choice,
                      duration_s=time.monotonic() - t0,
                      frame_rate_hz=n_frames / acq_time if acq_time > 0 else 0.0, info=meta)


def _run_scan_seq(engine, ctx, acq, seq: ScanSequence):
    return run_scan(engine, ctx, acq, seq)


# -- intensity sweep (thesis 3.2.3) -------------------------------------------------------------
def _roi(shape, side: int):
    h, w = shape
    s = min(side, h, w)
    return ((w - s) // 2, (h - s) // 2, s, s)


def _run_intensity(engine, ctx, acq, seq: IntensitySweep) -> IntensityCurve:
    mode = _mode(engine)
    e = _exposure(acq, seq.exposure_us)
    x, y, w, h = _roi(engine.devices.camera.sensor_shape, seq.roi)
    means = np.zeros((seq.repeats, len(seq.levels)))
    stds = np.zeros_like(means)
    times = np.zeros(seq.repeats)
    for r in range(seq.repeats):
        if r:
            ctx.sleep(ctx.t0 + r * seq.interval_s - time.monotonic())
        times[r] = time.monotonic() - ctx.t0
        for j, lv in enumerate(seq.levels):
            c = acq.capture([_uniform(engine, lv)], [f"level_{lv}"], seq.averages, e, mode,
                            key=("level", lv))
            patch = np.asarray(c.frames[f"level_{lv}"], np.float64)[y:y + h, x:x + w]
            means[r, j], stds[r, j] = patch.mean(), patch.std()
            ctx.emit(SequenceData(run_id=ctx.run_id, kind="intensity", index=j,
                                  data={"repeat": r, "level": lv, "mean": means[r, j],
                                        "std": stds[r, j]}))
    return IntensityCurve(np.asarray(seq.levels), means, stds, times, (x, y, w, h))


# -- vibration line trials (thesis 5.3.3) -------------------------------------------------------
def line_centre(img: np.ndarray, vertical: bool) -> float:
    """Sub-pixel centre of a bright one-pixel line: per-row (per-column) centroids, median."""
    a = np.asarray(img, np.float64)
    if not vertical:
        a = a.T
    bg = np.median(a, axis=1, keepdims=True)
    s = np.clip(a - bg, 0, None)
    peak = s.max(axis=1)
    rows = np.nonzero(peak > max(3.0, 0.25 * peak.max()))[0]
    if rows.size == 0:
        raise ValueError("line not visible in the camera image (check exposure and aim)")
    cols = np.arange(a.shape[1])
    cs = []
    for r in rows:
        k = int(np.argmax(s[r]))
        lo, hi = max(k - 4, 0), min(k + 5, a.shape[1])
        wts = s[r, lo:hi]
        if wts.sum() > 0:
            cs.append(float((cols[lo:hi] * wts).sum() / wts.sum()))
    return float(np.median(cs))


def _line_image(engine, vertical: bool, pos: int) -> np.ndarray:
    w, h = engine.devices.projector.resolution
    f = FrameSpec(name="vline" if vertical else "hline", kind="line",
                  angle_deg=0.0 if vertical else 90.0, position=float(pos), level=1.0)
    mx = (1 << engine.devices.projector.bit_depth) - 1
    return np.rint(render_linear(f, w, h) * mx).astype(np.uint8 if mx <= 255 else np.uint16)


def _run_vibration(engine, ctx, acq, seq: VibrationTrials) -> VibrationResult:
    mode = _mode(engine)
    e = _exposure(acq, seq.exposure_us)
    w, h = engine.devices.projector.resolution
    col = w // 2 if seq.column is None else int(seq.column)
    row = h // 2 if seq.row is None else int(seq.row)
    if not (0 <= col < w and 0 <= row < h):
        raise ValueError(f"line position ({col}, {row}) outside the {w}x{h} projector")
    imgs = [_line_image(engine, True, col), _line_image(engine, False, row)]
    xs, ys = np.zeros(seq.trials), np.zeros(seq.trials)
    for t in range(seq.trials):
        if t and seq.interval_s:
            ctx.sleep(seq.interval_s)
        c = acq.capture(imgs, ["vline", "hline"], 1, e, mode, key=("lines", col, row))
        xs[t] = line_centre(c.frames["vline"], True)
        ys[t] = line_centre(c.frames["hline"], False)
        ctx.emit(SequenceData(run_id=ctx.run_id, kind="vibration", index=t,
                              data={"x": xs[t], "y": ys[t]}))
    return VibrationResult(xs, ys, col, row)


# -- focus stack, calibration poses ---------------------------------------------------------------
def _pattern_frames(engine, acq, ps: PatternSet | None, averages: int, e, mode):
    if ps is None:
        c = acq.capture([_uniform(engine, (1 << engine.devices.projector.bit_depth) - 1)], ["white"],
                        averages, e, mode, key=("white",))
    else:
        c = acq.capture(engine._rendered(ps), list(ps.names), averages, e, mode, key=("ps", id(ps)))
    return c.frames


def _run_focus_stack(engine, ctx, acq, seq: FocusStack) -> FocusStackResult:
    mode = _mode(engine)
    e = _exposure(acq, seq.exposure_us)
    slices = []
    for k, p in enumerate(seq.positions):
        ctx.checkpoint()
        engine.devices.focus.move_to(p)
        ctx.sleep(seq.settle_s)
        fr = _pattern_frames(engine, acq, seq.patterns, seq.averages, e, mode)
        slices.append(fr)
        ctx.emit(SequenceData(run_id=ctx.run_id, kind="focus_slice", index=k,
                              data={"position": p, "frames": fr}))
    return FocusStackResult(seq.positions, slices)


def _run_calibration(engine, ctx, acq, seq: CalibrationCapture) -> CalibrationPoses:
    mode = _mode(engine)
    e = _exposure(acq, seq.exposure_us)
    poses = []
    n = seq.n_poses
    for k in range(n):
        if seq.stage_positions:
            ctx.checkpoint()
            engine.devices.stage.move_to(seq.stage_positions[k])
        else:
            engine.devices.projector.blank()
            ctx.await_user(seq.prompt.format(k=k + 1, n=n))
        fr = _pattern_frames(engine, acq, seq.patterns, seq.averages, e, mode)
        poses.append(fr)
        ctx.emit(SequenceData(run_id=ctx.run_id, kind="calibration_pose", index=k,
                              data={"frames": fr, "stage_z": seq.stage_positions[k]
                                    if seq.stage_positions else None}))
    return CalibrationPoses(poses, seq.stage_positions)


# -- sweeps and series -----------------------------------------------------------------------------
def _run_stage_sweep(engine, ctx, acq, seq: StageSweep) -> SweepResult:
    scans = []
    for k, z in enumerate(seq.positions):
        ctx.checkpoint()
        reached = engine.devices.stage.move_to(z)
        ctx.sleep(seq.settle_s)
        out = run_scan(engine, ctx, acq, seq.scan, scan_index=k, keep_frames=seq.keep_frames,
                       info={"stage_z": reached})
        scans.append(out)
        ctx.emit(SequenceData(run_id=ctx.run_id, kind="stage_scan", index=k,
                              data={"z": reached, "scan": out}))
    return SweepResult(seq.positions, scans)


def _rms_dev(a, b) -> float:
    if a is None or b is None:
        return float("nan")
    both = a.valid & b.valid
    if not both.any():
        return float("nan")
    d = a.points[both].astype(np.float64) - b.points[both]
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def _run_stability(engine, ctx, acq, seq: StabilitySeries) -> StabilityResult:
    times, scans, rms = [], [], []
    for r in range(seq.repeats):
        if r:
            ctx.sleep(ctx.t0 + r * seq.interval_s - time.monotonic())
        t = time.monotonic() - ctx.t0
        out = run_scan(engine, ctx, acq, seq.scan, scan_index=r, keep_frames=seq.keep_frames,
                       info={"t_s": t})
        dev = _rms_dev(out.result, scans[0].result) if scans else 0.0
        times.append(t)
        scans.append(out)
        rms.append(dev)
        ctx.emit(SequenceData(run_id=ctx.run_id, kind="stability_scan", index=r,
                              data={"t_s": t, "rms_deviation_mm": dev, "scan": out}))
    return StabilityResult(times, scans, rms)


# -- noise calibration (thesis 5.3.2) -----------------------------------------------------------------
def _run_dark(engine, ctx, acq, seq: DarkFrames) -> DarkTable:
    mode = _mode(engine)
    black = _uniform(engine, 0)
    table = engine.noise.dark if engine.noise.dark is not None else DarkTable()
    for e in seq.exposures_us:
        c = acq.capture([black], ["dark"], seq.frames, e, mode, key=("black",))
        table.add(c.exposure_us, np.asarray(c.frames["dark"], np.float32))
        ctx.emit(SequenceData(run_id=ctx.run_id, kind="dark", index=len(table.frames),
                              data={"exposure_us": c.exposure_us,
                                    "mean_dn": float(np.mean(c.frames["dark"]))}))
    engine.noise.dark = table
    return table


def _run_flat(engine, ctx, acq, seq: FlatFieldCapture) -> FlatField:
    mode = _mode(engine)
    e = _exposure(acq, seq.exposure_us)
    c = acq.capture([_uniform(engine, seq.level), _uniform(engine, 0)], ["bright", "dark"],
                    seq.frames, e, mode, key=("flat", seq.level))
    ff = FlatField.from_frames(c.frames["bright"], c.frames["dark"])
    engine.noise.flat = ff
    ctx.emit(SequenceData(run_id=ctx.run_id, kind="flat_field", index=0,
                          data={"gain_min": float(ff.gain.min()), "gain_max": float(ff.gain.max())}))
    return ff


RUNNERS = {
    ScanSequence: _run_scan_seq,
    IntensitySweep: _run_intensity,
    VibrationTrials: _run_vibration,
    FocusStack: _run_focus_stack,
    CalibrationCapture: _run_calibration,
    StageSweep: _run_stage_sweep,
    StabilitySeries: _run_stability,
    DarkFrames: _run_dark,
    FlatFieldCapture: _run_flat,
}
