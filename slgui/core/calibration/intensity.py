"""Intensity calibration: camera-projector response curve and its linearising LUT.

Thesis 3.2.1: project uniform levels from the minimum to the maximum, average a 200 x 200
pixel area at the image centre, and record the camera-projector intensity response
curve; select the range with a one-to-one, linear response; pre-distort patterns with a
look-up table so the captured response is linear; re-measure with the LUT (Figs 24-26:
residual within +-2.5 grey levels). 3.2.2: repeated sweeps over time separate random
noise from accumulating (thermal) drift at the minimum and maximum levels (Figs 27-28).

Data flow: :class:`SweepPlan` (levels, ROI, frames per level) -> its pattern set of
uniform frames -> captures -> :func:`measure_response` -> :class:`ResponseCurve` ->
:func:`analyse_response` -> :class:`IntensityCalibration` (linear segment, linear fit,
gamma fit, saturation / under-sampling diagnosis, :meth:`~IntensityCalibration.lut`) ->
:func:`linearity_residual` on a re-measured curve, :func:`drift_analysis` over time.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from scipy import stats
from scipy.optimize import isotonic_regression, least_squares

from ..patterns.lut import IntensityLUT
from ..patterns.spec import FrameSpec, PatternSet

__all__ = ["SweepPlan", "ResponseCurve", "IntensityCalibration", "LinearityCheck",
           "DriftReport", "measure_response", "analyse_response", "linearity_residual",
           "drift_analysis", "LUT_KINDS", "THESIS_RESIDUAL_TOL"]

LUT_KINDS = ("table", "linear", "gamma")
THESIS_RESIDUAL_TOL = 2.5        # grey levels (thesis Fig 26)


# -- sweep as data ---------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepPlan:
    """Uniform levels to project, the ROI to average and the frames to average per level."""

    levels: tuple[int, ...] = tuple(range(256))
    roi: tuple[int, int] = (200, 200)          # ROI width, height centred in the image
    frames_per_level: int = 1
    bit_depth: int = 8

    def __post_init__(self):
        mx = (1 << self.bit_depth) - 1
        lv = tuple(int(v) for v in self.levels)
        if len(lv) < 3:
            raise ValueError("an intensity sweep needs at least 3 levels")
        if min(lv) < 0 or max(lv) > mx or list(lv) != sorted(set(lv)):
            raise ValueError(f"sweep levels must be distinct, increasing, within 0..{mx}")
        object.__setattr__(self, "levels", lv)
        if self.roi[0] < 1 or self.roi[1] < 1:
            raise ValueError(f"ROI must be at least 1x1 px, got {self.roi}")
        if self.frames_per_level < 1:
            raise ValueError("frames_per_level must be >= 1")

    @classmethod
    def make(cls, lo: int = 0, hi: int = 255, step: int = 1, roi=(200, 200),
             frames_per_level: int = 1, bit_depth: int = 8) -> "SweepPlan":
        if step < 1:
            raise ValueError(f"sweep step must be >= 1, got {step}")
        lv = list(range(int(lo), int(hi) + 1, int(step)))
        if lv and lv[-1] != hi:
            lv.append(int(hi))
        return cls(tuple(lv), (int(roi[0]), int(roi[1])), int(frames_per_level), bit_depth)

    @property
    def max_level(self) -> int:
        return (1 << self.bit_depth) - 1

    @staticmethod
    def frame_name(level: int) -> str:
        return f"lvl{int(level):03d}"

    def pattern_set(self, width: int, height: int, lut: dict | None = None) -> PatternSet:
        """Uniform frames ``lvlNNN`` (command NNN without a LUT; through ``lut`` with one)."""
        mx = self.max_level
        frames = tuple(FrameSpec(name=self.frame_name(v), kind="uniform", level=v / mx)
                       for v in self.levels)
        return PatternSet(width=width, height=height, frames=frames, bit_depth=self.bit_depth,
                          lut=lut, preset="intensity-sweep",
                          description=f"uniform levels {self.levels[0]}..{self.levels[-1]} "
                                      f"({len(self.levels)} frames)")

    def roi_slices(self, shape: tuple[int, int]) -> tuple[slice, slice]:
        return roi_slices(shape, self.roi)

    def to_dict(self) -> dict:
        return {"levels": list(self.levels), "roi": list(self.roi),
                "frames_per_level": self.frames_per_level, "bit_depth": self.bit_depth}


def roi_slices(shape: tuple[int, int], roi: tuple[int, int]) -> tuple[slice, slice]:
    """Centred ``roi = (width, height)`` clipped to an image of ``shape = (H, W)``."""
    h, w = int(shape[0]), int(shape[1])
    rw, rh = min(int(roi[0]), w), min(int(roi[1]), h)
    x0, y0 = (w - rw) // 2, (h - rh) // 2
    return slice(y0, y0 + rh), slice(x0, x0 + rw)


# -- response curve ---------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ResponseCurve:
    levels: np.ndarray               # projected level (command, or LUT input level)
    mean: np.ndarray                 # ROI mean captured grey level, averaged over frames
    spatial_std: np.ndarray          # std of pixels within the ROI
    temporal_std: np.ndarray         # std of the ROI mean over the repeated frames (NaN if 1)
    saturated_fraction: np.ndarray   # share of ROI pixels at the sensor maximum
    sensor_max: float
    projector_max: int = 255

    def to_dict(self) -> dict:
        return {"levels": self.levels.tolist(), "mean": [round(float(v), 4) for v in self.mean],
                "spatial_std": [round(float(v), 4) for v in self.spatial_std],
                "saturated_fraction": [round(float(v), 5) for v in self.saturated_fraction],
                "sensor_max": self.sensor_max, "projector_max": self.projector_max}

    def at(self, level: float) -> float:
        return float(np.interp(level, self.levels, self.mean))


def measure_response(frames_by_level: Mapping[int, Sequence[np.ndarray] | np.ndarray],
                     roi: tuple[int, int] = (200, 200), sensor_max: float | None = None,
                     projector_max: int = 255) -> ResponseCurve:
    """ROI-mean response from ``{level: frame or [frames]}`` (thesis 3.2.1 procedure)."""
    if len(frames_by_level) < 3:
        raise ValueError(f"intensity sweep has {len(frames_by_level)} levels; at least 3 needed")
    levels = sorted(int(k) for k in frames_by_level)
    shape = None
    rows = []
    smax = sensor_max
    for lv in levels:
        fr = frames_by_level[lv]
        fr = [fr] if isinstance(fr, np.ndarray) and fr.ndim == 2 else list(fr)
        if not fr:
            raise ValueError(f"level {lv}: no frames")
        for f in fr:
            a = np.asarray(f)
            if a.ndim != 2:
                raise ValueError(f"level {lv}: frames must be 2-D grey images, got {a.shape}")
            if shape is None:
                shape = a.shape
                if smax is None:
                    smax = 65535.0 if a.dtype == np.uint16 else 255.0
            elif a.shape != shape:
                raise ValueError(f"level {lv}: frame is {a.shape[1]}x{a.shape[0]}, others are "
                                 f"{shape[1]}x{shape[0]}")
        sy, sx = roi_slices(shape, roi)
        stack = np.stack([np.asarray(f, dtype=np.float64)[sy, sx] for f in fr])
        means = stack.reshape(len(fr), -1).mean(axis=1)
        rows.append((stack.mean(), float(stack.std(axis=(1, 2)).mean()),
                     float(means.std(ddof=1)) if len(fr) > 1 else np.nan,
                     float((stack >= smax - 0.5).mean())))
    r = np.asarray(rows, dtype=np.float64)
    return ResponseCurve(levels=np.asarray(levels, dtype=np.float64), mean=r[:, 0],
                         spatial_std=r[:, 1], temporal_std=r[:, 2], saturated_fraction=r[:, 3],
                         sensor_max=float(smax), projector_max=int(projector_max))


# -- analysis -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class IntensityCalibration:
    curve: ResponseCurve
    usable: tuple[float, float]          # levels between the dark floor and saturation
    linear: tuple[float, float]          # largest one-to-one linear segment (levels)
    slope: float                         # linear fit over the linear segment, grey/level
    intercept: float
    linear_max_residual: float           # grey levels, over the linear segment
    linear_tol: float
    gamma: float                         # single-exponent model  c = a + b (x/max)^gamma
    gamma_offset: float
    gamma_gain: float
    gamma_rms: float
    camera_saturation_level: float | None    # first level with clipped camera pixels
    plateau_level: float | None              # response stops rising below camera clipping
    dark_level: float | None                 # response leaves the dark floor here
    noise: float                             # grey levels: ROI-mean noise estimate
    warnings: list[str] = field(default_factory=list)

    def lut(self, kind: str = "table") -> IntensityLUT:
        """LUT that pre-distorts patterns (``table``: measured inverse over the usable range;
        ``linear``: restrict to the linear segment, thesis Figs 24-25; ``gamma``: inverse of
        the fitted exponent over the usable range)."""
        mx = self.curve.projector_max
        bits = int(round(np.log2(mx + 1)))
        lo, hi = self.usable
        if kind == "linear":
            return IntensityLUT(kind="linear", lo=float(self.linear[0]),
                                hi=float(self.linear[1]), bit_depth=bits)
        if kind == "gamma":
            g = self.gamma
            l_lo = mx * (lo / mx) ** g
            l_hi = mx * (hi / mx) ** g
            return IntensityLUT(kind="gamma", gamma=g, lo=float(l_lo), hi=float(l_hi),
                                bit_depth=bits)
        if kind != "table":
            raise ValueError(f"unknown LUT kind {kind!r}; choose from {', '.join(LUT_KINDS)}")
        lv, resp = self._monotone()
        m = (lv >= lo) & (lv <= hi)
        x, y = lv[m], resp[m]
        target = y[0] + (np.arange(mx + 1) / mx) * (y[-1] - y[0])
        table = np.interp(target, y, x)
        table = np.clip(np.maximum.accumulate(table), 0, mx)
        return IntensityLUT(kind="table", table=table, bit_depth=bits)

    def _monotone(self) -> tuple[np.ndarray, np.ndarray]:
        lv = self.curve.levels
        iso = isotonic_regression(self.curve.mean).x
        # strictly increasing so the inverse is single-valued where the response is flat
        return lv, iso + 1e-6 * np.arange(iso.size)

    def to_dict(self) -> dict:
        f = lambda v: None if v is None else round(float(v), 4)   # noqa: E731
        return {"usable": [f(self.usable[0]), f(self.usable[1])],
                "linear_segment": [f(self.linear[0]), f(self.linear[1])],
                "slope": f(self.slope), "intercept": f(self.intercept),
                "linear_max_residual": f(self.linear_max_residual),
                "linear_tol": f(self.linear_tol),
                "gamma": {"gamma": f(self.gamma), "offset": f(self.gamma_offset),
                          "gain": f(self.gamma_gain), "rms": f(self.gamma_rms)},
                "camera_saturation_level": f(self.camera_saturation_level),
                "plateau_level": f(self.plateau_level), "dark_level": f(self.dark_level),
                "noise": f(self.noise), "warnings": list(self.warnings),
                "curve": self.curve.to_dict()}


def _noise(curve: ResponseCurve) -> float:
    """ROI-mean noise: temporal std if repeated, else the residual of a local smooth."""
    t = curve.temporal_std
    if np.isfinite(t).any():
        return float(max(np.nanmedian(t), 0.05))
    y = curve.mean
    if y.size < 5:
        return 0.1
    d2 = y[2:] - 2 * y[1:-1] + y[:-2]           # second difference ~ noise * sqrt(6)
    return float(max(1.4826 * np.median(np.abs(d2)) / np.sqrt(6.0), 0.05))


def _rising_range(x: np.ndarray, iso: np.ndarray, noise: float,
                  rel: float = 0.1) -> tuple[int, int]:
    """Indices where a monotone response starts and stops rising.

    Local slope over a window of ~4 % of the sweep, compared with ``rel`` x the overall
    slope; rises smaller than the noise do not count.
    """
    n = x.size
    rise = iso[-1] - iso[0]
    if rise <= 3 * noise:
        return 0, 0
    ref = rise / (x[-1] - x[0])
    k = max(1, int(round(0.04 * n)))
    fwd = (iso[np.minimum(np.arange(n) + k, n - 1)] - iso) / np.maximum(
        x[np.minimum(np.arange(n) + k, n - 1)] - x, 1e-12)
    bwd = (iso - iso[np.maximum(np.arange(n) - k, 0)]) / np.maximum(
        x - x[np.maximum(np.arange(n) - k, 0)], 1e-12)
    up = np.flatnonzero(fwd[:-1] > rel * ref)
    dn = np.flatnonzero(bwd[1:] > rel * ref) + 1
    if not up.size or not dn.size:
        return 0, 0
    lo, hi = int(up[0]), int(dn[-1])
    flat = max(0.5, 3.0 * noise)
    if lo > 0:      # a floor exists: it ends at the last level still on it
        lo = int(np.flatnonzero(iso <= iso[0] + flat)[-1])
    if hi < n - 1:  # a plateau exists: it starts at the first level on it
        hi = int(np.flatnonzero(iso >= iso[-1] - flat)[0])
    return lo, max(hi, lo)


def _largest_linear_segment(x: np.ndarray, y: np.ndarray, tol: float,
                            min_points: int = 3) -> tuple[int, int]:
    """Indices ``[a, b]`` of the longest (in level range) run fitted by a line within ``tol``."""
    n = x.size
    best = (0, min(min_points, n) - 1)
    best_len = -1.0
    idx = np.arange(n)
    for a in range(n - min_points + 1):
        b = np.arange(a + min_points - 1, n)
        xs, ys = x[a:], y[a:]
        cx, cy = np.cumsum(xs), np.cumsum(ys)
        cxx, cxy = np.cumsum(xs * xs), np.cumsum(xs * ys)
        k = b - a
        m = k + 1.0
        sx, sy, sxx, sxy = cx[k], cy[k], cxx[k], cxy[k]
        den = m * sxx - sx * sx
        slope = np.where(den > 0, (m * sxy - sx * sy) / np.where(den > 0, den, 1), 0.0)
        icpt = (sy - slope * sx) / m
        # residuals of every candidate line over its own window
        inwin = idx[None, a:] <= b[:, None]
        r = np.abs(slope[:, None] * xs[None, :] + icpt[:, None] - ys[None, :])
        worst = np.where(inwin, r, 0.0).max(axis=1)
        good = np.flatnonzero(worst <= tol)
        if good.size:
            j = b[good[-1]]
            length = x[j] - x[a]
            if length > best_len:
                best, best_len = (a, int(j)), length
    return best


def _fit_gamma(x: np.ndarray, y: np.ndarray, mx: float) -> tuple[float, float, float, float]:
    xn = x / mx
    g0 = 2.2
    b0 = (y[-1] - y[0]) / max(xn[-1] ** g0 - xn[0] ** g0, 1e-9)
    a0 = y[0] - b0 * xn[0] ** g0

    def fun(p):
        return p[0] + p[1] * np.power(xn, p[2]) - y

    r = least_squares(fun, [a0, b0, g0], bounds=([-np.inf, 1e-9, 0.05], [np.inf, np.inf, 10.0]))
    a, b, g = r.x
    return float(g), float(a), float(b), float(np.sqrt(np.mean(r.fun ** 2)))


def analyse_response(curve: ResponseCurve, linear_tol: float | None = None,
                     sat_fraction: float = 0.01) -> IntensityCalibration:
    """Usable range, linear segment + fit, gamma fit and diagnosis of a response curve.

    ``linear_tol`` (grey levels) bounds the deviation from a straight line inside the
    linear segment; default ``max(1, 3 x noise)``.
    """
    x, y = curve.levels, curve.mean
    mx = curve.projector_max
    noise = _noise(curve)
    tol = float(linear_tol) if linear_tol is not None else max(1.0, 3.0 * noise)
    warnings: list[str] = []
    iso = isotonic_regression(y).x
    sat = np.flatnonzero(curve.saturated_fraction >= sat_fraction)
    cam_sat = float(x[sat[0]]) if sat.size else None
    # usable: from where the response leaves the dark floor to where it stops rising,
    # judged by the local slope against the overall slope
    bot_i, top_i = _rising_range(x, iso, noise)
    hi_i = top_i if sat.size == 0 else min(top_i, max(int(sat[0]) - 1, 0))
    lo_i = bot_i
    if hi_i - lo_i < 2:
        raise ValueError("intensity response does not rise over the sweep (all dark, all "
                         "saturated or flat): check exposure, aperture and projector power")
    plateau = float(x[top_i]) if top_i < x.size - 1 and (cam_sat is None or x[top_i] < cam_sat) else None
    dark = float(x[bot_i]) if bot_i > 0 else None
    if cam_sat is not None:
        warnings.append(f"camera saturates from projector level {cam_sat:g} "
                        f"(clipped pixels in the ROI): close the aperture or lower the power")
    if plateau is not None:
        warnings.append(f"response stops rising above level {plateau:g} (projector saturation)")
    if dark is not None:
        warnings.append(f"dark zone: no response below level {dark:g}")
    xs, ys = x[lo_i:hi_i + 1], y[lo_i:hi_i + 1]
    a, b = _largest_linear_segment(xs, ys, tol)
    sl, ic, *_ = stats.linregress(xs[a:b + 1], ys[a:b + 1])
    lin_res = float(np.max(np.abs(sl * xs[a:b + 1] + ic - ys[a:b + 1])))
    overall = float((ys[-1] - ys[0]) / (xs[-1] - xs[0]))
    k = max(1, int(round(0.04 * xs.size)))
    local = np.diff(iso[lo_i:hi_i + 1][::k]) / np.diff(xs[::k]) if xs.size > k else np.array([overall])
    steep = float(np.max(local))
    if overall > 1.1 or steep > 1.5:
        warnings.append(f"response slope {overall:.2f} (up to {steep:.2f}) grey levels per "
                        "projector level > 1: projected levels are under-sampled (camera grey "
                        "levels skipped; the camera range is reached before the projector's "
                        "top level): lower the projector power or close the aperture")
    elif overall < 0.5:
        warnings.append(f"response slope {overall:.2f} < 0.5: {1 / overall:.1f} projector levels "
                        "share one camera grey level (raise exposure, aperture or power)")
    if (xs[b] - xs[a]) < 0.5 * (xs[-1] - xs[0]):
        warnings.append(f"linear segment {xs[a]:g}..{xs[b]:g} spans less than half the usable "
                        "range: use the table LUT to linearise")
    g, go, gg, grms = _fit_gamma(xs, ys, mx)
    return IntensityCalibration(
        curve=curve, usable=(float(xs[0]), float(xs[-1])), linear=(float(xs[a]), float(xs[b])),
        slope=float(sl), intercept=float(ic), linear_max_residual=lin_res, linear_tol=tol,
        gamma=g, gamma_offset=go, gamma_gain=gg, gamma_rms=grms,
        camera_saturation_level=cam_sat, plateau_level=plateau, dark_level=dark,
        noise=noise, warnings=warnings)


# -- verification and drift -----------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class LinearityCheck:
    levels: np.ndarray
    residual: np.ndarray           # captured - straight line, grey levels (thesis Fig 26)
    slope: float
    intercept: float
    max_abs: float
    rms: float
    tol: float
    within: tuple[float, float] | None     # widest level range with |residual| <= tol

    @property
    def ok(self) -> bool:
        return self.max_abs <= self.tol

    def to_dict(self) -> dict:
        return {"max_abs_residual": round(self.max_abs, 4), "rms_residual": round(self.rms, 4),
                "slope": round(self.slope, 6), "intercept": round(self.intercept, 4),
                "tol": self.tol, "within_tol": None if self.within is None else list(self.within),
                "levels": self.levels.tolist(),
                "residual": [round(float(v), 4) for v in self.residual]}


def linearity_residual(curve: ResponseCurve, lo: float | None = None, hi: float | None = None,
                       tol: float = THESIS_RESIDUAL_TOL) -> LinearityCheck:
    """Residual of a (LUT-corrected) response from its straight-line fit over ``lo..hi``."""
    x, y = curve.levels, curve.mean
    m = np.ones(x.size, bool)
    if lo is not None:
        m &= x >= lo
    if hi is not None:
        m &= x <= hi
    if m.sum() < 3:
        raise ValueError("linearity check needs at least 3 levels in the chosen range")
    sl, ic, *_ = stats.linregress(x[m], y[m])
    res = y[m] - (sl * x[m] + ic)
    ok = np.abs(res) <= tol
    within = None
    if ok.any():   # widest run of consecutive levels within tolerance
        best, start = (0, -1), None
        for i, v in enumerate(np.append(ok, False)):
            if v and start is None:
                start = i
            elif not v and start is not None:
                if i - 1 - start > best[1] - best[0]:
                    best = (start, i - 1)
                start = None
        within = (float(x[m][best[0]]), float(x[m][best[1]]))
    return LinearityCheck(levels=x[m], residual=res, slope=float(sl), intercept=float(ic),
                          max_abs=float(np.max(np.abs(res))),
                          rms=float(np.sqrt(np.mean(res ** 2))), tol=float(tol), within=within)


@dataclass(frozen=True, eq=False)
class DriftReport:
    times_min: np.ndarray
    levels: tuple[float, ...]
    values: np.ndarray            # (n_levels, n_times) captured grey level
    error: np.ndarray             # minus each level's mean over time (thesis Figs 27-28)
    slope_per_min: np.ndarray     # (n_levels,) linear trend
    p_value: np.ndarray
    random_std: np.ndarray        # std of the detrended error
    peak: np.ndarray              # max |error|
    accumulating: np.ndarray      # bool: trend beyond the random scatter

    def verdicts(self) -> list[str]:
        out = []
        for i, lv in enumerate(self.levels):
            kind = "accumulating drift" if self.accumulating[i] else "random noise only"
            out.append(f"level {lv:g}: +-{self.peak[i]:.2f} grey levels, random std "
                       f"{self.random_std[i]:.2f}, trend {self.slope_per_min[i]:+.4f}/min -> {kind}")
        return out

    def to_dict(self) -> dict:
        return {"times_min": self.times_min.tolist(), "levels": list(self.levels),
                "error": np.round(self.error, 4).tolist(),
                "slope_per_min": self.slope_per_min.tolist(), "p_value": self.p_value.tolist(),
                "random_std": self.random_std.tolist(), "peak": self.peak.tolist(),
                "accumulating": [bool(a) for a in self.accumulating],
                "verdicts": self.verdicts()}


def drift_analysis(times_min: Sequence[float], curves: Sequence[ResponseCurve],
                   levels: Sequence[float] | None = None, alpha: float = 0.01) -> DriftReport:
    """Error at ``levels`` (default: the sweeps' lowest and highest) over repeated sweeps.

    A level drifts (accumulates, e.g. thermally) when its linear trend is significant
    (p < ``alpha``) and the trend over the whole period exceeds twice the random scatter.
    """
    t = np.asarray(times_min, dtype=np.float64)
    if t.size != len(curves):
        raise ValueError(f"{t.size} times for {len(curves)} sweeps")
    if t.size < 3:
        raise ValueError("drift analysis needs at least 3 sweeps over time")
    if np.any(np.diff(t) <= 0):
        raise ValueError("sweep times must increase")
    if levels is None:
        levels = (float(curves[0].levels[0]), float(curves[0].levels[-1]))
    vals = np.array([[c.at(lv) for c in curves] for lv in levels])
    err = vals - vals.mean(axis=1, keepdims=True)
    slope, pv, rstd, peak, acc = [], [], [], [], []
    span = t[-1] - t[0]
    for row in vals:
        lr = stats.linregress(t, row)
        resid = row - (lr.slope * t + lr.intercept)
        s = float(np.std(resid, ddof=2)) if t.size > 3 else float(np.std(resid))
        slope.append(lr.slope)
        pv.append(lr.pvalue if np.isfinite(lr.pvalue) else 1.0)
        rstd.append(s)
        peak.append(float(np.max(np.abs(row - row.mean()))))
        acc.append(bool(pv[-1] < alpha and abs(lr.slope) * span > 2 * s))
    return DriftReport(times_min=t, levels=tuple(float(v) for v in levels), values=vals,
                       error=err, slope_per_min=np.asarray(slope), p_value=np.asarray(pv),
                       random_std=np.asarray(rstd), peak=np.asarray(peak),
                       accumulating=np.asarray(acc))
