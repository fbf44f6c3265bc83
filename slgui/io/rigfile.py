"""Read and write the rig calibration JSON file (contract in ``slgui.core.rig``).

Calibrations are immutable, self-describing files: ``save_rig`` stamps a ``metadata``
block (date, slgui version, rig name, units) unless the caller supplies one, and writes
atomically.
"""
from __future__ import annotations

import datetime as _dt
import json
import os
from pathlib import Path

from .._version import __version__
from ..core.rig import Rig
from .atomic import atomic_write_text

__all__ = ["load_rig", "save_rig", "rig_to_json"]


def load_rig(path: str | os.PathLike) -> Rig:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"rig file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"rig file unreadable: {path}: {e}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"rig file is not valid JSON: {path}: {e}") from None
    try:
        return Rig.from_dict(data)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def rig_to_json(rig: Rig, name: str | None = None) -> str:
    d = rig.to_dict()
    meta = dict(d.get("metadata") or {})
    meta.setdefault("created", _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"))
    meta.setdefault("slgui_version", __version__)
    meta.setdefault("units", "mm")
    if name is not None:
        meta["rig"] = name
    meta.setdefault("rig", "unnamed")
    d["metadata"] = meta
    return json.dumps(d, indent=2) + "\n"


def save_rig(rig: Rig, path: str | os.PathLike, name: str | None = None) -> None:
    atomic_write_text(path, rig_to_json(rig, name))
