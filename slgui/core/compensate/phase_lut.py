"""Phase-error look-up table (thesis 4.3.1): measured -> ideal phase on a flat target.

A non-linear camera-projector response (gamma, a non-sinusoidal fringe profile) makes the
N-step phase deviate from the true phase by a periodic function of the phase itself; on a
reconstructed plane it shows as ripples with the fringe's period (thesis fig. 43). The
LUT stores that error, ``e(phi)`` in fractions of a period, per decoded channel, as a
function of the *measured* wrapped phase ``phi = 2 pi frac(s / period)`` of the channel's
finest phase set (``s`` the absolute coordinate, projector pixels). Correction:
``s' = s - period * e(phi(s))``.

Building it (on a flat target) needs the ideal coordinate of every pixel:

* ``ideal="plane"`` with a rig: triangulate, fit a plane (the ripple averages out over
  many fringes), intersect the camera rays with the plane and project them into the
  projector -- exact for any lens distortion;
* ``ideal="poly"``: a smooth polynomial surface fitted to the measured coordinate over
  the camera image (no calibration needed; the ripple's spatial frequency is far above
  the polynomial's);
* an explicit map per channel (e.g. the twin's ground truth).

The error is the mean of ``(s - s_ideal) / period`` in phase bins (outliers beyond 5 MAD
dropped), periodically interpolated. The table applies to scans with the same channel,
fringe angle, finest period and step count; other channels pass through untouched.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["ChannelLUT", "PhaseErrorLUT", "build_phase_lut", "channel_period",
           "ideal_from_plane", "ideal_from_poly", "FORMAT"]

FORMAT = "slgui-phase-lut"


def channel_period(ps, name: str) -> tuple[float, int, float]:
    """``(period, steps, angle_deg)`` of the phase set that gives channel ``name`` its value."""
    ch = ps.channel(name)
    if ch is None:
        raise ValueError(f"pattern set has no channel {name!r}")
    last = ch.stages[-1]
    if last.kind == "phase":
        return float(last.period), len(last.frames), float(ch.angle_deg)
    if last.kind == "heterodyne":
        return float(last.periods[0]), len(last.sets[0]), float(ch.angle_deg)
    raise ValueError(f"channel {name!r} ends in a {last.kind} stage: a phase-error LUT needs "
                     "a phase-shifted final refinement (phase or heterodyne)")


@dataclass(frozen=True)
class ChannelLUT:
    period: float
    steps: int
    angle_deg: float
    error: np.ndarray          # (nbins,) mean error in periods at bin centres
    counts: np.ndarray         # samples per bin

    @property
    def nbins(self) -> int:
        return int(self.error.size)

    def error_at(self, frac: np.ndarray) -> np.ndarray:
        """Periodic linear interpolation of the error at fractional phases ``[0, 1)``."""
        n = self.nbins
        x = np.asarray(frac, dtype=np.float64) * n - 0.5
        x = np.where(np.isfinite(x), x, 0.0)
        i0 = np.floor(x)
        t = x - i0
        i0 = i0.astype(np.int64) % n
        i1 = (i0 + 1) % n
        return (1 - t) * self.error[i0] + t * self.error[i1]

    def correct(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s)
        frac = np.mod(s.astype(np.float64) / self.period, 1.0)
        out = s.astype(np.float64) - self.period * self.error_at(frac)   # NaN stays NaN
        return out.astype(s.dtype if s.dtype.kind == "f" else np.float64)

    def matches(self, period: float, steps: int, angle_deg: float) -> bool:
        return (abs(period - self.period) <= 1e-4 * self.period and int(steps) == self.steps
                and abs(angle_deg - self.angle_deg) < 1e-6)

    @property
    def peak_to_peak_px(self) -> float:
        return float(np.ptp(self.error) * self.period)


@dataclass(frozen=True)
class PhaseErrorLUT:
    """Per-channel phase-error tables; a pipeline correction (``apply_correspondence``)."""

    channels: dict = field(default_factory=dict)     # name -> ChannelLUT

    def correct(self, name: str, s: np.ndarray) -> np.ndarray:
        if name not in self.channels:
            raise ValueError(f"no phase-error table for channel {name!r}")
        return self.channels[name].correct(s)

    def matching(self, corr) -> list[str]:
        """Channels of ``corr`` this table applies to (same period, steps and angle)."""
        periods = getattr(corr, "periods", None) or {}
        steps = getattr(corr, "channel_steps", None) or {}
        out = []
        for name, lut in self.channels.items():
            if name not in corr.coords:
                continue
            p = periods.get(name, corr.period if len(corr.coords) == 1 or not periods else None)
            n = steps.get(name, corr.steps)
            if p is None:
                continue
            if lut.matches(p, n, corr.angles.get(name, math.nan)):
                out.append(name)
        return out

    def apply_correspondence(self, corr, rig=None):
        """A copy of ``corr`` with matching channels corrected (pipeline hook)."""
        names = self.matching(corr)
        if not names:
            return corr
        coords = dict(corr.coords)
        for n in names:
            coords[n] = self.channels[n].correct(coords[n]).astype(np.float32)
        return replace(corr, coords=coords)

    def apply_with_pattern_set(self, corr, ps):
        """Correct every channel whose period/steps/angle in ``ps`` match the table."""
        coords = dict(corr.coords)
        for name, lut in self.channels.items():
            if name in coords and ps.channel(name) is not None:
                p, n, a = channel_period(ps, name)
                if lut.matches(p, n, a):
                    coords[name] = lut.correct(coords[name]).astype(np.float32)
        return replace(corr, coords=coords)

    def to_dict(self) -> dict:
        return {"format": FORMAT, "version": 1, "channels": {
            n: {"period": c.period, "steps": c.steps, "angle_deg": c.angle_deg,
                "error": np.round(c.error, 8).tolist(), "counts": c.counts.astype(int).tolist()}
            for n, c in self.channels.items()}}

    @classmethod
    def from_dict(cls, d: dict) -> "PhaseErrorLUT":
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise ValueError(f"not a phase-error LUT (format must be {FORMAT!r})")
        try:
            chans = {n: ChannelLUT(period=float(c["period"]), steps=int(c["steps"]),
                                   angle_deg=float(c["angle_deg"]),
                                   error=np.asarray(c["error"], float),
                                   counts=np.asarray(c.get("counts", []), float))
                     for n, c in d["channels"].items()}
        except KeyError as e:
            raise ValueError(f"phase-error LUT: missing key {e.args[0]!r}") from None
        for n, c in chans.items():
            if c.error.ndim != 1 or c.error.size < 8 or not np.isfinite(c.error).all():
                raise ValueError(f"phase-error LUT channel {n!r}: bad error table")
        return cls(channels=chans)


def ideal_from_poly(s: np.ndarray, mask: np.ndarray, degree: int = 4) -> np.ndarray:
    """Smooth polynomial surface in camera pixel coordinates fitted to ``s`` (2 passes)."""
    h, w = s.shape
    yy, xx = np.mgrid[0:h, 0:w]
    x = (xx - (w - 1) / 2) / (w / 2)
    y = (yy - (h - 1) / 2) / (h / 2)
    terms = [(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)]
    m = mask & np.isfinite(s)
    if m.sum() < 4 * len(terms):
        raise ValueError(f"flat target: {int(m.sum())} valid pixels are too few for the "
                         f"degree-{degree} ideal surface")
    A = np.stack([x[m] ** i * y[m] ** j for i, j in terms], axis=1)
    b = s[m].astype(np.float64)
    keep = np.ones(len(b), bool)
    for _ in range(2):
        coef, *_ = np.linalg.lstsq(A[keep], b[keep], rcond=None)
        r = A @ coef - b
        sig = 1.4826 * np.median(np.abs(r[keep])) + 1e-12
        keep = np.abs(r) < 6 * sig
    full = np.stack([x.ravel() ** i * y.ravel() ** j for i, j in terms], axis=1) @ coef
    return full.reshape(h, w)


def ideal_from_plane(rig, corr, name: str, exclude_fraction: float = 0.01) -> np.ndarray:
    """Ideal coordinate of channel ``name``: rays hit the fitted plane, projected (exact)."""
    from ..evaluate.fit import fit_plane
    from ..triangulate import triangulate

    pm = triangulate(rig, corr, channel=name)
    pts = pm.points[pm.valid]
    if len(pts) < 100:
        raise ValueError(f"flat target: only {len(pts)} triangulated points")
    pl = fit_plane(pts, exclude_fraction=exclude_fraction)
    rays = rig.camera.pixel_rays
    d = np.concatenate([rays, np.ones(rays.shape[:-1] + (1,))], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -pl.d / (d @ pl.normal)
    X = t[..., None] * d
    uv = rig.projector.project(rig.to_projector(X))
    a = math.radians(corr.angles[name])
    return math.cos(a) * uv[..., 0] + math.sin(a) * uv[..., 1]


def build_phase_lut(ps, corr, ideal="poly", rig=None, mask=None, nbins: int = 128,
                    degree: int = 4, min_count: int = 20,
                    channels: tuple[str, ...] | None = None) -> PhaseErrorLUT:
    """Phase-error LUT from a decoded flat target (thesis 4.3.1).

    ``ideal``: ``"plane"`` (needs ``rig``), ``"poly"``, or ``{channel: ideal map}``.
    ``mask`` restricts the pixels used (default: ``corr.valid``).
    """
    if nbins < 8:
        raise ValueError(f"nbins must be >= 8, got {nbins}")
    names = list(channels or corr.coords.keys())
    out = {}
    for name in names:
        if name not in corr.coords:
            raise ValueError(f"channel {name!r} was not decoded")
        period, steps, angle = channel_period(ps, name)
        s = corr.coords[name].astype(np.float64)
        m = corr.channel_valid.get(name, corr.valid) if hasattr(corr, "channel_valid") else corr.valid
        m = m & np.isfinite(s)
        if mask is not None:
            m = m & np.asarray(mask, bool)
        if isinstance(ideal, dict):
            if name not in ideal:
                raise ValueError(f"no ideal map for channel {name!r}")
            ref = np.asarray(ideal[name], np.float64)
            if ref.shape != s.shape:
                raise ValueError(f"ideal map for {name!r} has shape {ref.shape}, not {s.shape}")
        elif ideal == "plane":
            if rig is None:
                raise ValueError("ideal='plane' needs the rig calibration")
            ref = ideal_from_plane(rig, corr, name)
        elif ideal == "poly":
            ref = ideal_from_poly(s, m, degree)
        else:
            raise ValueError(f"unknown ideal {ideal!r} (use 'plane', 'poly' or a dict of maps)")
        m &= np.isfinite(ref)
        e = (s[m] - ref[m]) / period
        frac = np.mod(s[m] / period, 1.0)
        if e.size < nbins * min_count:
            raise ValueError(f"flat target: {e.size} valid pixels on channel {name!r} are too "
                             f"few for {nbins} phase bins x {min_count}")
        med = np.median(e)
        mad = 1.4826 * np.median(np.abs(e - med)) + 1e-12
        ok = np.abs(e - med) < 5 * mad
        e, frac = e[ok], frac[ok]
        idx = np.minimum((frac * nbins).astype(np.int64), nbins - 1)
        cnt = np.bincount(idx, minlength=nbins).astype(np.float64)
        tot = np.bincount(idx, weights=e, minlength=nbins)
        good = cnt >= min_count
        if good.sum() < 0.9 * nbins:
            raise ValueError(f"flat target covers only {int(good.sum())} of {nbins} phase bins "
                             f"on channel {name!r}: it must span several fringes")
        err = np.full(nbins, np.nan)
        err[good] = tot[good] / cnt[good]
        if not good.all():
            xs = np.arange(nbins)
            xg = xs[good]
            err[~good] = np.interp(xs[~good], np.r_[xg - nbins, xg, xg + nbins],
                                   np.r_[err[good], err[good], err[good]])
        # the table corrects the periodic part; a constant offset is a calibration matter
        err -= err.mean()
        out[name] = ChannelLUT(period=period, steps=steps, angle_deg=angle, error=err,
                               counts=cnt)
    return PhaseErrorLUT(channels=out)
