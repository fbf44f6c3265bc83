"""Self-describing pattern sets: what each frame is and how to decode them.

A :class:`PatternSet` lists its frames (:class:`FrameSpec`) and, for every projector
coordinate it encodes, a decoding chain (:class:`Channel` of :class:`Stage`). Writing a set
to a folder (``slgui.io.patternset``) gives the images plus ``manifest.json``; decoding
needs nothing but that manifest and camera frames with the same file names.

Fringe convention (thesis eqs 3-5 generalised to N steps and any angle): a phase frame
commands the linear intensity ``I = offset + amplitude * cos(2*pi*s/period + shift)`` with
``s = x*cos(angle) + y*sin(angle)`` in projector pixels (pixel centres at integers).
``angle_deg = 0`` gives vertical fringes encoding the column ``u_p``; ``90`` gives
horizontal fringes encoding the row ``v_p``. The thesis' 3-step shifts are
``(-2pi/3, 0, +2pi/3)``; the N-step default is ``2*pi*(k - (N-1)/2)/N``.

Stage kinds of a decoding chain (first stage absolute, each next one refines):

``phase``      N-step sinusoid of one period; absolute if ``period >= extent``.
``heterodyne`` two phase sets (periods p1 < p2) combined into the beat period
               ``p1*p2/(p2-p1)`` (used by the kamino410 real data).
``gray``       reflected binary Gray code, MSB first, each bit followed by its inverse
               frame when ``inverse``; cells of ``cell`` pixels (OpenCV layout for cell=1).
``crt``        two relatively prime fringe periods ``unit*l1`` and ``unit*l2``
               (number-theoretic method, eqs 20-22, with fractional correction).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Iterable, Sequence

import numpy as np

__all__ = [
    "FrameSpec",
    "Stage",
    "Channel",
    "PatternSet",
    "default_shifts",
    "MANIFEST_FORMAT",
    "MANIFEST_VERSION",
]

MANIFEST_FORMAT = "slgui-pattern-set"
MANIFEST_VERSION = 1
FRAME_KINDS = ("phase", "gray", "white", "black", "uniform", "line")
STAGE_KINDS = ("phase", "heterodyne", "gray", "crt")


def default_shifts(n: int) -> tuple[float, ...]:
    """Equally spaced N-step shifts centred on zero; N=3 gives the thesis' -2pi/3, 0, 2pi/3."""
    if n < 3:
        raise ValueError(f"phase shifting needs at least 3 steps, got {n}")
    return tuple(2 * math.pi * (k - (n - 1) / 2) / n for k in range(n))


@dataclass(frozen=True)
class FrameSpec:
    """One projected frame. ``name`` doubles as the file stem of pattern and capture."""

    name: str
    kind: str
    angle_deg: float = 0.0
    period: float = 0.0        # phase: fringe period in projector pixels
    shift: float = 0.0         # phase: radians
    amplitude: float = 0.5     # phase: linear units of full scale
    offset: float = 0.5        # phase: linear units of full scale
    bit: int = 0               # gray: bit index, nbits-1 = MSB
    nbits: int = 0             # gray
    cell: float = 1.0          # gray: projector pixels per code value
    inverse: bool = False      # gray: inverted frame
    level: float = 1.0         # uniform: linear level 0..1; line: intensity of the line
    position: float = 0.0      # line: pixel column (angle 0) or row (angle 90)

    def __post_init__(self):
        if self.kind not in FRAME_KINDS:
            raise ValueError(f"frame {self.name!r}: unknown kind {self.kind!r}")
        if not self.name or any(c in self.name for c in "/\\ "):
            raise ValueError(f"frame name {self.name!r} must be a non-empty file stem")
        if self.kind == "phase" and not self.period > 0:
            raise ValueError(f"frame {self.name!r}: phase period must be > 0")
        if self.kind == "gray" and not (0 <= self.bit < self.nbits and self.cell > 0):
            raise ValueError(f"frame {self.name!r}: gray bit {self.bit} of {self.nbits}")

    def to_dict(self) -> dict:
        d = {"name": self.name, "kind": self.kind}
        if self.kind == "phase":
            d.update(angle_deg=self.angle_deg, period=self.period, shift=self.shift,
                     amplitude=self.amplitude, offset=self.offset)
        elif self.kind == "gray":
            d.update(angle_deg=self.angle_deg, bit=self.bit, nbits=self.nbits,
                     cell=self.cell, inverse=self.inverse)
        elif self.kind == "uniform":
            d.update(level=self.level)
        elif self.kind == "line":
            d.update(angle_deg=self.angle_deg, position=self.position, level=self.level)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "FrameSpec":
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"frame {d.get('name')!r}: unknown keys {sorted(unknown)}")
        return cls(**d)


@dataclass(frozen=True)
class Stage:
    """One step of a decoding chain; ``frames`` are frame names, ``sets`` for multi-set kinds."""

    kind: str
    frames: tuple[str, ...] = ()
    period: float = 0.0                  # phase
    shifts: tuple[float, ...] = ()       # phase
    sets: tuple[tuple[str, ...], ...] = ()   # heterodyne / crt: frames per period
    periods: tuple[float, ...] = ()      # heterodyne / crt: periods in projector pixels
    set_shifts: tuple[tuple[float, ...], ...] = ()
    cell: float = 1.0                    # gray
    nbits: int = 0                       # gray
    inverse: bool = True                 # gray: frames alternate pattern/inverse
    unit: float = 1.0                    # crt: pixels per integer unit

    def __post_init__(self):
        if self.kind not in STAGE_KINDS:
            raise ValueError(f"unknown stage kind {self.kind!r}")
        if self.kind == "phase":
            if len(self.frames) < 3 or len(self.frames) != len(self.shifts):
                raise ValueError("phase stage needs >= 3 frames with one shift each")
        elif self.kind in ("heterodyne", "crt"):
            if len(self.sets) != 2 or len(self.periods) != 2 or len(self.set_shifts) != 2:
                raise ValueError(f"{self.kind} stage needs two phase sets with periods")
            for s, sh in zip(self.sets, self.set_shifts):
                if len(s) < 3 or len(s) != len(sh):
                    raise ValueError(f"{self.kind} stage: each set needs >= 3 frames")
            if self.kind == "heterodyne" and not self.periods[0] < self.periods[1]:
                raise ValueError("heterodyne stage needs periods p1 < p2")
            if self.kind == "crt":
                l1, l2 = (p / self.unit for p in self.periods)
                if abs(l1 - round(l1)) > 1e-9 or abs(l2 - round(l2)) > 1e-9:
                    raise ValueError("crt periods must be integer multiples of unit")
                if math.gcd(int(round(l1)), int(round(l2))) != 1:
                    raise ValueError(f"crt periods {l1:g}, {l2:g} (in units) must be coprime")
        elif self.kind == "gray":
            need = self.nbits * (2 if self.inverse else 1)
            if self.nbits < 1 or len(self.frames) != need:
                raise ValueError(f"gray stage with {self.nbits} bits needs {need} frames")

    @property
    def all_frames(self) -> tuple[str, ...]:
        if self.sets:
            return tuple(f for s in self.sets for f in s)
        return self.frames

    @property
    def resolved_period(self) -> float:
        """Period (pixels) after this stage: the ambiguity it leaves to the next stage."""
        if self.kind == "phase":
            return self.period
        if self.kind == "heterodyne":
            p1, p2 = self.periods
            return p1 * p2 / (p2 - p1)
        if self.kind == "crt":
            return self.periods[0] * self.periods[1] / self.unit
        return float("inf")

    @property
    def range_px(self) -> float:
        """Unambiguous range covered when this stage is first in its chain."""
        if self.kind == "gray":
            return self.cell * 2 ** self.nbits
        return self.resolved_period

    def to_dict(self) -> dict:
        d: dict = {"kind": self.kind}
        if self.kind == "phase":
            d.update(frames=list(self.frames), period=self.period, shifts=list(self.shifts))
        elif self.kind in ("heterodyne", "crt"):
            d.update(sets=[list(s) for s in self.sets], periods=list(self.periods),
                     set_shifts=[list(s) for s in self.set_shifts])
            if self.kind == "crt":
                d["unit"] = self.unit
        else:
            d.update(frames=list(self.frames), cell=self.cell, nbits=self.nbits,
                     inverse=self.inverse)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Stage":
        d = dict(d)
        for key in ("frames", "shifts", "periods"):
            if key in d:
                d[key] = tuple(d[key])
        for key in ("sets", "set_shifts"):
            if key in d:
                d[key] = tuple(tuple(s) for s in d[key])
        known = set(cls.__dataclass_fields__)
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"stage: unknown keys {sorted(unknown)}")
        return cls(**d)


@dataclass(frozen=True)
class Channel:
    """A decoded projector coordinate ``s`` along ``angle_deg`` ("u" = 0 deg, "v" = 90 deg)."""

    name: str
    angle_deg: float
    stages: tuple[Stage, ...]

    def __post_init__(self):
        if not self.stages:
            raise ValueError(f"channel {self.name!r} has no stages")
        first = self.stages[0]
        if first.kind not in ("phase", "gray", "crt", "heterodyne"):
            raise ValueError(f"channel {self.name!r}: bad first stage")
        for prev, nxt in zip(self.stages, self.stages[1:]):
            if nxt.kind in ("gray", "crt"):
                raise ValueError(f"channel {self.name!r}: {nxt.kind} stage must come first")

    def to_dict(self) -> dict:
        return {"name": self.name, "angle_deg": self.angle_deg,
                "stages": [s.to_dict() for s in self.stages]}

    @classmethod
    def from_dict(cls, d: dict) -> "Channel":
        return cls(name=d["name"], angle_deg=float(d["angle_deg"]),
                   stages=tuple(Stage.from_dict(s) for s in d["stages"]))


@dataclass(frozen=True)
class PatternSet:
    """Frames, decoding channels and the projector they were made for."""

    width: int
    height: int
    frames: tuple[FrameSpec, ...]
    channels: tuple[Channel, ...] = ()
    bit_depth: int = 8
    lut: dict | None = None          # IntensityLUT.to_dict() or None (linear)
    preset: str = "custom"
    description: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.width <= 0 or self.height <= 0:
            raise ValueError("pattern set size must be positive")
        if not 1 <= self.bit_depth <= 16:
            raise ValueError(f"bit depth {self.bit_depth} out of range 1..16")
        names = [f.name for f in self.frames]
        if len(set(names)) != len(names):
            raise ValueError("pattern set has duplicate frame names")
        index = set(names)
        for ch in self.channels:
            for st in ch.stages:
                missing = [n for n in st.all_frames if n not in index]
                if missing:
                    raise ValueError(f"channel {ch.name!r}: frames not in set: {missing[:3]}")

    # -- lookup ------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.frames)

    def index_of(self, name: str) -> int:
        for i, f in enumerate(self.frames):
            if f.name == name:
                return i
        raise KeyError(name)

    def frame(self, name: str) -> FrameSpec:
        return self.frames[self.index_of(name)]

    def find(self, kind: str) -> FrameSpec | None:
        return next((f for f in self.frames if f.kind == kind), None)

    def channel(self, name: str) -> Channel | None:
        return next((c for c in self.channels if c.name == name), None)

    def extent(self, angle_deg: float) -> float:
        """Range of ``s = x cos a + y sin a`` over the projector (max minus min, + 1)."""
        a = math.radians(angle_deg)
        c, s = math.cos(a), math.sin(a)
        corners = [0 * c + 0 * s, (self.width - 1) * c, (self.height - 1) * s,
                   (self.width - 1) * c + (self.height - 1) * s]
        return round(max(corners) - min(corners) + 1, 9)

    def s_origin(self, angle_deg: float) -> float:
        """Minimum of ``s`` over the projector (0 for angles in [0, 90] degrees)."""
        a = math.radians(angle_deg)
        c, s = math.cos(a), math.sin(a)
        return round(min(0.0, (self.width - 1) * c, (self.height - 1) * s,
                         (self.width - 1) * c + (self.height - 1) * s), 9)

    @property
    def max_level(self) -> int:
        return (1 << self.bit_depth) - 1

    def with_lut(self, lut: dict | None) -> "PatternSet":
        return replace(self, lut=lut)

    # -- manifest ----------------------------------------------------------------------
    def to_manifest(self, image_ext: str = "png") -> dict:
        return {
            "format": MANIFEST_FORMAT,
            "version": MANIFEST_VERSION,
            "preset": self.preset,
            "description": self.description,
            "width": self.width,
            "height": self.height,
            "bit_depth": self.bit_depth,
            "lut": self.lut,
            "frames": [dict(f.to_dict(), file=f"{f.name}.{image_ext}") for f in self.frames],
            "channels": [c.to_dict() for c in self.channels],
            **({"extra": self.extra} if self.extra else {}),
        }

    @classmethod
    def from_manifest(cls, m: dict) -> "PatternSet":
        if not isinstance(m, dict) or m.get("format") != MANIFEST_FORMAT:
            raise ValueError(f"not a slgui pattern manifest (format must be {MANIFEST_FORMAT!r})")
        if int(m.get("version", 0)) > MANIFEST_VERSION:
            raise ValueError(f"manifest version {m.get('version')} is newer than this slgui")
        try:
            frames = tuple(FrameSpec.from_dict({k: v for k, v in f.items() if k != "file"})
                           for f in m["frames"])
            channels = tuple(Channel.from_dict(c) for c in m.get("channels", []))
            return cls(width=int(m["width"]), height=int(m["height"]), frames=frames,
                       channels=channels, bit_depth=int(m.get("bit_depth", 8)),
                       lut=m.get("lut"), preset=m.get("preset", "custom"),
                       description=m.get("description", ""), extra=m.get("extra", {}))
        except KeyError as e:
            raise ValueError(f"manifest: missing key {e.args[0]!r}") from None
        except TypeError as e:
            raise ValueError(f"manifest: {e}") from None

    @staticmethod
    def file_names(m: dict) -> list[str]:
        return [f["file"] for f in m["frames"]]


def phase_frames(prefix: str, angle_deg: float, period: float,
                 shifts: Sequence[float], amplitude: float = 0.5,
                 offset: float = 0.5) -> tuple[tuple[FrameSpec, ...], Stage]:
    """Frames of one N-step phase set and the matching ``phase`` stage."""
    frames = tuple(
        FrameSpec(name=f"{prefix}_s{k}", kind="phase", angle_deg=angle_deg, period=period,
                  shift=float(sh), amplitude=amplitude, offset=offset)
        for k, sh in enumerate(shifts))
    stage = Stage(kind="phase", frames=tuple(f.name for f in frames), period=period,
                  shifts=tuple(float(s) for s in shifts))
    return frames, stage


def gray_frames(prefix: str, angle_deg: float, nbits: int, cell: float,
                inverse: bool = True) -> tuple[tuple[FrameSpec, ...], Stage]:
    """Gray-code frames MSB first, each followed by its inverse (OpenCV's layout)."""
    frames: list[FrameSpec] = []
    for b in range(nbits - 1, -1, -1):
        frames.append(FrameSpec(name=f"{prefix}_b{b}", kind="gray", angle_deg=angle_deg,
                                bit=b, nbits=nbits, cell=cell))
        if inverse:
            frames.append(FrameSpec(name=f"{prefix}_b{b}i", kind="gray", angle_deg=angle_deg,
                                    bit=b, nbits=nbits, cell=cell, inverse=True))
    stage = Stage(kind="gray", frames=tuple(f.name for f in frames), cell=cell, nbits=nbits,
                  inverse=inverse)
    return tuple(frames), stage


def iter_stage_frames(channels: Iterable[Channel]) -> list[str]:
    out: list[str] = []
    for ch in channels:
        for st in ch.stages:
            out.extend(st.all_frames)
    return out


def as_float_shifts(shifts) -> np.ndarray:
    return np.asarray(shifts, dtype=np.float64)
