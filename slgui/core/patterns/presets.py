"""Named pattern-set presets and the builders behind them.

==================  =====================================================================
``thesis``          3-step, 5 fringes + 1 fringe, vertical (thesis ch. 3, eqs 3-7); 6 frames
``thesis-xy``       the same on both axes + white/black (thesis' calibration sets)
``multifreq``       4-step 1-8-64 fringe hierarchy, vertical, + white/black (default scan)
``multifreq-xy``    the same on both axes (projector calibration poses)
``crt``             3-step relatively prime periods 23 & 27 units (eqs 20-22), vertical
``graycode-ps``     Gray code (cells of half a period) + 4-step phase shift, vertical
``graycode``        pixel-level Gray code on both axes + white/black (OpenCV layout)
==================  =====================================================================

``angle_deg`` rotates the fringes of single-axis presets (optimal fringe angle, eq 19).
"""
from __future__ import annotations

import math
from typing import Sequence

from .spec import Channel, FrameSpec, PatternSet, Stage, default_shifts, gray_frames, phase_frames

__all__ = ["PRESETS", "make_preset", "multifreq_set", "crt_set", "graycode_ps_set",
           "graycode_set", "extent_for"]


def extent_for(width: int, height: int, angle_deg: float) -> float:
    a = math.radians(angle_deg)
    xs = [0, (width - 1) * math.cos(a)]
    ys = [0, (height - 1) * math.sin(a)]
    vals = [x + y for x in xs for y in ys]
    return round(max(vals) - min(vals) + 1, 9)


def _axes(axes: Sequence[str], angle_deg: float | None) -> list[tuple[str, float]]:
    out = []
    for ax in axes:
        if ax == "u":
            out.append(("u", 0.0 if angle_deg is None else float(angle_deg)))
        elif ax == "v":
            out.append(("v", 90.0))
        else:
            raise ValueError(f"unknown axis {ax!r} (use 'u' and/or 'v')")
    return out


def _white_black() -> tuple[FrameSpec, ...]:
    return (FrameSpec(name="white", kind="white"), FrameSpec(name="black", kind="black"))


def multifreq_set(width: int, height: int, fringes: Sequence[float] = (1, 8, 64),
                  steps: int = 4, axes: Sequence[str] = ("u",), angle_deg: float | None = None,
                  white_black: bool = True, preset: str = "multifreq") -> PatternSet:
    """Temporal hierarchy: level i has ``fringes[i]`` periods across the projector.

    With ``fringes=(1, 5)`` and 3 steps this is the thesis' two-frequency method (eq 7).
    """
    if list(fringes) != sorted(fringes) or fringes[0] > 1:
        raise ValueError("fringes must increase and start with a single fringe (<= 1)")
    frames: list[FrameSpec] = list(_white_black()) if white_black else []
    channels = []
    for ch, ang in _axes(axes, angle_deg):
        ext = extent_for(width, height, ang)
        stages = []
        for lvl, n in enumerate(fringes):
            fr, st = phase_frames(f"{ch}{lvl}", ang, ext / n, default_shifts(steps))
            frames.extend(fr)
            stages.append(st)
        channels.append(Channel(name=ch, angle_deg=ang, stages=tuple(stages)))
    desc = f"{steps}-step, fringes {'-'.join(f'{f:g}' for f in fringes)}, axes {','.join(axes)}"
    return PatternSet(width=width, height=height, frames=tuple(frames),
                      channels=tuple(channels), preset=preset, description=desc)


def crt_set(width: int, height: int, l1: int = 23, l2: int = 27, steps: int = 3,
            axes: Sequence[str] = ("u",), angle_deg: float | None = None,
            white_black: bool = True, preset: str = "crt") -> PatternSet:
    """Number-theoretic (CRT) set: periods ``unit*l1``, ``unit*l2`` with range ``unit*l1*l2``.

    ``unit`` is chosen so the unambiguous range just covers the projector (eqs 20-22).
    """
    if math.gcd(l1, l2) != 1:
        raise ValueError(f"{l1} and {l2} are not relatively prime")
    frames: list[FrameSpec] = list(_white_black()) if white_black else []
    channels = []
    for ch, ang in _axes(axes, angle_deg):
        ext = extent_for(width, height, ang)
        unit = ext / (l1 * l2)
        f1, s1 = phase_frames(f"{ch}a", ang, unit * l1, default_shifts(steps))
        f2, s2 = phase_frames(f"{ch}b", ang, unit * l2, default_shifts(steps))
        frames.extend(f1 + f2)
        st = Stage(kind="crt", sets=(s1.frames, s2.frames), periods=(unit * l1, unit * l2),
                   set_shifts=(s1.shifts, s2.shifts), unit=unit)
        channels.append(Channel(name=ch, angle_deg=ang, stages=(st,)))
    return PatternSet(width=width, height=height, frames=tuple(frames),
                      channels=tuple(channels), preset=preset,
                      description=f"{steps}-step CRT periods {l1} & {l2} units")


def graycode_ps_set(width: int, height: int, period: float = 16, steps: int = 4,
                    axes: Sequence[str] = ("u",), angle_deg: float | None = None,
                    white_black: bool = True, preset: str = "graycode-ps") -> PatternSet:
    """Gray code with cells of half a period, refined by an N-step phase shift.

    Half-period cells keep the coarse error below a quarter period even where a code bit
    is misread at a cell boundary, so the phase refinement never picks the wrong order.
    """
    frames: list[FrameSpec] = list(_white_black()) if white_black else []
    channels = []
    cell = period / 2
    for ch, ang in _axes(axes, angle_deg):
        ext = extent_for(width, height, ang)
        nbits = max(1, math.ceil(math.log2(ext / cell)))
        gf, gs = gray_frames(f"{ch}g", ang, nbits, cell)
        pf, ps_ = phase_frames(f"{ch}p", ang, period, default_shifts(steps))
        frames.extend(gf + pf)
        channels.append(Channel(name=ch, angle_deg=ang, stages=(gs, ps_)))
    return PatternSet(width=width, height=height, frames=tuple(frames),
                      channels=tuple(channels), preset=preset,
                      description=f"Gray code + {steps}-step phase, period {period:g} px")


def graycode_set(width: int, height: int, axes: Sequence[str] = ("u", "v"),
                 white_black: bool = True, preset: str = "graycode") -> PatternSet:
    """Pixel-level Gray code, OpenCV ``GrayCodePattern`` layout (columns then rows)."""
    frames: list[FrameSpec] = []
    channels = []
    for ch, ang in _axes(axes, None):
        ext = width if ch == "u" else height
        nbits = max(1, math.ceil(math.log2(ext)))
        gf, gs = gray_frames(f"{ch}g", ang, nbits, 1.0)
        frames.extend(gf)
        channels.append(Channel(name=ch, angle_deg=ang, stages=(gs,)))
    if white_black:
        frames.extend(_white_black())
    return PatternSet(width=width, height=height, frames=tuple(frames),
                      channels=tuple(channels), preset=preset,
                      description="pixel-level Gray code with inverse frames")


PRESETS = {
    "thesis": lambda w, h, **kw: multifreq_set(w, h, fringes=(1, 5), steps=3,
                                               white_black=False, preset="thesis", **kw),
    "thesis-xy": lambda w, h, **kw: multifreq_set(w, h, fringes=(1, 5), steps=3,
                                                  axes=("u", "v"), preset="thesis-xy", **kw),
    "multifreq": lambda w, h, **kw: multifreq_set(w, h, **kw),
    "multifreq-xy": lambda w, h, **kw: multifreq_set(w, h, axes=("u", "v"),
                                                     preset="multifreq-xy", **kw),
    "crt": lambda w, h, **kw: crt_set(w, h, **kw),
    "graycode-ps": lambda w, h, **kw: graycode_ps_set(w, h, **kw),
    "graycode": lambda w, h, **kw: graycode_set(w, h, **kw),
}


def make_preset(name: str, width: int, height: int, **params) -> PatternSet:
    """Build preset ``name`` for a ``width`` x ``height`` projector."""
    try:
        builder = PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown pattern preset {name!r}; choose from {', '.join(PRESETS)}") from None
    return builder(int(width), int(height), **params)
