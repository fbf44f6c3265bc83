"""Per-frame hot loop of the renderer (numba): pixel integration of the projected pattern.

For every camera pixel ``i`` and each of its ``S`` sub-samples ``s``::

    out[i] = (1 / S) * sum_s  w[i, s] * P(u[i, s] + du, v[i, s] + dv)

where ``P`` is the projector's emitted-light image (optionally a stack of blur levels
blended per sub-sample for depth-dependent projector defocus), ``(u, v)`` the exact
projector coordinates of the sub-sample's surface point and ``w`` its radiometric weight
(albedo, incidence, fall-off, specular lobe; 0 where shadowed). Sampling is bilinear
between DLP pixel centres (a box pixel seen through a ~1 px blur) or nearest with a
mirror fill factor (hard DLP pixels with dark gaps); outside the DMD the light is 0.
"""
from __future__ import annotations

import contextlib
import math
import threading

import numba
import numpy as np
from numba import njit, prange

__all__ = ["integrate", "adc", "KERNEL_LOCK", "numba_threads", "PARALLEL_MIN_WORK"]

KERNEL_LOCK = threading.Lock()
# Below this many element operations a kernel runs on the calling thread only: on a
# shared machine, waking the worker threads of a parallel region costs more than the
# work (measured: 160x120 frame 21 ms parallel vs 6 ms on one thread under load).
PARALLEL_MIN_WORK = 2_000_000


@contextlib.contextmanager
def numba_threads(work: int):
    """Run numba parallel kernels inside on 1 thread for small ``work``, else all."""
    old = numba.get_num_threads()
    want = 1 if work < PARALLEL_MIN_WORK else numba.config.NUMBA_NUM_THREADS
    if want == old:
        yield
        return
    numba.set_num_threads(want)
    try:
        yield
    finally:
        numba.set_num_threads(old)


@njit(cache=True, inline="always")
def _bilinear(P, lvl, u, v):
    Hp = P.shape[1]
    Wp = P.shape[2]
    if u < -0.5 or v < -0.5 or u > Wp - 0.5 or v > Hp - 0.5:
        return 0.0
    uc = min(max(u, 0.0), Wp - 1.0)
    vc = min(max(v, 0.0), Hp - 1.0)
    x0 = int(np.floor(uc))
    y0 = int(np.floor(vc))
    x1 = min(x0 + 1, Wp - 1)
    y1 = min(y0 + 1, Hp - 1)
    fx = uc - x0
    fy = vc - y0
    a = P[lvl, y0, x0] * (1.0 - fx) + P[lvl, y0, x1] * fx
    b = P[lvl, y1, x0] * (1.0 - fx) + P[lvl, y1, x1] * fx
    return a * (1.0 - fy) + b * fy


@njit(cache=True, inline="always")
def _nearest(P, lvl, u, v, fill):
    Hp = P.shape[1]
    Wp = P.shape[2]
    x = int(np.floor(u + 0.5))
    y = int(np.floor(v + 0.5))
    if x < 0 or y < 0 or x >= Wp or y >= Hp:
        return 0.0
    if fill < 1.0:
        h = 0.5 * fill
        if abs(u - x) > h or abs(v - y) > h:
            return 0.0
    return P[lvl, y, x]


@njit(parallel=True, cache=True)
def _integrate(P, lvl, frac, su, sv, sw, du, dv, mode, fill, out):
    n, S = su.shape
    L = P.shape[0]
    inv_s = 1.0 / S
    for i in prange(n):
        acc = 0.0
        for s in range(S):
            w = sw[i, s]
            if w == 0.0:
                continue
            u = su[i, s] + du
            v = sv[i, s] + dv
            if L == 1:
                if mode == 0:
                    val = _bilinear(P, 0, u, v)
                else:
                    val = _nearest(P, 0, u, v, fill)
            else:
                l0 = lvl[i, s]
                f = frac[i, s]
                if mode == 0:
                    val = (1.0 - f) * _bilinear(P, l0, u, v) + f * _bilinear(P, l0 + 1, u, v)
                else:
                    val = (1.0 - f) * _nearest(P, l0, u, v, fill) + f * _nearest(P, l0 + 1, u, v, fill)
            acc += w * val
        out[i] = acc * inv_s


def integrate(P: np.ndarray, su, sv, sw, du: float = 0.0, dv: float = 0.0,
              lvl: np.ndarray | None = None, frac: np.ndarray | None = None,
              nearest: bool = False, fill: float = 1.0) -> np.ndarray:
    """Integrated irradiance per pixel, ``(N,)`` float32; ``P`` is ``(L, Hp, Wp)`` float32."""
    P = np.ascontiguousarray(P, dtype=np.float32)
    if P.ndim == 2:
        P = P[None]
    n, S = su.shape
    if lvl is None or P.shape[0] == 1:
        lvl = np.zeros((1, 1), np.int16)
        frac = np.zeros((1, 1), np.float32)
        if P.shape[0] != 1:
            raise ValueError("a blur-level stack needs per-sample level indices")
    out = np.empty(n, np.float32)
    with KERNEL_LOCK, numba_threads(n * S * P.shape[0]):
        _integrate(P, lvl, frac, su, sv, sw, np.float32(du), np.float32(dv),
                   1 if nearest else 0, np.float32(fill), out)
    return out


@njit(parallel=True, cache=True)
def _adc(lam, z, shot, mode, r, fw, inv_gain, black, maxdn, quantize, out):
    n = lam.shape[0]
    use_z = z.shape[0] == n
    for i in prange(n):
        lm = lam[i]
        zi = z[i] if use_z else 0.0
        if mode == 1:
            e = lm + math.sqrt(lm + r * r) * zi
        elif mode == 2:
            e = shot[i] + r * zi
        else:
            e = lm + r * zi
        if e > fw:
            e = fw
        dn = e * inv_gain + black
        if quantize:
            dn = np.rint(dn)
        if dn < 0.0:
            dn = 0.0
        elif dn > maxdn:
            dn = maxdn
        out[i] = dn


def adc(lam, z, shot, mode: int, read_e: float, full_well: float, inv_gain: float,
        black: float, max_dn: int, quantize: bool, out: np.ndarray) -> np.ndarray:
    """Electrons -> DN per pixel (flat arrays): ``mode`` 0 no shot noise (``lam + r z``),
    1 normal shot+read (``lam + sqrt(lam + r^2) z``), 2 given shot counts (``shot + r z``);
    full-well clip, gain, black level, rounding, ADC clip, cast into ``out``."""
    with numba_threads(4 * lam.shape[0]):
        _adc(lam, z, shot, int(mode), float(read_e), float(full_well), float(inv_gain),
             float(black), float(max_dn), bool(quantize), out)
    return out
