"""Intensity-LUT files: the projector pre-distortion table of intensity calibration.

JSON object, written atomically::

    {"format": "slgui-intensity-lut", "version": 1, "created": "...",
     "lut": IntensityLUT.to_dict(),            # what pattern manifests store
     "calibration": {...}}                     # response curve, segment, fits, residuals

:func:`load_lut` returns the :class:`IntensityLUT` (what ``slgui patterns --lut`` and the
pattern manifests use) and the metadata.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import os
from pathlib import Path

from .._version import __version__
from ..core.patterns.lut import IntensityLUT
from .atomic import atomic_write_text

__all__ = ["LUT_FORMAT", "LUT_VERSION", "save_lut", "load_lut", "lut_to_json"]

LUT_FORMAT = "slgui-intensity-lut"
LUT_VERSION = 1


def _clean(v):
    """JSON-safe copy: NaN/inf -> None, numpy scalars -> Python numbers."""
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):
        return _clean(v.tolist())
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def lut_to_json(lut: IntensityLUT, calibration: dict | None = None) -> str:
    d = {"format": LUT_FORMAT, "version": LUT_VERSION,
         "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
         "slgui_version": __version__, "lut": lut.to_dict()}
    if calibration:
        d["calibration"] = _clean(calibration)
    return json.dumps(d, indent=1, allow_nan=False) + "\n"


def save_lut(lut: IntensityLUT, path: str | os.PathLike, calibration: dict | None = None) -> None:
    """Write ``lut`` (and intensity-calibration metadata) to ``path`` atomically."""
    atomic_write_text(path, lut_to_json(lut, calibration))


def load_lut(path: str | os.PathLike) -> tuple[IntensityLUT, dict]:
    """Read a LUT file -> ``(IntensityLUT, calibration metadata dict)``."""
    path = Path(path)
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"LUT file not found: {path}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"LUT file unreadable: {path}: {e}") from None
    if not isinstance(d, dict) or d.get("format") != LUT_FORMAT:
        raise ValueError(f"{path}: not an slgui intensity-LUT file (format must be {LUT_FORMAT!r})")
    if int(d.get("version", 0)) > LUT_VERSION:
        raise ValueError(f"{path}: LUT file version {d.get('version')} is newer than this slgui")
    if not isinstance(d.get("lut"), dict):
        raise ValueError(f"{path}: missing 'lut' object")
    try:
        lut = IntensityLUT.from_dict(d["lut"])
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None
    return lut, dict(d.get("calibration") or {})
