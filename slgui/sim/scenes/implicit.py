"""Solids given by an exact inside test: height-field reliefs and extruded (gear) profiles.

The ray is clipped to the solid's bounding box, marched in steps shorter than the
smallest feature (so no feature is stepped over), and the first outside->inside
transition is refined by bisection to ``~1e-10`` of the step. The hit point therefore lies
on the exact analytic surface to well below a nanometre, which is what the ground truth
of ``view.points`` needs; normals come from the analytic gradient of the active boundary.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import MISS, Surface
from .primitives import FACE_MAIN, FACE_SIDE

__all__ = ["ImplicitSolid", "HeightFieldSolid", "GearSolid", "involute_half_angle"]

_BISECT_ABS = 1e-10   # mm


def _slab(o, d, lo, hi):
    """Entry/exit parameters of rays in the box ``lo..hi`` (empty if entry > exit)."""
    safe = np.where(d == 0, 1e-300, d)
    inv = 1.0 / safe
    t1 = (lo - o) * inv
    t2 = (hi - o) * inv
    t0 = np.minimum(t1, t2).max(axis=1)
    t1_ = np.maximum(t1, t2).min(axis=1)
    return np.maximum(t0, 0.0), t1_


def _sphere_candidates(o, d, center, radius):
    """Indices of rays whose line passes within ``radius`` of ``center`` (ahead of o)."""
    oc = center - o
    dd = np.einsum("ij,ij->i", d, d)
    if oc.ndim == 1:
        proj = np.einsum("ij,j->i", d, oc)
        c2 = float(oc @ oc)
    else:
        proj = np.einsum("ij,ij->i", d, oc)
        c2 = np.einsum("ij,ij->i", oc, oc)
    dist2 = c2 - proj * proj / dd
    ahead = (proj > 0) | (c2 <= radius * radius)
    return np.nonzero((dist2 <= radius * radius) & ahead)[0]


@dataclass(frozen=True, eq=False)
class ImplicitSolid(Surface):
    """Base class: subclasses define ``lo``/``hi`` bounds, ``step`` and three methods.

    ``inside(p)`` bool (N,), ``normal(p)`` -> (normal (N, 3), face (N,)) at surface points.
    """

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def march_step(self) -> float:
        raise NotImplementedError

    def inside(self, p: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def normal(self, p: np.ndarray):
        raise NotImplementedError

    def clip(self, o, d, ta, tb):
        """Optionally narrow the ray interval ``[ta, tb]`` (e.g. to a bounding cylinder)."""
        return ta, tb

    def _refine(self, o, d, lo_t, hi_t, dn):
        """Bisection on the inside test: ``lo_t`` outside, ``hi_t`` inside -> boundary."""
        width = float(np.max((hi_t - lo_t) * dn)) if lo_t.size else 0.0
        n_iter = max(1, int(math.ceil(math.log2(max(width, 1e-300) / _BISECT_ABS))))
        for _ in range(min(n_iter, 60)):
            mid = 0.5 * (lo_t + hi_t)
            ins = self.inside(o + mid[:, None] * d)
            hi_t = np.where(ins, mid, hi_t)
            lo_t = np.where(ins, lo_t, mid)
        return hi_t

    def intersect(self, o, d, local_points: bool = True):
        """Rays in the parent frame; bounding-sphere rejection first, then the exact
        march + bisection on the candidate rays only."""
        n_rays = len(d)
        T = np.full(n_rays, MISS)
        NRM = np.zeros((n_rays, 3))
        FACE = np.zeros(n_rays, dtype=np.int8)
        PL = np.zeros((n_rays, 3))
        lo, hi = self.bounds()
        c_par = self.R @ (0.5 * (lo + hi)) + self.t
        rad = 0.5 * float(np.linalg.norm(hi - lo)) * 1.0001
        o = np.asarray(o, float)
        sel = _sphere_candidates(o, d, c_par, rad)
        if sel.size == 0:
            return T, NRM, FACE, PL
        if o.ndim == 1:
            ol = np.broadcast_to((o - self.t) @ self.R, (sel.size, 3))
        else:
            ol = np.einsum("ij,jk->ik", o[sel] - self.t, self.R)
        dl = np.einsum("ij,jk->ik", d[sel], self.R)
        ts, ns, fs = self._intersect_subset(ol, dl, lo, hi)
        ok = ts > 1e-9
        ts = np.where(ok, ts, MISS)
        T[sel] = ts
        NRM[sel] = np.einsum("ij,kj->ik", ns, self.R)
        FACE[sel] = fs
        PL[sel] = ol + np.where(ok, ts, 0.0)[:, None] * dl
        return T, NRM, FACE, PL

    def _intersect_subset(self, o, d, lo, hi):
        n_rays = len(d)
        dn = np.sqrt(np.einsum("ij,ij->i", d, d))
        ta, tb = _slab(o, d, lo, hi)
        ta, tb = self.clip(o, d, ta, tb)
        t_out = np.full(n_rays, MISS)
        cand = np.nonzero(ta < tb)[0]
        if cand.size:
            step = self.march_step()
            t_prev = ta[cand].copy()
            idx = cand
            tb_c = tb[cand]
            dstep = step / dn[cand]
            p = o[idx] + t_prev[:, None] * d[idx]
            first_in = self.inside(p)
            # hit exactly at the box entry (e.g. flat top coinciding with the box face)
            t_out[idx[first_in]] = t_prev[first_in]
            keep = ~first_in
            idx, t_prev, tb_c, dstep = idx[keep], t_prev[keep], tb_c[keep], dstep[keep]
            bra_idx, bra_lo, bra_hi = [], [], []
            while idx.size:
                t_next = np.minimum(t_prev + dstep, tb_c)
                p = o[idx] + t_next[:, None] * d[idx]
                ins = self.inside(p)
                if ins.any():
                    bra_idx.append(idx[ins])
                    bra_lo.append(t_prev[ins])
                    bra_hi.append(t_next[ins])
                done = ins | (t_next >= tb_c)
                keep = ~done
                idx, t_prev, tb_c, dstep = idx[keep], t_next[keep], tb_c[keep], dstep[keep]
            if bra_idx:
                bi = np.concatenate(bra_idx)
                lo_t = np.concatenate(bra_lo)
                hi_t = np.concatenate(bra_hi)
                t_out[bi] = self._refine(o[bi], d[bi], lo_t, hi_t, dn[bi])
        normals = np.zeros((n_rays, 3))
        face = np.zeros(n_rays, dtype=np.int8)
        hit = np.isfinite(t_out)
        if hit.any():
            p = o[hit] + t_out[hit, None] * d[hit]
            nn, ff = self.normal(p)
            normals[hit] = nn
            face[hit] = ff
        return t_out, normals, face


# --------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class HeightFieldSolid(ImplicitSolid):
    """Solid ``base <= z <= h(x, y)`` over a rectangular or disc footprint (local frame).

    ``height(x, y)`` returns ``(h, dh/dx, dh/dy)`` as arrays; ``h_range = (hmin, hmax)``
    must bound it; ``feature`` is the smallest lateral feature size (mm) and sets the
    march step. The footprint is a rectangle ``extent = (x0, x1, y0, y1)`` or a disc of
    ``radius`` (vertical cylindrical wall; face 1). The top surface is face 0.

    Marching uses the slope bound ``L >= |grad h|`` (``slope``; by default 1.5x the
    largest gradient on a grid finer than the features): far from the surface a step of
    ``g / (|d_z| + L |d_xy|)`` (``g = z - h``) cannot cross it, near it the fixed feature
    step takes over; the bracketed hit is refined to ``< 1e-10 mm``.
    """

    height: object = None
    h_range: tuple = (0.0, 1.0)
    base: float = 0.0
    feature: float = 1.0
    extent: tuple | None = None
    radius: float | None = None
    slope: float | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.height is None or not callable(self.height):
            raise ValueError("height field needs a callable height(x, y)")
        if (self.extent is None) == (self.radius is None):
            raise ValueError("height field needs exactly one of extent or radius")
        if not self.h_range[1] > self.base:
            raise ValueError("height field must rise above its base")
        if self.slope is None:
            lo, hi = self.bounds()
            n = int(min(1200, max(64, math.ceil((hi[0] - lo[0]) / (self.feature / 3.0)))))
            gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
            _, hx, hy = self.height(gx.ravel(), gy.ravel())
            object.__setattr__(self, "slope", 1.5 * float(np.sqrt(hx * hx + hy * hy).max()) + 1e-6)

    def _intersect_subset(self, o, d, lo, hi):
        """March with steps ``max(g / (|d_z| + L |d_xy|), step)``: the sphere-tracing step
        (never crosses the surface) skips empty space, the fixed feature step bounds the
        sampling near the surface; the first inside sample brackets the hit, which
        :meth:`_refine` (regula falsi on the top, bisection on the wall) pins down."""
        n_rays = len(d)
        ta, tb = _slab(o, d, lo, hi)
        ta, tb = self.clip(o, d, ta, tb)
        t_out = np.full(n_rays, MISS)
        idx = np.nonzero(ta < tb)[0]
        L = float(self.slope)
        step = self.march_step()
        dn = np.sqrt(np.einsum("ij,ij->i", d, d))
        t = ta[idx].copy()
        t_prev = t.copy()
        tbi = tb[idx]
        ob, db = o[idx], d[idx]
        rate = np.abs(db[:, 2]) + L * np.hypot(db[:, 0], db[:, 1])
        dstep = step / dn[idx]
        bra = ([], [], [])
        first = True
        for _ in range(100000):
            if idx.size == 0:
                break
            p = ob + t[:, None] * db
            x, y, z = p[:, 0], p[:, 1], p[:, 2]
            g = z - self.height(x, y)[0]
            ins = (g <= 0) & (z >= self.base) & self._footprint(x, y)
            if first:
                t_out[idx[ins]] = t[ins]          # entering through the wall below the top
                first = False
            elif ins.any():
                bra[0].append(idx[ins])
                bra[1].append(t_prev[ins])
                bra[2].append(t[ins])
            done = ins | (t >= tbi) | (z < self.base)
            keep = ~done
            idx, t, tbi, ob, db, rate, dstep, g = (idx[keep], t[keep], tbi[keep], ob[keep],
                                                   db[keep], rate[keep], dstep[keep], g[keep])
            t_prev = t
            t = np.minimum(t + np.maximum(np.maximum(g, 0.0) / rate, dstep), tbi)
        if bra[0]:
            bi = np.concatenate(bra[0])
            t_out[bi] = self._refine(o[bi], d[bi], np.concatenate(bra[1]),
                                     np.concatenate(bra[2]), dn[bi])
        normals = np.zeros((n_rays, 3))
        face = np.zeros(n_rays, dtype=np.int8)
        hitm = np.isfinite(t_out)
        if hitm.any():
            p = o[hitm] + t_out[hitm, None] * d[hitm]
            nn, ff = self.normal(p)
            normals[hitm] = nn
            face[hitm] = ff
        return t_out, normals, face

    def bounds(self):
        if self.radius is not None:
            r = self.radius
            x0, x1, y0, y1 = -r, r, -r, r
        else:
            x0, x1, y0, y1 = self.extent
        return (np.array([x0, y0, self.base]), np.array([x1, y1, self.h_range[1]]))

    def clip(self, o, d, ta, tb):
        if self.radius is None:
            return ta, tb
        return _clip_cylinder(o, d, ta, tb, self.radius)

    def march_step(self):
        dh = max(self.h_range[1] - self.h_range[0], 1e-9)
        return min(self.feature / 8.0, dh / 16.0)

    def _footprint(self, x, y):
        if self.radius is not None:
            return x * x + y * y <= self.radius ** 2
        x0, x1, y0, y1 = self.extent
        return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)

    def inside(self, p):
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        h = self.height(x, y)[0]
        return self._footprint(x, y) & (z <= h) & (z >= self.base)

    def _refine(self, o, d, lo_t, hi_t, dn):
        """Top-surface brackets (both ends over the footprint): Illinois regula falsi on
        ``g = z - h(x, y)`` (superlinear, smooth h); wall brackets: bisection."""
        pa = o + lo_t[:, None] * d
        pb = o + hi_t[:, None] * d
        top = self._footprint(pa[:, 0], pa[:, 1]) & self._footprint(pb[:, 0], pb[:, 1])
        top &= pb[:, 2] >= self.base
        t = hi_t.copy()
        wall = ~top
        if wall.any():
            t[wall] = super()._refine(o[wall], d[wall], lo_t[wall], hi_t[wall], dn[wall])
        if top.any():
            ot, dt = o[top], d[top]
            a, b = lo_t[top], hi_t[top]

            def g(tt):
                p = ot + tt[:, None] * dt
                return p[:, 2] - self.height(p[:, 0], p[:, 1])[0]

            if not isinstance(ot, np.ndarray) or ot.strides[0] == 0:
                ot = np.array(ot)
            fa, fb = g(a), g(b)
            side = np.zeros(a.size, np.int8)
            act = np.arange(a.size)              # rays still converging
            for _ in range(40):
                aa, bb, fa_, fb_ = a[act], b[act], fa[act], fb[act]
                denom = fb_ - fa_
                c = np.where(denom != 0, (aa * fb_ - bb * fa_) / np.where(denom != 0, denom, 1),
                             0.5 * (aa + bb))
                c = np.clip(c, np.minimum(aa, bb), np.maximum(aa, bb))
                p = ot[act] + c[:, None] * dt[act]
                fc = p[:, 2] - self.height(p[:, 0], p[:, 1])[0]
                above = fc > 0
                sd = side[act]
                # Illinois: halve the stale end's value when the same side is kept twice
                fb_ = np.where(above & (sd == 1), 0.5 * fb_, fb_)
                fa_ = np.where(~above & (sd == -1), 0.5 * fa_, fa_)
                a[act] = np.where(above, c, aa)
                fa[act] = np.where(above, fc, fa_)
                b[act] = np.where(above, bb, c)
                fb[act] = np.where(above, fb_, fc)
                side[act] = np.where(above, 1, -1)
                conv = (np.abs(fc) < 1e-12) | (np.abs(b[act] - a[act]) * dn[top][act] < _BISECT_ABS)
                act = act[~conv]
                if act.size == 0:
                    break
            t[top] = np.where(np.abs(fa) < np.abs(fb), a, b)
        return t

    def surface_z(self, x, y) -> np.ndarray:
        """Exact top height at local ``(x, y)`` (NaN outside the footprint)."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        h = self.height(x, y)[0]
        return np.where(self._footprint(x, y), h, np.nan)

    def normal(self, p):
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        h, hx, hy = self.height(x, y)
        d_top = np.abs(z - h)
        if self.radius is not None:
            rho = np.hypot(x, y)
            d_wall = np.abs(rho - self.radius)
            wall_n = np.stack([x / np.maximum(rho, 1e-300), y / np.maximum(rho, 1e-300),
                               np.zeros_like(x)], axis=1)
        else:
            x0, x1, y0, y1 = self.extent
            dists = np.stack([np.abs(x - x0), np.abs(x - x1), np.abs(y - y0), np.abs(y - y1)], 1)
            k = np.argmin(dists, axis=1)
            d_wall = dists[np.arange(len(k)), k]
            wall_n = np.zeros_like(p)
            wall_n[k == 0, 0] = -1
            wall_n[k == 1, 0] = 1
            wall_n[k == 2, 1] = -1
            wall_n[k == 3, 1] = 1
        top_n = np.stack([-hx, -hy, np.ones_like(x)], axis=1)
        top_n /= np.linalg.norm(top_n, axis=1, keepdims=True)
        on_top = d_top <= d_wall
        n = np.where(on_top[:, None], top_n, wall_n)
        face = np.where(on_top, FACE_MAIN, FACE_SIDE).astype(np.int8)
        return n, face


# --------------------------------------------------------------------------------------
def _clip_cylinder(o, d, ta, tb, r):
    """Intersect ``[ta, tb]`` with the interval inside the infinite z-cylinder of radius r."""
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1]
    c = o[:, 0] ** 2 + o[:, 1] ** 2 - r * r
    disc = b * b - a * c
    vertical = a < 1e-300
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = np.where(vertical, -np.inf, (-b - sq) / a)
        t1 = np.where(vertical, np.inf, (-b + sq) / a)
    miss = np.where(vertical, c > 0, disc < 0)
    ta2 = np.maximum(ta, t0)
    tb2 = np.minimum(tb, t1)
    tb2 = np.where(miss, -np.inf, tb2)
    # a hair of slack so boundary points stay inside the bracket
    return np.maximum(ta2 - 1e-9, 0.0), tb2 + 1e-9


def _inv(a):
    return np.tan(a) - a


def involute_half_angle(r, rb, psi_base):
    """Half angular tooth thickness at radius ``r`` of an involute flank.

    ``psi(r) = psi_base - inv(acos(rb / r))`` for ``r >= rb`` (radial flank below the base
    circle), with ``inv(a) = tan a - a`` and ``psi_base = psi_pitch + inv(alpha0)``.
    """
    r = np.asarray(r, float)
    a = np.arccos(np.clip(rb / np.maximum(r, 1e-300), -1.0, 1.0))
    return np.where(r >= rb, psi_base - _inv(a), psi_base)


@dataclass(frozen=True, eq=False)
class GearSolid(ImplicitSolid):
    """Spur gear: exact involute tooth profile extruded from ``z0`` to ``z1`` (local frame).

    ``teeth`` z, ``module`` m (mm), pressure angle ``alpha_deg``; pitch radius m z / 2,
    tip radius + m, root radius - 1.25 m, optional central ``bore`` radius. Faces: 0 top
    (z1), 1 walls (flanks, tip, root, bore), 5 bottom.
    """

    teeth: int = 20
    module: float = 2.0
    alpha_deg: float = 20.0
    z0: float = 0.0
    z1: float = 8.0
    bore: float = 0.0

    def __post_init__(self):
        super().__post_init__()
        if self.teeth < 6 or not self.module > 0 or not self.z1 > self.z0:
            raise ValueError("gear needs >= 6 teeth, module > 0 and z1 > z0")
        if self.psi(self.r_tip) <= 0:
            raise ValueError("gear teeth are pointed at the tip circle; use more teeth")
        if not 0 <= self.bore < self.r_root:
            raise ValueError("gear bore must be smaller than the root circle")

    # geometry
    @property
    def r_pitch(self):
        return self.module * self.teeth / 2.0

    @property
    def r_base(self):
        return self.r_pitch * math.cos(math.radians(self.alpha_deg))

    @property
    def r_tip(self):
        return self.r_pitch + self.module

    @property
    def r_root(self):
        return self.r_pitch - 1.25 * self.module

    @property
    def psi_base(self):
        a0 = math.radians(self.alpha_deg)
        return math.pi / (2 * self.teeth) + (math.tan(a0) - a0)

    def psi(self, r):
        return involute_half_angle(r, self.r_base, self.psi_base)

    def bounds(self):
        r = self.r_tip
        return np.array([-r, -r, self.z0]), np.array([r, r, self.z1])

    def clip(self, o, d, ta, tb):
        return _clip_cylinder(o, d, ta, tb, self.r_tip)

    def march_step(self):
        gap = self.r_root * (2 * math.pi / self.teeth - 2 * float(self.psi(self.r_root)))
        return max(min(gap, self.module) / 8.0, 1e-6)

    def _theta_local(self, x, y):
        th = np.arctan2(y, x)
        pitch = 2 * math.pi / self.teeth
        return th - pitch * np.round(th / pitch), th

    def inside_2d(self, x, y):
        rho = np.hypot(x, y)
        tl, _ = self._theta_local(x, y)
        tooth = (rho <= self.r_tip) & (np.abs(tl) <= self.psi(rho))
        return ((rho <= self.r_root) | tooth) & (rho >= self.bore)

    def inside(self, p):
        z = p[:, 2]
        return (z >= self.z0) & (z <= self.z1) & self.inside_2d(p[:, 0], p[:, 1])

    def normal(self, p):
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        rho = np.maximum(np.hypot(x, y), 1e-300)
        tl, th = self._theta_local(x, y)
        er = np.stack([np.cos(th), np.sin(th), np.zeros_like(x)], 1)
        et = np.stack([-np.sin(th), np.cos(th), np.zeros_like(x)], 1)
        psi = self.psi(rho)
        # candidate boundaries and their distances (mm)
        d = np.stack([
            np.abs(z - self.z1), np.abs(z - self.z0),
            np.abs(rho - self.r_tip), np.abs(rho - self.r_root),
            np.abs(np.abs(tl) - psi) * rho,
            np.abs(rho - self.bore) if self.bore > 0 else np.full_like(x, np.inf),
        ], 1)
        k = np.argmin(d, axis=1)
        rb = self.r_base
        alpha = np.arccos(np.clip(rb / rho, -1, 1))
        dpsi = np.where(rho >= rb, -(np.tan(alpha) ** 2) * rb / (rho ** 2 * np.maximum(np.sin(alpha), 1e-12)), 0.0)
        flank = np.sign(tl)[:, None] * et / rho[:, None] - dpsi[:, None] * er
        flank /= np.maximum(np.linalg.norm(flank, axis=1, keepdims=True), 1e-300)
        n = np.zeros_like(p)
        n[k == 0] = (0, 0, 1)
        n[k == 1] = (0, 0, -1)
        n[k == 2] = er[k == 2]
        n[k == 3] = er[k == 3]
        n[k == 4] = flank[k == 4]
        n[k == 5] = -er[k == 5]
        face = np.where(k == 0, FACE_MAIN, np.where(k == 1, 5, FACE_SIDE)).astype(np.int8)
        return n, face
