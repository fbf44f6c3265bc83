"""numba ray-intersection kernels of the analytic primitives (plane, sphere, box, cylinder).

Each kernel takes rays in the *parent* frame (``o`` of shape (1, 3) for a common origin or
(N, 3), ``d`` (N, 3)), the primitive pose ``(R, t)`` (``X_parent = R X_local + t``) and
its parameters, and fills ``T`` (hit distance, inf = miss), ``NRM`` (normal in the parent
frame), ``FACE`` and ``PL`` (hit point in the local frame, for textures).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["plane_hits", "sphere_hits", "box_hits", "cylinder_hits", "merge_hits"]

_EPS = 1e-9
INF = np.inf


@njit(cache=True, inline="always")
def _to_local(o, d, R, t, i):
    k = i if o.shape[0] > 1 else i - i
    ox = o[k, 0] - t[0]
    oy = o[k, 1] - t[1]
    oz = o[k, 2] - t[2]
    lox = R[0, 0] * ox + R[1, 0] * oy + R[2, 0] * oz
    loy = R[0, 1] * ox + R[1, 1] * oy + R[2, 1] * oz
    loz = R[0, 2] * ox + R[1, 2] * oy + R[2, 2] * oz
    dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
    ldx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
    ldy = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
    ldz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
    return lox, loy, loz, ldx, ldy, ldz


@njit(cache=True, inline="always")
def _miss(i, T, NRM, FACE, PL):
    T[i] = INF
    FACE[i] = 0
    for c in range(3):
        NRM[i, c] = 0.0
        PL[i, c] = 0.0


@njit(cache=True, inline="always")
def _store(R, i, s, nx, ny, nz, face, px, py, pz, T, NRM, FACE, PL):
    T[i] = s
    NRM[i, 0] = R[0, 0] * nx + R[0, 1] * ny + R[0, 2] * nz
    NRM[i, 1] = R[1, 0] * nx + R[1, 1] * ny + R[1, 2] * nz
    NRM[i, 2] = R[2, 0] * nx + R[2, 1] * ny + R[2, 2] * nz
    FACE[i] = face
    PL[i, 0] = px
    PL[i, 1] = py
    PL[i, 2] = pz


@njit(parallel=True, cache=True)
def plane_hits(o, d, R, t, bounds, use_bounds, radius, T, NRM, FACE, PL):
    for i in prange(d.shape[0]):
        _miss(i, T, NRM, FACE, PL)
        ox, oy, oz, dx, dy, dz = _to_local(o, d, R, t, i)
        if dz == 0.0:
            continue
        s = -oz / dz
        if not s > _EPS:
            continue
        x = ox + s * dx
        y = oy + s * dy
        if use_bounds and (x < bounds[0] or x > bounds[1] or y < bounds[2] or y > bounds[3]):
            continue
        if radius > 0 and x * x + y * y > radius * radius:
            continue
        _store(R, i, s, 0.0, 0.0, 1.0, 0, x, y, 0.0, T, NRM, FACE, PL)


@njit(parallel=True, cache=True)
def sphere_hits(o, d, R, t, radius, T, NRM, FACE, PL):
    r2 = radius * radius
    for i in prange(d.shape[0]):
        _miss(i, T, NRM, FACE, PL)
        ox, oy, oz, dx, dy, dz = _to_local(o, d, R, t, i)
        a = dx * dx + dy * dy + dz * dz
        b = ox * dx + oy * dy + oz * dz
        c = ox * ox + oy * oy + oz * oz - r2
        disc = b * b - a * c
        if disc < 0.0:
            continue
        sq = math.sqrt(disc)
        q = -(b + sq) if b >= 0 else -(b - sq)
        if q == 0.0:
            continue
        t1 = q / a
        t2 = c / q
        lo = min(t1, t2)
        hi = max(t1, t2)
        s = lo if lo > _EPS else hi
        if not s > _EPS:
            continue
        px, py, pz = ox + s * dx, oy + s * dy, oz + s * dz
        _store(R, i, s, px / radius, py / radius, pz / radius, 0, px, py, pz, T, NRM, FACE, PL)


@njit(parallel=True, cache=True)
def box_hits(o, d, R, t, lo, hi, T, NRM, FACE, PL):
    for i in prange(d.shape[0]):
        _miss(i, T, NRM, FACE, PL)
        ox, oy, oz, dx, dy, dz = _to_local(o, d, R, t, i)
        oo = (ox, oy, oz)
        dd = (dx, dy, dz)
        t_near = -INF
        t_far = INF
        ax_near = 0
        ax_far = 0
        empty = False
        for a in range(3):
            da = dd[a]
            if da == 0.0:
                if oo[a] < lo[a] or oo[a] > hi[a]:
                    empty = True
                continue
            t1 = (lo[a] - oo[a]) / da
            t2 = (hi[a] - oo[a]) / da
            if t1 > t2:
                t1, t2 = t2, t1
            if t1 > t_near:
                t_near = t1
                ax_near = a
            if t2 < t_far:
                t_far = t2
                ax_far = a
        if empty or t_near > t_far or not t_far > _EPS:
            continue
        if t_near > _EPS:
            s = t_near
            ax = ax_near
            sign = -1.0 if dd[ax] > 0 else 1.0
        else:
            s = t_far
            ax = ax_far
            sign = 1.0 if dd[ax] > 0 else -1.0
        nx = sign if ax == 0 else 0.0
        ny = sign if ax == 1 else 0.0
        nz = sign if ax == 2 else 0.0
        face = 1 + 2 * ax + (1 if sign > 0 else 0)
        _store(R, i, s, nx, ny, nz, face, ox + s * dx, oy + s * dy, oz + s * dz,
               T, NRM, FACE, PL)


@njit(parallel=True, cache=True)
def cylinder_hits(o, d, R, t, radius, z0, z1, T, NRM, FACE, PL):
    r2 = radius * radius
    for i in prange(d.shape[0]):
        _miss(i, T, NRM, FACE, PL)
        ox, oy, oz, dx, dy, dz = _to_local(o, d, R, t, i)
        best = INF
        face = 0
        a = dx * dx + dy * dy
        if a > 0.0:
            b = ox * dx + oy * dy
            c = ox * ox + oy * oy - r2
            disc = b * b - a * c
            if disc >= 0.0:
                sq = math.sqrt(disc)
                for s in ((-b - sq) / a, (-b + sq) / a):
                    z = oz + s * dz
                    if s > _EPS and z0 <= z <= z1 and s < best:
                        best = s
                        face = 0
        if dz != 0.0:
            for zc, fc in ((z0, 5), (z1, 6)):
                s = (zc - oz) / dz
                x = ox + s * dx
                y = oy + s * dy
                if s > _EPS and x * x + y * y <= r2 and s < best:
                    best = s
                    face = fc
        if best == INF:
            continue
        px, py, pz = ox + best * dx, oy + best * dy, oz + best * dz
        if face == 0:
            nx, ny, nz = px / radius, py / radius, 0.0
        elif face == 5:
            nx, ny, nz = 0.0, 0.0, -1.0
        else:
            nx, ny, nz = 0.0, 0.0, 1.0
        _store(R, i, best, nx, ny, nz, face, px, py, pz, T, NRM, FACE, PL)


@njit(cache=True)
def merge_hits(best, label, normal, face, plocal, s, n, f, p, idx):
    """Keep the nearer of the current best hit and surface ``idx``'s hit, per ray."""
    for i in range(best.shape[0]):
        if s[i] < best[i]:
            best[i] = s[i]
            label[i] = idx
            normal[i, 0] = n[i, 0]
            normal[i, 1] = n[i, 1]
            normal[i, 2] = n[i, 2]
            face[i] = f[i]
            plocal[i, 0] = p[i, 0]
            plocal[i, 1] = p[i, 1]
            plocal[i, 2] = p[i, 2]
