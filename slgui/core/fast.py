"""Fused single-pass decode + unwrap + triangulate for multi-frequency phase sets (numba).

The general path (``slgui.core.decode`` + ``slgui.core.triangulate``) builds many full-size
temporaries; for the live/high-rate case (thesis ch. 5: a 160 fps camera delivers a
six-frame scan every 37.5 ms) this kernel does everything per pixel in one parallel pass:
N-step wrapped phase of every level (eq. 6), hierarchical unwrapping (eq. 7 generalised)
with the same tolerance rule as the general decoder, modulation/shadow/saturation masks
and the ray-plane intersection with precomputed undistorted camera rays.

Eligible sets: one channel at angle 0 (``u``) made of phase stages only, same N for every
level, projector without distortion (the thesis' linear projector model). ``fast_scan``
raises ``ValueError`` otherwise; callers fall back to the general path.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from .decode import DecodeOptions, frames_as_dict
from .patterns.spec import PatternSet
from .rig import Rig

__all__ = ["FastScan", "fast_scan", "fast_eligible", "fast_atan2"]

_TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, fastmath=True, inline="always")
def fast_atan2(y, x):
    """Branch-free float32 atan2 in [-pi, pi], |error| < 2e-6 rad (odd minimax polynomial).

    Written with selects only so the row loops below vectorise."""
    ax = abs(x)
    ay = abs(y)
    mx = max(ax, ay)
    mn = min(ax, ay)
    a = mn / (mx + np.float32(1e-30))
    s = a * a
    r = ((((np.float32(-0.0117212) * s + np.float32(0.05265332)) * s - np.float32(0.11643287)) * s
          + np.float32(0.19354346)) * s - np.float32(0.33262347)) * s * a + np.float32(0.99997726) * a
    r = np.float32(1.5707964) - r if ay > ax else r
    r = np.float32(3.1415927) - r if x < 0 else r
    r = -r if y < 0 else r
    return r


@nb.njit(parallel=True, cache=True, fastmath=True)
def _kernel(frames, white, black, use_wb, periods, sin_t, cos_t, extent, rays, R, T,
            fx, skew, cx, min_mod, min_ratio, shadow_thr, sat, tol,
            points, u_out, mod_out, mean_out, valid_out):
    """One image row per task; every inner loop runs over the row's pixels with selects
    only (no branches), so LLVM vectorises it."""
    K, H, W = frames.shape
    N = sin_t.shape[0]
    L = periods.shape[0]
    two_pi = np.float32(_TWO_PI)
    r00 = np.float32(R[0, 0]); r01 = np.float32(R[0, 1]); r02 = np.float32(R[0, 2])
    r10 = np.float32(R[1, 0]); r11 = np.float32(R[1, 1]); r12 = np.float32(R[1, 2])
    r20 = np.float32(R[2, 0]); r21 = np.float32(R[2, 1]); r22 = np.float32(R[2, 2])
    t0 = np.float32(T[0]); t1 = np.float32(T[1]); t2 = np.float32(T[2])
    fx_ = np.float32(fx); sk_ = np.float32(skew); cx_ = np.float32(cx)
    b_scale = np.float32(2.0 / N)
    a_scale = np.float32(1.0 / N)
    lo = np.float32(-0.5)
    hi = np.float32(extent - 0.5)
    nan = np.float32(np.nan)
    for i in nb.prange(H):
        S = np.empty(W, np.float32)
        C = np.empty(W, np.float32)
        A = np.empty(W, np.float32)
        s = np.empty(W, np.float32)
        bad = np.zeros(W, np.uint8)
        for lv in range(L):
            for j in range(W):
                S[j] = 0.0
                C[j] = 0.0
                A[j] = 0.0
            for k in range(N):
                row = frames[lv * N + k, i]
                sk = np.float32(sin_t[k])
                ck = np.float32(cos_t[k])
                for j in range(W):
                    v = np.float32(row[j])
                    S[j] += v * sk
                    C[j] += v * ck
                    A[j] += v
                    bad[j] |= v >= sat
            P = np.float32(periods[lv])
            sc = P / two_pi
            if lv == 0:
                wrap_at = np.float32((extent - 1.0 + periods[0]) * 0.5)
                for j in range(W):
                    ph = fast_atan2(-S[j], C[j])
                    ph = ph + two_pi if ph < 0 else ph
                    sf = ph * sc
                    s[j] = sf - P if sf > wrap_at else sf
            else:
                t = np.float32(tol[lv])
                inv_p = np.float32(1.0) / P
                for j in range(W):
                    ph = fast_atan2(-S[j], C[j])
                    ph = ph + two_pi if ph < 0 else ph
                    sf = ph * sc
                    kk = math.floor((s[j] - sf) * inv_p + np.float32(0.5))
                    sn = sf + P * kk
                    bad[j] |= abs(sn - s[j]) > t
                    s[j] = sn
        wrow = white[i] if use_wb else white[0]
        brow = black[i] if use_wb else black[0]
        for j in range(W):
            B = math.sqrt(S[j] * S[j] + C[j] * C[j]) * b_scale
            Am = A[j] * a_scale
            if use_wb:
                lit = (np.float32(wrow[j]) - np.float32(brow[j])) >= shadow_thr
            else:
                lit = Am >= shadow_thr
            sj = s[j]
            dx = rays[i, j, 0]
            dy = rays[i, j, 1]
            rdx = r00 * dx + r01 * dy + r02
            rdy = r10 * dx + r11 * dy + r12
            rdz = r20 * dx + r21 * dy + r22
            c = cx_ - sj
            den = fx_ * rdx + sk_ * rdy + c * rdz
            num = -(fx_ * t0 + sk_ * t1 + c * t2)
            tt = num / den
            ok = ((bad[j] == 0) & (B >= min_mod) & (B >= min_ratio * Am) & lit
                  & (sj >= lo) & (sj <= hi) & (tt > 0))
            z = tt if ok else nan
            points[i, j, 0] = z * dx
            points[i, j, 1] = z * dy
            points[i, j, 2] = z
            u_out[i, j] = sj if ok else nan
            mod_out[i, j] = B
            mean_out[i, j] = Am
            valid_out[i, j] = ok


@dataclass
class FastScan:
    points: np.ndarray      # float32 (H, W, 3), NaN invalid
    valid: np.ndarray       # bool (H, W)
    u: np.ndarray           # float32 projector column, NaN invalid
    modulation: np.ndarray  # float32, finest level
    mean: np.ndarray        # float32, finest level mean intensity


class _Plan:
    """Everything about (rig, pattern set) the kernel needs, prepared once."""

    def __init__(self, rig: Rig, ps: PatternSet, opts: DecodeOptions):
        reason = fast_eligible(rig, ps)
        if reason:
            raise ValueError(f"fast path not applicable: {reason}")
        ch = ps.channels[0]
        self.names = [n for st in ch.stages for n in st.frames]
        self.periods = np.array([st.period for st in ch.stages], np.float64)
        sh = np.array(ch.stages[0].shifts, np.float64)
        self.sin_t = np.sin(sh)
        self.cos_t = np.cos(sh)
        self.extent = float(ps.extent(0.0))
        tol = opts.refine_tol * self.periods      # same rule as the general decoder
        self.tol = tol
        self.rays = np.ascontiguousarray(rig.camera.pixel_rays, dtype=np.float32)
        self.R = np.ascontiguousarray(rig.R, np.float64)
        self.T = np.ascontiguousarray(rig.T, np.float64)
        p = rig.projector
        self.fx, self.skew, self.cx = p.fx, p.skew, p.cx
        w, b = ps.find("white"), ps.find("black")
        self.wb = (w.name, b.name) if (w is not None and b is not None) else None
        self.shape = rig.camera.shape
        self.opts = opts


_PLANS: dict = {}


def fast_eligible(rig: Rig, ps: PatternSet) -> str:
    """Empty string when :func:`fast_scan` applies, else the reason it does not."""
    if len(ps.channels) != 1:
        return "needs exactly one decoded channel"
    ch = ps.channels[0]
    if ch.angle_deg != 0.0:
        return "needs vertical fringes (angle 0)"
    if any(st.kind != "phase" for st in ch.stages):
        return "needs phase stages only"
    if len({len(st.frames) for st in ch.stages}) != 1:
        return "needs the same number of steps per level"
    if len({tuple(st.shifts) for st in ch.stages}) != 1:
        return "needs the same shifts per level"
    if ch.stages[0].period < ps.extent(0.0) - 1e-6:
        return "first level must be a single fringe"
    if rig.projector.has_distortion:
        return "projector distortion is handled by the general path"
    if (ps.width, ps.height) != (rig.projector.width, rig.projector.height):
        return "pattern set and rig projector sizes differ"
    return ""


def fast_scan(rig: Rig, ps: PatternSet, frames, options: DecodeOptions | None = None) -> FastScan:
    """Fused decode+triangulate; frames as ``{name: image}`` or a (K, H, W) stack in
    chain order (levels, then steps)."""
    opts = options or DecodeOptions()
    key = (id(rig), id(ps), opts)
    plan = _PLANS.get(key)
    if plan is None:
        plan = _Plan(rig, ps, opts)
        _PLANS.clear()
        _PLANS[key] = plan
    if isinstance(frames, np.ndarray) and frames.ndim == 3:
        stack = frames
        wb = None
        if stack.shape[0] != len(plan.names):
            raise ValueError(f"fast path needs {len(plan.names)} frames, got {stack.shape[0]}")
    else:
        d = frames_as_dict(ps, frames)
        missing = [n for n in plan.names if n not in d]
        if missing:
            raise ValueError(f"missing frame(s): {', '.join(missing[:4])}")
        stack = np.stack([d[n] for n in plan.names])
        wb = (d[plan.wb[0]], d[plan.wb[1]]) if plan.wb and plan.wb[0] in d else None
    h, w = stack.shape[1:]
    if (h, w) != plan.shape:
        raise ValueError(f"frames are {w}x{h} but the rig camera is {plan.shape[1]}x{plan.shape[0]}")
    if opts.sensor_bits is not None:
        smax = float((1 << opts.sensor_bits) - 1)
    else:
        smax = 255.0 if stack.dtype == np.uint8 else 65535.0
    scale = smax / 255.0
    sat = opts.saturation_level if opts.saturation_level is not None else smax
    points = np.empty((h, w, 3), np.float32)
    u = np.empty((h, w), np.float32)
    mod = np.empty((h, w), np.float32)
    mean = np.empty((h, w), np.float32)
    valid = np.empty((h, w), np.bool_)
    dummy = np.zeros((1, w), stack.dtype)
    _kernel(stack, wb[0] if wb else dummy, wb[1] if wb else dummy, wb is not None,
            plan.periods, plan.sin_t, plan.cos_t, plan.extent, plan.rays, plan.R, plan.T,
            plan.fx, plan.skew, plan.cx, opts.min_modulation * scale, opts.min_contrast_ratio,
            opts.shadow_threshold * scale, float(sat), plan.tol,
            points, u, mod, mean, valid)
    return FastScan(points=points, valid=valid, u=u, modulation=mod, mean=mean)
