"""Per-point 1-sigma depth uncertainty from fringe modulation, intensity noise and geometry.

For an N-step phase set with modulation ``B`` and intensity noise ``sigma`` (DN) the
phase noise is ``sigma_phi = sqrt(2/N) sigma / B`` (the estimator behind eq. 6; for noise
that depends on the level, ``sigma`` is taken at the pixel's mean ``A``: the cosine-
weighted terms cancel over equally spaced shifts). The projector coordinate then scatters
by ``sigma_s = period / (2 pi) * sigma_phi`` (projector pixels, finest phase set) and the
triangulated point by ``|dX/ds| sigma_s`` along the camera ray (plane triangulation,
eqs. 45-48), whose z component is the depth uncertainty.

Noise can be given as a scalar (DN), a per-pixel map, or a callable ``var(mean_dn)``
(e.g. a sensor model's shot + read + quantisation variance). Without any, it is estimated
from the fit residuals of the finest set (needs N >= 4): :func:`noise_from_residuals`.
Averaging ``frames_averaged`` captures per pattern divides the variance accordingly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["UncertaintyMap", "phase_sigma", "depth_uncertainty", "noise_from_residuals",
           "fit_noise_model", "finest_phase_frames"]


def phase_sigma(modulation, sigma, steps: int) -> np.ndarray:
    """``sqrt(2/N) sigma / B`` in radians (NaN where ``B <= 0``)."""
    if int(steps) < 3:
        raise ValueError(f"phase shifting needs N >= 3 steps, got {steps}")
    B = np.asarray(modulation, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = math.sqrt(2.0 / int(steps)) * np.asarray(sigma, np.float64) / B
    return np.where(B > 0, out, np.nan)


@dataclass
class UncertaintyMap:
    sigma_z: np.ndarray        # (H, W) mm, 1-sigma depth (camera z), NaN invalid
    sigma_ray: np.ndarray      # (H, W) mm, along the camera ray
    sigma_s: np.ndarray        # (H, W) projector px
    sigma_phi: np.ndarray      # (H, W) rad
    sensitivity: np.ndarray    # (H, W) mm of depth per projector pixel, |dz/ds|

    def summary(self) -> dict:
        v = self.sigma_z[np.isfinite(self.sigma_z)]
        if v.size == 0:
            return {"n": 0}
        return {"n": int(v.size), "median_mm": float(np.median(v)),
                "p95_mm": float(np.percentile(v, 95)), "max_mm": float(v.max())}


def _sigma_map(noise, mean: np.ndarray) -> np.ndarray:
    if callable(noise):
        var = np.asarray(noise(mean), np.float64)
        if np.any(var < 0):
            raise ValueError("noise model returned a negative variance")
        return np.sqrt(var)
    s = np.asarray(noise, np.float64)
    if s.ndim and s.shape != mean.shape:
        raise ValueError(f"noise map {s.shape} does not match the image {mean.shape}")
    if np.any(s < 0):
        raise ValueError("intensity noise must be >= 0")
    return np.broadcast_to(s, mean.shape)


def finest_phase_frames(ps, name: str) -> tuple[tuple[str, ...], tuple[float, ...]]:
    """Frame names and shifts of the phase set that gives channel ``name`` its value."""
    ch = ps.channel(name)
    if ch is None:
        raise ValueError(f"pattern set has no channel {name!r}")
    last = ch.stages[-1]
    if last.kind == "phase":
        return last.frames, last.shifts
    if last.kind == "heterodyne":
        return last.sets[0], last.set_shifts[0]
    raise ValueError(f"channel {name!r} has no final phase set")


def depth_uncertainty(rig, corr, noise, channel: str | None = None, ps=None,
                      frames_averaged: int = 1, mean=None, frames=None,
                      delta_px: float = 0.5) -> UncertaintyMap:
    """Predicted 1-sigma scatter of every decoded point (plane triangulation).

    ``noise``: intensity noise of one frame in DN (scalar, map, or ``var(mean)``
    callable) evaluated at the mean level ``A`` of the finest phase set: ``mean``, or
    computed from ``frames`` (with ``ps``), or else the correspondence's ``mean`` (the
    white frame when the set has one: an overestimate of ``A`` for a level-dependent
    model). ``ps`` also supplies the channel's period and steps.
    """
    from ..triangulate import triangulate_coordinate

    name = channel or ("u" if "u" in corr.coords else next(iter(corr.coords)))
    if name not in corr.coords:
        raise ValueError(f"channel {name!r} was not decoded")
    if ps is not None:
        from ..compensate.phase_lut import channel_period

        period, steps, _ = channel_period(ps, name)
    else:
        period, steps = corr.period, corr.steps
    if not period > 0 or steps < 3:
        raise ValueError("the correspondence carries no phase-shifted set (period/steps "
                         "unknown): pass the pattern set")
    if int(frames_averaged) < 1:
        raise ValueError("frames_averaged must be >= 1")
    if mean is None and frames is not None:
        if ps is None:
            raise ValueError("the phase mean from frames needs the pattern set")
        names, _ = finest_phase_frames(ps, name)
        missing = [n for n in names if n not in frames]
        if missing:
            raise ValueError(f"missing frame(s) {missing[:3]} of channel {name!r}")
        mean = np.mean([np.asarray(frames[n], np.float64) for n in names], axis=0)
    A = np.asarray(corr.mean if mean is None else mean, np.float64)
    sig = _sigma_map(noise, A) / math.sqrt(int(frames_averaged))
    sphi = phase_sigma(corr.modulation, sig, steps)
    ss = period / (2 * math.pi) * sphi
    s = np.where(corr.valid, corr.coords[name], np.nan).astype(np.float64)
    ang = corr.angles[name]
    Xp = triangulate_coordinate(rig, s + delta_px, ang)
    Xm = triangulate_coordinate(rig, s - delta_px, ang)
    dX = (Xp - Xm) / (2 * delta_px)
    sens_ray = np.linalg.norm(dX, axis=-1)
    sens_z = np.abs(dX[..., 2])
    ok = corr.valid & np.isfinite(sens_ray)
    nan = np.where(ok, 1.0, np.nan)
    return UncertaintyMap(sigma_z=sens_z * ss * nan, sigma_ray=sens_ray * ss * nan,
                          sigma_s=ss * nan, sigma_phi=sphi * nan, sensitivity=sens_z * nan)


def noise_from_residuals(frames, shifts) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel intensity noise (DN) and mean from an N-step set's fit residuals (N >= 4).

    The least-squares sinusoid ``A + B cos(phi + d_k)`` leaves ``N - 3`` degrees of
    freedom: ``sigma^2 = RSS / (N - 3)``. Harmonics of a non-linear projector response
    also leave residuals, so estimate the noise with a linearised projector (intensity
    LUT) or a linear test pattern.
    """
    d = np.asarray(shifts, np.float64)
    if d.size < 4 or len(frames) != d.size:
        raise ValueError("noise from residuals needs an N-step set with N >= 4 frames")
    I = np.stack([np.asarray(f, np.float64) for f in frames])
    n = d.size
    A = I.mean(0)
    C = np.tensordot(np.cos(d), I, 1) * (2 / n)     # B cos(phi)
    S = np.tensordot(np.sin(d), I, 1) * (2 / n)     # -B sin(phi)
    model = A[None] + C[None] * np.cos(d)[:, None, None] + S[None] * np.sin(d)[:, None, None]
    rss = ((I - model) ** 2).sum(0)
    return np.sqrt(rss / (n - 3)), A


def fit_noise_model(mean, sigma, mask=None, bins: int = 32):
    """Fit ``var = read_var + gain_dn * mean`` (shot + read noise) to noise samples.

    Returns a callable ``var(mean)`` usable as ``depth_uncertainty(noise=...)`` and its
    coefficients. Samples are binned by mean level and the bin medians fitted.
    """
    m = np.asarray(mean, np.float64).ravel()
    v = np.asarray(sigma, np.float64).ravel() ** 2
    ok = np.isfinite(m) & np.isfinite(v)
    if mask is not None:
        ok &= np.asarray(mask, bool).ravel()
    m, v = m[ok], v[ok]
    if m.size < 10 * bins:
        raise ValueError(f"{m.size} noise samples are too few for the noise model")
    edges = np.quantile(m, np.linspace(0, 1, bins + 1))
    idx = np.clip(np.searchsorted(edges, m, side="right") - 1, 0, bins - 1)
    xm = np.array([np.median(m[idx == b]) for b in range(bins) if np.any(idx == b)])
    # the median of chi-square samples sits below their mean; use the mean per bin
    ym = np.array([np.mean(v[idx == b]) for b in range(bins) if np.any(idx == b)])
    A = np.column_stack([np.ones_like(xm), xm])
    (c0, c1), *_ = np.linalg.lstsq(A, ym, rcond=None)
    c0, c1 = max(c0, 0.0), max(c1, 0.0)

    def var(level):
        return c0 + c1 * np.maximum(np.asarray(level, np.float64), 0.0)

    return var, (float(c0), float(c1))
