"""System stability: repeated plane scans every ``dt`` over ``T`` (thesis 4.2.1, fig. 38).

At each time the scan is compared with the initial scan pixel by pixel (the thesis
compares every measurement with the initial one): the RMS and std of the depth
deviation ``z(t) - z(0)`` over pixels valid in both, plus -- when the expected plane is
known -- the RMS error against it. The thesis reports the deviation staying below 2 % of
the RMS error, i.e. random noise and drift have a negligible effect.

:func:`run_stability` schedules the scans with an injectable clock and sleep, so the
twin runs in virtual time and real hardware in wall-clock time (or an engine can drive
:func:`analyze_stability` with its own timing).
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .plane_z import central_roi, plane_errors

__all__ = ["StabilitySample", "StabilityResult", "analyze_stability", "run_stability"]


@dataclass(frozen=True)
class StabilitySample:
    t_s: float
    n_points: int
    dev_rms: float          # RMS of z(t) - z(0)
    dev_std: float
    dev_mean: float         # drift
    error_rms: float        # RMS error against the expected plane (NaN if unknown)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class StabilityResult:
    samples: list[StabilitySample] = field(default_factory=list)

    def column(self, key: str) -> np.ndarray:
        return np.array([getattr(s, key) for s in self.samples])

    def summary(self) -> dict:
        if len(self.samples) < 2:
            raise ValueError("stability needs at least two scans")
        later = self.samples[1:]
        dev = np.array([s.dev_rms for s in later])
        err = np.array([s.error_rms for s in self.samples])
        out = {"scans": len(self.samples), "duration_s": self.samples[-1].t_s - self.samples[0].t_s,
               "dev_rms_mean": float(dev.mean()), "dev_rms_max": float(dev.max()),
               "drift_max": float(np.abs([s.dev_mean for s in later]).max())}
        if np.isfinite(err).all():
            out["error_rms_mean"] = float(err.mean())
            out["error_rms_change"] = float(err.max() - err.min())
        return out

    def to_dict(self) -> dict:
        return {"summary": self.summary(), "samples": [s.to_dict() for s in self.samples]}


def analyze_stability(times, scans, planes=None, roi: np.ndarray | None = None,
                      min_points: int = 100) -> StabilityResult:
    """``scans``: sequence of ``(points (H, W, 3), valid)``; ``planes``: optional expected
    ``(point, normal)`` per scan (or one for all)."""
    scans = list(scans)
    times = [float(t) for t in times]
    if len(scans) != len(times) or len(scans) < 2:
        raise ValueError(f"stability needs >= 2 scans with one time each, got {len(scans)} "
                         f"scans and {len(times)} times")
    p0, v0 = scans[0]
    z0 = np.where(np.asarray(v0, bool), np.asarray(p0)[..., 2], np.nan)
    if roi is None:
        roi = np.ones(z0.shape, bool)
    if planes is not None and len(planes) == 2 and np.asarray(planes[0]).shape == (3,):
        planes = [planes] * len(scans)
    out = StabilityResult()
    for i, (t, (p, v)) in enumerate(zip(times, scans)):
        P = np.asarray(p)
        if P.shape[:2] != z0.shape:
            raise ValueError(f"scan {i} has a different size")
        vv = np.asarray(v, bool) & roi
        z = np.where(vv, P[..., 2], np.nan)
        both = np.isfinite(z) & np.isfinite(z0)
        n = int(both.sum())
        if n < min_points:
            raise ValueError(f"scan {i}: only {n} pixels valid in both this and the first scan")
        d = (z - z0)[both]
        err = float("nan")
        if planes is not None:
            e = plane_errors(P[vv & np.isfinite(P).all(-1)], *planes[i])
            err = float(np.sqrt(np.mean(e ** 2)))
        out.samples.append(StabilitySample(t_s=t, n_points=n, dev_rms=float(np.sqrt(np.mean(d ** 2))),
                                           dev_std=float(np.std(d)), dev_mean=float(np.mean(d)),
                                           error_rms=err))
    return out


def run_stability(scan: Callable[[float], tuple], interval_s: float, duration_s: float,
                  clock: Callable[[], float] | None = None,
                  sleep: Callable[[float], None] | None = None, roi_fraction: float = 0.5,
                  progress: Callable[[int, int], None] | None = None) -> StabilityResult:
    """Scan every ``interval_s`` for ``duration_s`` (first scan at t = 0).

    ``scan(t) -> (points, valid, plane_or_None)``. ``clock``/``sleep`` default to wall
    time; pass a virtual clock (e.g. for the twin) to run without waiting.
    """
    if not interval_s > 0 or not duration_s >= interval_s:
        raise ValueError("stability needs interval > 0 and duration >= interval")
    clock = clock or _time.monotonic
    sleep = sleep or _time.sleep
    n = int(np.floor(duration_s / interval_s + 1e-9)) + 1
    t0 = clock()
    times, scans, planes = [], [], []
    for k in range(n):
        target = t0 + k * interval_s
        now = clock()
        if target > now:
            sleep(target - now)
        t = clock() - t0
        p, v, pl = scan(t)
        times.append(t)
        scans.append((p, v))
        planes.append(pl)
        if progress:
            progress(k + 1, n)
    roi = central_roi(np.asarray(scans[0][1]).shape, roi_fraction)
    have = all(pl is not None for pl in planes)
    return analyze_stability(times, scans, planes if have else None, roi)
