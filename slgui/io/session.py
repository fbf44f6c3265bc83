"""Scan sessions: raw frames + settings + calibration in one folder, re-processable later.

Layout (written atomically: the folder appears complete or not at all)::

    session.json            format, version, created, slgui version, settings, scan index
    rig.json                the calibration used (slgui rig file)
    patterns.json           the pattern-set manifest (decoding needs nothing else)
    scans/000/scan.json     per-scan metadata (exposures, averages, mode, stage z, ...)
    scans/000/<frame>.png   raw integer frames (8/16-bit PNG), or <frame>.npy for float
                            frames (averaged, dark-corrected, HDR-fused)
    noise/dark_<us>.npy     dark table used (optional); noise/flat_gain.npy (optional)

``load_session(path)`` reads it back; ``reprocess(session, i)`` runs the measurement
pipeline on scan ``i`` exactly as the engine did (same frames, same calibration).
"""
from __future__ import annotations

import datetime as _dt
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from .._version import __version__
from ..core.patterns import PatternSet
from ..core.rig import Rig
from .atomic import atomic_dir
from .rigfile import load_rig, rig_to_json

__all__ = ["save_session", "load_session", "reprocess", "Session", "SessionScan",
           "SESSION_FORMAT", "SESSION_VERSION"]

SESSION_FORMAT = "slgui-scan-session"
SESSION_VERSION = 1
_SAFE = re.compile(r"^[A-Za-z0-9_.\-]+$")


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return o.tolist() if o.size <= 64 else f"<array {o.shape} {o.dtype}>"
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        f = float(o)
        return f if np.isfinite(f) else None
    if isinstance(o, float):
        return o if np.isfinite(o) else None
    if isinstance(o, (str, int, bool)) or o is None:
        return o
    if hasattr(o, "value") and hasattr(o, "name"):      # enums
        return o.value
    return repr(o)


def _write_frame(folder: Path, name: str, img: np.ndarray) -> str:
    if not _SAFE.match(name):
        raise ValueError(f"frame name {name!r} is not a safe file stem")
    a = np.asarray(img)
    if a.ndim != 2:
        raise ValueError(f"frame {name!r} must be a 2-D grey image, got shape {a.shape}")
    if a.dtype in (np.uint8, np.uint16):
        ok, buf = cv2.imencode(".png", np.ascontiguousarray(a))
        if not ok:
            raise ValueError(f"cannot encode frame {name!r} as PNG")
        (folder / f"{name}.png").write_bytes(buf.tobytes())
        return f"{name}.png"
    np.save(folder / f"{name}.npy", a.astype(np.float32), allow_pickle=False)
    return f"{name}.npy"


def save_session(path: str | os.PathLike, *, rig: Rig | None, patterns: PatternSet | None,
                 scans: list[dict], settings: dict | None = None,
                 noise: dict | None = None) -> Path:
    """Write a session folder (must not exist or be empty). ``scans``: ``[{"frames": {...},
    "meta": {...}}]``; ``noise``: ``{"dark": {exposure_us: frame}, "flat_gain": array}``."""
    if not scans:
        raise ValueError("a session needs at least one scan")
    path = Path(path)
    index = []
    with atomic_dir(path) as tmp:
        if rig is not None:
            (tmp / "rig.json").write_text(rig_to_json(rig), encoding="utf-8")
        if patterns is not None:
            (tmp / "patterns.json").write_text(json.dumps(patterns.to_manifest(), indent=1),
                                               encoding="utf-8")
        for k, sc in enumerate(scans):
            frames = sc.get("frames") or {}
            if not frames:
                raise ValueError(f"scan {k} has no frames (keep_frames=False?)")
            d = tmp / "scans" / f"{k:03d}"
            d.mkdir(parents=True)
            files = {n: _write_frame(d, n, f) for n, f in frames.items()}
            meta = {"frames": files, **_jsonable(sc.get("meta") or {})}
            (d / "scan.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
            index.append({"folder": f"scans/{k:03d}", "frames": len(files)})
        if noise:
            nd = tmp / "noise"
            nd.mkdir()
            for e, f in (noise.get("dark") or {}).items():
                np.save(nd / f"dark_{float(e):g}.npy", np.asarray(f, np.float32), allow_pickle=False)
            if noise.get("flat_gain") is not None:
                np.save(nd / "flat_gain.npy", np.asarray(noise["flat_gain"], np.float32),
                        allow_pickle=False)
        head = {"format": SESSION_FORMAT, "version": SESSION_VERSION,
                "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                "slgui_version": __version__, "settings": _jsonable(settings or {}),
                "scans": index, "has_rig": rig is not None, "has_patterns": patterns is not None}
        (tmp / "session.json").write_text(json.dumps(head, indent=1), encoding="utf-8")
    return path


@dataclass
class SessionScan:
    folder: Path
    meta: dict
    _frames: dict | None = None

    @property
    def frames(self) -> dict:
        """``{name: frame}`` read on first access (PNG keeps the raw dtype, .npy float32)."""
        if self._frames is None:
            out = {}
            for name, fn in self.meta.get("frames", {}).items():
                p = self.folder / fn
                if not p.is_file():
                    raise ValueError(f"session frame missing: {p}")
                if p.suffix == ".npy":
                    out[name] = np.load(p, allow_pickle=False)
                else:
                    img = cv2.imdecode(np.fromfile(p, np.uint8), cv2.IMREAD_UNCHANGED)
                    if img is None:
                        raise ValueError(f"session frame unreadable: {p}")
                    out[name] = img
            self._frames = out
        return self._frames


@dataclass
class Session:
    path: Path
    meta: dict
    rig: Rig | None
    patterns: PatternSet | None
    scans: list = field(default_factory=list)
    dark: dict = field(default_factory=dict)
    flat_gain: np.ndarray | None = None

    @property
    def settings(self) -> dict:
        return self.meta.get("settings", {})


def load_session(path: str | os.PathLike) -> Session:
    path = Path(path)
    head_p = path / "session.json"
    if not head_p.is_file():
        raise ValueError(f"not a scan session (no session.json): {path}")
    try:
        head = json.loads(head_p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise ValueError(f"{head_p}: invalid JSON: {e}") from None
    if head.get("format") != SESSION_FORMAT:
        raise ValueError(f"{head_p}: not an slgui scan session (format {head.get('format')!r})")
    if int(head.get("version", 0)) > SESSION_VERSION:
        raise ValueError(f"{head_p}: session version {head.get('version')} is newer than this "
                         f"slgui supports ({SESSION_VERSION})")
    rig = load_rig(path / "rig.json") if (path / "rig.json").is_file() else None
    ps = None
    if (path / "patterns.json").is_file():
        ps = PatternSet.from_manifest(json.loads((path / "patterns.json").read_text(encoding="utf-8")))
    scans = []
    for entry in head.get("scans", []):
        d = path / entry["folder"]
        meta = json.loads((d / "scan.json").read_text(encoding="utf-8"))
        scans.append(SessionScan(d, meta))
    dark, flat = {}, None
    nd = path / "noise"
    if nd.is_dir():
        for p in sorted(nd.glob("dark_*.npy")):
            dark[float(p.stem[5:])] = np.load(p, allow_pickle=False)
        if (nd / "flat_gain.npy").is_file():
            flat = np.load(nd / "flat_gain.npy", allow_pickle=False)
    return Session(path, head, rig, ps, scans, dark, flat)


def reprocess(session: Session, index: int = 0, options=None):
    """Decode + triangulate scan ``index`` of ``session`` (``slgui.core.pipeline.reconstruct``)."""
    from ..core.decode import DecodeOptions
    from ..core.pipeline import ReconstructOptions, reconstruct

    if session.rig is None or session.patterns is None:
        raise ValueError(f"session {session.path} has no calibration or no pattern set")
    if not 0 <= index < len(session.scans):
        raise ValueError(f"session has {len(session.scans)} scan(s), no scan {index}")
    sc = session.scans[index]
    if options is None:
        dec = sc.meta.get("decode") or {}
        options = ReconstructOptions(decode=DecodeOptions(**dec)) if dec else ReconstructOptions()
    return reconstruct(session.rig, session.patterns, sc.frames, options)
