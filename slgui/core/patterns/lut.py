"""Intensity look-up tables that pre-distort patterns (thesis 3.2.1-3.2.2).

A LUT maps the *desired* linear intensity ``y`` in [0, 1] to the projector *command* value,
so that the camera sees a linear (sinusoidal) fringe despite the projector's non-linear
response. Three kinds, all serialisable to a small dict stored in pattern manifests and in
LUT files (``slgui.io.lutfile``):

``linear``  command = lo + y (hi - lo)
``gamma``   command = max * ((lo + y (hi - lo)) / max) ** (1 / gamma)   (response out = in**gamma)
``table``   command = table[round(lo + y (hi - lo))] for a measured inverse table of
            ``max + 1`` entries (built by ``slgui.core.calibration.intensity``).

``lo``/``hi`` (default 0 and max) restrict patterns to the linear segment of the
camera-projector response curve that intensity calibration selected.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["IntensityLUT"]


@dataclass(frozen=True, eq=False)
class IntensityLUT:
    kind: str = "linear"
    gamma: float = 1.0
    table: np.ndarray | None = None
    lo: float = 0.0
    hi: float | None = None
    bit_depth: int = 8

    def __post_init__(self):
        if self.kind not in ("linear", "gamma", "table"):
            raise ValueError(f"unknown LUT kind {self.kind!r}")
        mx = (1 << self.bit_depth) - 1
        hi = mx if self.hi is None else float(self.hi)
        object.__setattr__(self, "hi", hi)
        if not 0 <= self.lo < hi <= mx:
            raise ValueError(f"LUT range must satisfy 0 <= lo < hi <= {mx}, got {self.lo}..{hi}")
        if self.kind == "gamma" and not self.gamma > 0:
            raise ValueError("LUT gamma must be > 0")
        if self.kind == "table":
            t = np.asarray(self.table, dtype=np.float64)
            if t.shape != (mx + 1,):
                raise ValueError(f"LUT table needs {mx + 1} entries, got {t.shape}")
            if not np.isfinite(t).all() or t.min() < 0 or t.max() > mx:
                raise ValueError(f"LUT table values must be finite within 0..{mx}")
            if np.any(np.diff(t) < 0):
                raise ValueError("LUT table must be non-decreasing")
            object.__setattr__(self, "table", t)

    @property
    def max_level(self) -> int:
        return (1 << self.bit_depth) - 1

    def encode_float(self, y: np.ndarray) -> np.ndarray:
        """Desired linear intensity in [0, 1] -> command value (float, not rounded)."""
        y = np.clip(np.asarray(y, dtype=np.float64), 0.0, 1.0)
        level = self.lo + y * (self.hi - self.lo)
        mx = self.max_level
        if self.kind == "linear":
            return level
        if self.kind == "gamma":
            return mx * (level / mx) ** (1.0 / self.gamma)
        return np.interp(level, np.arange(mx + 1), self.table)

    def encode(self, y: np.ndarray) -> np.ndarray:
        """Desired linear intensity in [0, 1] -> integer command image (uint8 or uint16)."""
        dtype = np.uint8 if self.bit_depth <= 8 else np.uint16
        return np.rint(self.encode_float(y)).astype(dtype)

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "lo": self.lo, "hi": self.hi, "bit_depth": self.bit_depth}
        if self.kind == "gamma":
            d["gamma"] = self.gamma
        if self.kind == "table":
            d["table"] = [round(float(v), 4) for v in self.table]
        return d

    @classmethod
    def from_dict(cls, d: dict | None, bit_depth: int = 8) -> "IntensityLUT":
        if d is None:
            return cls(bit_depth=bit_depth)
        try:
            return cls(kind=d.get("kind", "linear"), gamma=float(d.get("gamma", 1.0)),
                       table=d.get("table"), lo=float(d.get("lo", 0.0)),
                       hi=None if d.get("hi") is None else float(d["hi"]),
                       bit_depth=int(d.get("bit_depth", bit_depth)))
        except (TypeError, ValueError) as e:
            raise ValueError(f"intensity LUT: {e}") from None
