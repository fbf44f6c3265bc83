"""Decode captured frames of a :class:`PatternSet` into camera -> projector correspondence.

For every channel of the set (``u`` = projector column, ``v`` = row, or an angled
coordinate) the decoding chain of its manifest is run: the first stage gives an absolute
coordinate (single fringe, beat, CRT eqs. 20-22, or Gray code), each further phase stage
refines it (eq. 7 generalised to any hierarchy). Pixels are masked, never emitted wrong:

``saturated``       any frame of the channel at the sensor's maximum
``shadow``          white - black (or mean intensity) below the shadow threshold
``low_modulation``  modulation of the finest phase set below the limits
``unwrap_failed``   a refinement residual beyond tolerance, CRT fractions disagreeing,
                    an unreliable Gray bit, or an isolated fringe-order outlier
``out_of_range``    a coordinate outside the projector
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .patterns.spec import Channel, PatternSet, Stage
from .phase.nstep import TWO_PI, WrappedPhase, wrapped_phase
from .unwrap.crt import crt_unwrap
from .unwrap.graycode import decode_gray
from .unwrap.spatial import order_outliers
from .unwrap.temporal import absolute_single, beat_phase, fraction, refine

__all__ = ["DecodeOptions", "Correspondence", "decode", "frames_as_dict", "MASK_NAMES"]

MASK_NAMES = ("saturated", "shadow", "low_modulation", "unwrap_failed", "out_of_range")


@dataclass(frozen=True)
class DecodeOptions:
    """Thresholds in grey levels of an 8-bit sensor; scaled to the frames' bit depth."""

    min_modulation: float = 4.0          # B below this is noise
    min_contrast_ratio: float = 0.04     # B / A below this is unusable (ambient washout)
    shadow_threshold: float = 12.0       # white - black, or A when there are no white/black
    gray_min_contrast: float = 4.0       # |pattern - inverse| of a reliable Gray bit
    gray_max_unreliable: int = 1         # boundary pixels: one ambiguous bit = +-1 cell
    sensor_bits: int | None = None       # default: 8 for uint8, 16 for uint16 (set 10/12!)
    saturation_level: float | None = None  # default: the sensor maximum
    refine_tol: float = 0.35             # coarse error allowed, in periods of the finer set
    crt_tol: float = 0.35                # CRT fraction disagreement allowed, in units
    spatial_check: bool = True
    channels: tuple[str, ...] | None = None   # decode only these (default: all)

    def scale(self, sensor_max: float) -> float:
        return sensor_max / 255.0


@dataclass
class Correspondence:
    """Per camera pixel: absolute projector coordinate(s), validity and quality."""

    coords: dict[str, np.ndarray]        # channel -> float32 (H, W), NaN where invalid
    angles: dict[str, float]
    valid: np.ndarray                    # bool (H, W): every decoded channel valid
    channel_valid: dict[str, np.ndarray]
    quality: np.ndarray                  # float32: modulation (grey levels) of finest set
    modulation: np.ndarray
    mean: np.ndarray                     # float32 texture (white frame or mean intensity)
    masks: dict[str, np.ndarray] = field(default_factory=dict)
    projector_size: tuple[int, int] = (0, 0)
    sensor_max: float = 255.0
    steps: int = 0                       # N of the finest phase set of the first channel
    period: float = 0.0                  # its period (px)
    periods: dict[str, float] = field(default_factory=dict)     # finest period per channel
    channel_steps: dict[str, int] = field(default_factory=dict)  # its N per channel

    @property
    def u(self) -> np.ndarray | None:
        return self.coords.get("u")

    @property
    def v(self) -> np.ndarray | None:
        return self.coords.get("v")

    @property
    def shape(self) -> tuple[int, int]:
        return self.valid.shape

    @property
    def coverage(self) -> float:
        return float(self.valid.mean())


def frames_as_dict(ps: PatternSet, frames) -> dict[str, np.ndarray]:
    """Accept ``{name: frame}`` or a sequence in the set's frame order; validate shapes."""
    if isinstance(frames, Mapping):
        d = dict(frames)
    else:
        seq = list(frames)
        if len(seq) != len(ps.frames):
            raise ValueError(f"pattern set has {len(ps.frames)} frames but {len(seq)} were given")
        d = dict(zip(ps.names, seq))
    shape = None
    for name, img in d.items():
        a = np.asarray(img)
        if a.ndim != 2:
            raise ValueError(f"frame {name!r} must be a 2-D grey image, got shape {a.shape}")
        if shape is None:
            shape = a.shape
        elif a.shape != shape:
            raise ValueError(f"frame {name!r} is {a.shape[1]}x{a.shape[0]}, others are "
                             f"{shape[1]}x{shape[0]}")
        d[name] = a
    return d


def _need(frames: dict, names: Sequence[str]) -> list[np.ndarray]:
    missing = [n for n in names if n not in frames]
    if missing:
        raise ValueError(f"missing frame(s): {', '.join(missing[:4])}"
                         + (" ..." if len(missing) > 4 else ""))
    return [frames[n] for n in names]


def _sensor_max(sample: np.ndarray, opts: DecodeOptions) -> float:
    if opts.sensor_bits is not None:
        return float((1 << opts.sensor_bits) - 1)
    if sample.dtype == np.uint8:
        return 255.0
    if sample.dtype == np.uint16:
        return 65535.0
    return float(np.nanmax(sample)) if sample.size else 1.0


class _ChannelDecoder:
    def __init__(self, ps: PatternSet, ch: Channel, frames: dict, opts: DecodeOptions,
                 sensor_max: float):
        self.ps, self.ch, self.frames, self.opts = ps, ch, frames, opts
        self.smax = sensor_max
        self.extent = ps.extent(ch.angle_deg)
        self.origin = ps.s_origin(ch.angle_deg)
        self.finest: WrappedPhase | None = None
        self.finest_steps = 0
        self.finest_period = 0.0
        self.sat_level = opts.saturation_level if opts.saturation_level is not None else sensor_max
        shape = next(iter(frames.values())).shape
        self.failed = np.zeros(shape, bool)
        self.saturated = np.zeros(shape, bool)
        self.gray_contrast: np.ndarray | None = None
        self.last_period = np.inf

    def _phase(self, names, shifts) -> WrappedPhase:
        imgs = _need(self.frames, names)
        wp = wrapped_phase(imgs, shifts)
        self.saturated |= wp.max_value >= self.sat_level
        return wp

    def _absolute(self, phase: np.ndarray, period: float) -> np.ndarray:
        if period < self.extent - 1e-6:
            raise ValueError(
                f"channel {self.ch.name!r}: first stage period {period:g} px is shorter than "
                f"the projector extent {self.extent:g} px; the coordinate would be ambiguous")
        s = fraction(phase, period)
        if self.origin:
            s = np.mod(s - np.float32(self.origin), np.float32(period))
            return absolute_single(s * np.float32(TWO_PI / period), period, self.extent) + np.float32(self.origin)
        return absolute_single(phase, period, self.extent)

    def _refine(self, s, phase, period):
        # the residual |s - s_prev| is the coarse estimate's error; beyond refine_tol of this
        # period the fringe order is in doubt. A Gray-code estimate is legitimately off by
        # up to half a cell, so the allowance grows by that much after one.
        tol = max(self.opts.refine_tol, self.coarse_err / period + 0.1)
        self.coarse_err = 0.0
        s, f = refine(s, phase, period, tol)
        self.failed |= f
        self.last_period = period
        return s

    def _track(self, wp: WrappedPhase, steps: int, period: float):
        if period <= (self.finest_period or np.inf):
            self.finest, self.finest_steps, self.finest_period = wp, steps, period

    def run(self) -> np.ndarray:
        s = None
        self.gray_failed = None
        self.coarse_err = 0.0
        for st in self.ch.stages:
            s = self._stage(st, s)
        if self.gray_failed is not None and self.ch.stages[-1].kind == "gray":
            # an unreliable bit matters only when the code is the final coordinate; before a
            # phase refinement a misread boundary bit moves the estimate by one cell, which
            # the half-period cells absorb (and the refinement residual still checks)
            self.failed |= self.gray_failed
        return s

    def _stage(self, st: Stage, s):
        o = self.opts
        if st.kind == "phase":
            wp = self._phase(st.frames, st.shifts)
            self._track(wp, len(st.frames), st.period)
            if s is None:
                self.last_period = st.period
                return self._absolute(wp.phase, st.period)
            return self._refine(s, wp.phase, st.period)
        if st.kind == "heterodyne":
            (p1, p2) = st.periods
            w1 = self._phase(st.sets[0], st.set_shifts[0])
            w2 = self._phase(st.sets[1], st.set_shifts[1])
            peq = st.resolved_period
            beat = beat_phase(w1.phase, w2.phase)
            if s is None:
                s = self._absolute(beat, peq)
                self.last_period = peq
            else:
                s = self._refine(s, beat, peq)
            s = self._refine(s, w2.phase, p2)
            s = self._refine(s, w1.phase, p1)
            self._track(w2, len(st.sets[1]), p2)
            self._track(w1, len(st.sets[0]), p1)
            return s
        if st.kind == "crt":
            if s is not None:
                raise ValueError("a CRT stage must come first in its channel")
            w1 = self._phase(st.sets[0], st.set_shifts[0])
            w2 = self._phase(st.sets[1], st.set_shifts[1])
            l1, l2 = (int(round(p / st.unit)) for p in st.periods)
            p1, p2 = (self._origin_phase(w.phase, p) for w, p in ((w1, st.periods[0]), (w2, st.periods[1])))
            x, f = crt_unwrap(p1, p2, l1, l2, st.unit, o.crt_tol)
            rng = st.resolved_period
            wrap_at = np.float32((self.extent - 1 + rng) / 2)
            x = np.where(x > wrap_at, x - np.float32(rng), x) + np.float32(self.origin)
            self.failed |= f
            self._track(w1, len(st.sets[0]), st.periods[0])
            self.last_period = min(st.periods)
            return x
        if st.kind == "gray":
            if s is not None:
                raise ValueError("a Gray-code stage must come first in its channel")
            imgs = _need(self.frames, st.frames)
            thr = None
            if not st.inverse:
                white, black = self.ps.find("white"), self.ps.find("black")
                if white is None or black is None:
                    raise ValueError("Gray code without inverse frames needs white and black frames")
                w_, b_ = _need(self.frames, [white.name, black.name])
                thr = (w_.astype(np.float32) + b_.astype(np.float32)) / 2
            code, f, contrast = decode_gray(imgs, st.nbits, st.inverse, thr,
                                            o.gray_min_contrast * self.smax / 255.0,
                                            o.gray_max_unreliable)
            self.gray_failed = f
            self.gray_contrast = contrast
            self.coarse_err = st.cell / 2
            self.last_period = st.cell
            return (code.astype(np.float32) * np.float32(st.cell) + np.float32((st.cell - 1) / 2)
                    + np.float32(self.origin))
        raise ValueError(f"unknown stage kind {st.kind!r}")

    def _origin_phase(self, phase, period):
        if not self.origin:
            return phase
        s = np.mod(fraction(phase, period) - np.float32(self.origin), np.float32(period))
        return s * np.float32(TWO_PI / period)


def decode(ps: PatternSet, frames, options: DecodeOptions | None = None) -> Correspondence:
    """Decode ``frames`` (``{name: image}`` or a list in set order) of pattern set ``ps``."""
    opts = options or DecodeOptions()
    if not ps.channels:
        raise ValueError("pattern set has no decodable channels")
    fr = frames_as_dict(ps, frames)
    if not fr:
        raise ValueError("no frames given")
    chans = [c for c in ps.channels if opts.channels is None or c.name in opts.channels]
    if not chans:
        raise ValueError(f"none of the requested channels {opts.channels} is in the pattern set")
    sample = next(iter(fr.values()))
    smax = _sensor_max(sample, opts)
    scale = smax / 255.0
    shape = sample.shape

    white, black = ps.find("white"), ps.find("black")
    wb = None
    if white is not None and black is not None and white.name in fr and black.name in fr:
        wb = (fr[white.name].astype(np.float32), fr[black.name].astype(np.float32))

    masks = {n: np.zeros(shape, bool) for n in MASK_NAMES}
    coords, angles, chan_valid = {}, {}, {}
    periods, chan_steps = {}, {}
    quality = np.full(shape, np.inf, np.float32)
    modulation = None
    mean = None
    steps = 0
    period = 0.0
    for ch in chans:
        dec = _ChannelDecoder(ps, ch, fr, opts, smax)
        s = dec.run()
        bad_sat = dec.saturated
        if dec.finest is not None:
            A, B = dec.finest.mean, dec.finest.modulation
            low = (B < opts.min_modulation * scale) | (B < opts.min_contrast_ratio * A)
            q = B
            if modulation is None:
                modulation, steps, period = B, dec.finest_steps, dec.finest_period
            if mean is None:
                mean = A
        else:
            low = np.zeros(shape, bool)
            q = dec.gray_contrast if dec.gray_contrast is not None else np.zeros(shape, np.float32)
        if wb is not None:
            shadow = (wb[0] - wb[1]) < opts.shadow_threshold * scale
        elif dec.finest is not None:
            shadow = dec.finest.mean < opts.shadow_threshold * scale
        else:
            shadow = np.zeros(shape, bool)
        lo = ps.s_origin(ch.angle_deg) - 0.5
        hi = lo + ps.extent(ch.angle_deg)
        with np.errstate(invalid="ignore"):
            oor = ~((s >= lo) & (s <= hi))
        failed = dec.failed.copy()
        ok = ~(bad_sat | shadow | low | failed | oor)
        if opts.spatial_check and ch.stages[-1].kind in ("phase", "heterodyne") and len(ch.stages) > 1:
            out = order_outliers(s, ok, dec.last_period)
            failed |= out
            ok &= ~out
        masks["saturated"] |= bad_sat
        masks["shadow"] |= shadow
        masks["low_modulation"] |= low & ~shadow
        masks["unwrap_failed"] |= failed & ~(shadow | low | bad_sat)
        masks["out_of_range"] |= oor & ~(shadow | low | bad_sat | failed)
        coords[ch.name] = np.where(ok, s, np.nan).astype(np.float32)
        angles[ch.name] = ch.angle_deg
        if dec.finest is not None:
            periods[ch.name], chan_steps[ch.name] = dec.finest_period, dec.finest_steps
        chan_valid[ch.name] = ok
        np.minimum(quality, q.astype(np.float32), out=quality)

    valid = np.logical_and.reduce([chan_valid[c.name] for c in chans])
    if wb is not None:
        mean = wb[0]
    if mean is None:
        mean = np.zeros(shape, np.float32)
    if modulation is None:
        modulation = np.zeros(shape, np.float32)
    quality[~np.isfinite(quality)] = 0
    return Correspondence(coords=coords, angles=angles, valid=valid, channel_valid=chan_valid,
                          quality=quality, modulation=modulation, mean=mean.astype(np.float32),
                          masks=masks, projector_size=(ps.width, ps.height), sensor_max=smax,
                          steps=steps, period=period, periods=periods, channel_steps=chan_steps)
