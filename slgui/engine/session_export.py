"""Turn an engine :class:`~.state.RunResult` into a session folder (``slgui.io.session``)."""
from __future__ import annotations

import dataclasses

import numpy as np

from ..core.patterns import PatternSet
from ..io.session import save_session
from .results import CalibrationPoses, FocusStackResult, ScanOutput, StabilityResult, SweepResult

__all__ = ["save_run_session", "scan_decode_options"]


def scan_decode_options(engine, out: ScanOutput) -> dict:
    """The DecodeOptions overrides the engine used for ``out`` (re-processing repeats them)."""
    integer = all(np.issubdtype(np.asarray(f).dtype, np.integer) for f in out.frames.values())
    bits = engine.devices.camera.bit_depth if engine.devices else 8
    if integer and bits in (8, 16):
        return {}
    ratio = max(out.exposures_us) / min(out.exposures_us)
    mx = (1 << bits) - 1
    return {"sensor_bits": bits, "saturation_level": 0.98 * mx * ratio}


def _scan_entry(engine, out: ScanOutput, extra: dict | None = None) -> dict:
    meta = {"exposures_us": list(out.exposures_us), "averages": out.averages, "mode": out.mode,
            "duration_s": out.duration_s, "frame_rate_hz": out.frame_rate_hz,
            "decode": scan_decode_options(engine, out), **out.info, **(extra or {})}
    return {"frames": out.frames, "meta": meta}


def _describe(seq) -> dict:
    d = {"kind": seq.kind}
    for f in dataclasses.fields(seq):
        v = getattr(seq, f.name)
        if isinstance(v, PatternSet):
            v = {"preset": v.preset, "frames": len(v.frames), "size": [v.width, v.height]}
        elif dataclasses.is_dataclass(v):
            v = _describe(v)
        d[f.name] = v
    return d


def save_run_session(engine, path, result, patterns: PatternSet | None = None,
                     extra: dict | None = None):
    data = result.data
    seq = result.sequence
    if patterns is None and seq is not None:
        inner = getattr(seq, "scan", None) or seq
        patterns = getattr(inner, "patterns", None)
    scans = []
    if isinstance(data, ScanOutput):
        scans = [_scan_entry(engine, data)]
    elif isinstance(data, (SweepResult, StabilityResult)):
        for k, out in enumerate(data.scans):
            if not out.frames:
                raise ValueError("the sweep did not keep its frames: run it with keep_frames=True "
                                 "to save a session")
            scans.append(_scan_entry(engine, out, {"index": k}))
    elif isinstance(data, FocusStackResult):
        scans = [{"frames": fr, "meta": {"focus_position": p}}
                 for p, fr in zip(data.positions, data.slices)]
    elif isinstance(data, CalibrationPoses):
        scans = [{"frames": fr, "meta": {"pose": k, **({"stage_z": data.stage_positions[k]}
                                                         if data.stage_positions else {})}}
                 for k, fr in enumerate(data.poses)]
    else:
        raise ValueError(f"a {result.kind} run has no frames to save as a session")
    devs = engine.devices
    settings = {"run": {"kind": result.kind, "reason": result.reason.value,
                        "message": result.message, "duration_s": result.duration_s},
                "profile": devs.profile.to_dict() if devs else None,
                "devices": [d.info().to_dict() for d in devs.devices()] if devs else [],
                **(extra or {})}
    if seq is not None:
        settings["sequence"] = _describe(seq)
    noise = None
    if engine.noise.dark is not None or engine.noise.flat is not None:
        noise = {"dark": dict(engine.noise.dark.frames) if engine.noise.dark else {},
                 "flat_gain": engine.noise.flat.gain if engine.noise.flat else None}
    return save_session(path, rig=engine.rig, patterns=patterns, scans=scans, settings=settings,
                        noise=noise)
