"""The current measurement (Qt-free): one reconstructed scan with everything needed to view,
export, report, save as a session and re-process it.

Comes from a live scan (:meth:`Measurement.from_run`) or an opened session folder
(:meth:`Measurement.from_session`). ``frames`` are the raw (or averaged/HDR-fused) frames
of the scan, so :meth:`reprocess` can decode them again with other options or another
calibration.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path

from ..core.decode import DecodeOptions
from ..core.pipeline import ReconstructOptions, reconstruct
from .cloud_data import CloudData

__all__ = ["Measurement", "ProcessOptions"]


@dataclass(frozen=True)
class ProcessOptions:
    """The user-facing subset of decode/triangulation options (DN of an 8-bit sensor)."""

    min_modulation: float = 4.0
    shadow_threshold: float = 12.0
    method: str = "plane"                 # "plane" (one coordinate) or "rays" (u and v)

    def reconstruct_options(self, base: dict | None = None) -> ReconstructOptions:
        dec = DecodeOptions(**(base or {}))
        dec = dataclasses.replace(dec, min_modulation=float(self.min_modulation),
                                  shadow_threshold=float(self.shadow_threshold))
        return ReconstructOptions(decode=dec, method=self.method)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class Measurement:
    scan: object                          # slgui.core.pipeline.ScanResult
    patterns: object | None               # PatternSet
    rig: object | None                    # Rig
    settings: dict = field(default_factory=dict)
    frames: dict = field(default_factory=dict)
    decode_base: dict = field(default_factory=dict)   # DecodeOptions the engine used
    run: object | None = None             # RunResult of a live scan
    session_path: Path | None = None
    profile: str | None = None
    created: str = field(default_factory=lambda: _dt.datetime.now().isoformat(timespec="seconds"))
    sensor_max: float = 255.0
    _cloud: CloudData | None = field(default=None, repr=False)

    @classmethod
    def from_run(cls, engine, run, patterns, settings: dict) -> "Measurement":
        """From a completed ScanSequence run (``run.data`` is a ScanOutput)."""
        from ..engine.session_export import scan_decode_options

        out = run.data
        if out is None or out.result is None:
            raise ValueError("the scan produced no reconstruction")
        devs = engine.devices
        prof = devs.profile.name if devs is not None else None
        smax = float((1 << devs.camera.bit_depth) - 1) if devs is not None else 255.0
        s = dict(settings)
        s.setdefault("exposures_us", list(out.exposures_us))
        s.setdefault("acquisition_mode", out.mode)
        s.setdefault("duration_s", round(out.duration_s, 3))
        s.setdefault("frame_rate_hz", round(out.frame_rate_hz, 2))
        return cls(scan=out.result, patterns=patterns, rig=engine.rig, settings=s,
                   frames=dict(out.frames), decode_base=scan_decode_options(engine, out),
                   run=run, profile=prof, sensor_max=smax)

    @classmethod
    def from_session(cls, path, index: int = 0, options: ProcessOptions | None = None) -> "Measurement":
        """Open a session folder and reconstruct scan ``index`` (slgui.io.session)."""
        from ..io.session import load_session

        ses = load_session(path)
        if ses.rig is None or ses.patterns is None:
            raise ValueError(f"session {path} has no calibration or no pattern set: it cannot "
                             f"be re-processed")
        if not 0 <= index < len(ses.scans):
            raise ValueError(f"session has {len(ses.scans)} scan(s), no scan {index}")
        sc = ses.scans[index]
        base = dict(sc.meta.get("decode") or {})
        gui = dict((ses.settings or {}).get("gui") or {})
        opts = options or ProcessOptions(**{k: v for k, v in (gui.get("processing") or {}).items()
                                            if k in ("min_modulation", "shadow_threshold", "method")})
        frames = sc.frames
        res = reconstruct(ses.rig, ses.patterns, frames, opts.reconstruct_options(base))
        prof = ((ses.settings or {}).get("profile") or {}).get("name")
        settings = dict(gui)
        settings.setdefault("exposures_us", sc.meta.get("exposures_us"))
        settings.setdefault("averages", sc.meta.get("averages"))
        settings.setdefault("acquisition_mode", sc.meta.get("mode"))
        settings["processing"] = opts.to_dict()
        bits = base.get("sensor_bits")
        if bits is None:
            import numpy as np

            f0 = next(iter(frames.values()))
            bits = 16 if np.asarray(f0).dtype == np.uint16 else 8
        return cls(scan=res, patterns=ses.patterns, rig=ses.rig, settings=settings,
                   frames=dict(frames), decode_base=base, session_path=Path(path),
                   profile=prof, created=str(ses.meta.get("created", "")),
                   sensor_max=float((1 << int(bits)) - 1))

    # -- derived ---------------------------------------------------------------------------
    @property
    def cloud(self) -> CloudData:
        if self._cloud is None:
            self._cloud = CloudData.from_scan(self.scan, sensor_max=self.sensor_max)
        return self._cloud

    @property
    def source(self) -> str:
        return f"session {self.session_path}" if self.session_path else "live scan"

    def reprocess(self, options: ProcessOptions, rig=None) -> "Measurement":
        """Decode the same frames again (other thresholds, or another calibration ``rig``)."""
        if not self.frames:
            raise ValueError("this measurement kept no frames: it cannot be re-processed")
        if self.patterns is None:
            raise ValueError("this measurement has no pattern set: it cannot be re-processed")
        rig = rig if rig is not None else self.rig
        if rig is None:
            raise ValueError("no calibration to re-process with")
        res = reconstruct(rig, self.patterns, self.frames, options.reconstruct_options(self.decode_base))
        s = dict(self.settings)
        s["processing"] = options.to_dict()
        return dataclasses.replace(self, scan=res, rig=rig, settings=s, _cloud=None)

    def save_session(self, path, engine=None) -> Path:
        """Write raw frames + settings + calibration as a session folder (atomic).

        A live scan on the still-connected rig goes through the engine (device and profile
        details included); otherwise (opened, re-processed, rig changed since) it is
        written from the measurement's own frames and calibration."""
        gui = {k: v for k, v in self.settings.items()}
        if self.run is not None and engine is not None and self.run.data is not None \
                and getattr(self.run.data, "frames", None) and engine.rig is self.rig:
            return Path(engine.save_session(path, self.run, patterns=self.patterns,
                                            extra={"gui": gui}))
        from ..io.session import save_session

        if not self.frames:
            raise ValueError("this measurement kept no frames: nothing to save as a session")
        meta = {"decode": dict(self.decode_base), "exposures_us": gui.get("exposures_us"),
                "averages": gui.get("averages"), "mode": gui.get("acquisition_mode")}
        return save_session(path, rig=self.rig, patterns=self.patterns,
                            scans=[{"frames": self.frames, "meta": meta}],
                            settings={"gui": gui, "profile": {"name": self.profile}})
