"""Read the LUT of an intensity-LUT file into the dict form pattern manifests store.

Accepts a LUT file (a JSON object whose ``"lut"`` key holds ``IntensityLUT.to_dict()``, as
intensity calibration writes) or a bare ``IntensityLUT.to_dict()`` object; validates it.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from ..core.patterns.lut import IntensityLUT

__all__ = ["load_lut_dict"]


def load_lut_dict(path: str | os.PathLike, bit_depth: int = 8) -> dict:
    path = Path(path)
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"LUT file not found: {path}") from None
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"LUT file unreadable: {path}: {e}") from None
    if not isinstance(d, dict):
        raise ValueError(f"LUT file {path} must hold a JSON object")
    return IntensityLUT.from_dict(d.get("lut", d), bit_depth).to_dict()
