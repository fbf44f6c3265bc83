"""Coin-like relief: a seeded analytic height field with exact gradient (numba).

``h(x, y) = thickness + relief * tanh(max(u, 0))`` where ``u`` sums a raised rim near the
edge, a bead ring, and a table of anisotropic Gaussian features: broad "portrait" bumps
(0.06-0.12 R), small bumps (0.02-0.045 R) and elongated "lettering" strokes (0.02 R
wide, 3x as long), some of them recessed; each feature is shifted by its value at the cutoff
exponent 12 so it ends continuously there. The smooth saturation keeps
``0 <= h - thickness < relief``.
The smallest feature is ``0.02 R`` (24 um on the 1.2 mm micro coin, 0.18 mm on an 18 mm
dime), which sets the ray-march step of the height-field solid.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..kernels import numba_threads

__all__ = ["CoinRelief"]


_CUTOFF = 12.0            # features end where their exponent exceeds this (exp(-12) = 6e-6)


@njit(parallel=True, cache=True)
def _relief(x, y, R, beads, feats, cell0, cells, ncell, thickness, relief, H, HX, HY):
    w = 0.02 * R
    sb = 0.045 * R
    for i in prange(x.shape[0]):
        xi, yi = x[i], y[i]
        rho = math.sqrt(xi * xi + yi * yi)
        safe = max(rho, 1e-12)
        a = math.tanh((rho - 0.86 * R) / w)
        b = math.tanh((0.95 * R - rho) / w)
        rim = 0.25 * (1 + a) * (1 + b)
        drim = 0.25 * ((1 - a * a) / w * (1 + b) - (1 + a) * (1 - b * b) / w)
        u = 0.9 * rim
        ux = 0.9 * drim * xi / safe
        uy = 0.9 * drim * yi / safe
        th = math.atan2(yi, xi)
        dr = rho - 0.8 * R
        ring = math.exp(-0.5 * (dr / sb) ** 2)
        cb = math.cos(beads * th)
        dring = ring * (-dr / sb ** 2)
        dbr = dring * 0.5 * (1 + cb)
        dbt = ring * 0.5 * (-beads * math.sin(beads * th))
        u += 0.25 * ring * (1 + cb)
        ux += 0.5 * (dbr * xi / safe - dbt * yi / (safe * safe))
        uy += 0.5 * (dbr * yi / safe + dbt * xi / (safe * safe))
        gx = int(math.floor((xi + R) / (2 * R) * ncell))
        gy = int(math.floor((yi + R) / (2 * R) * ncell))
        if gx < 0 or gy < 0 or gx >= ncell or gy >= ncell:
            lo = 0
            hi = 0
        else:
            c = gy * ncell + gx
            lo = cell0[c]
            hi = cell0[c + 1]
        for j in range(lo, hi):
            k = cells[j]
            cx, cy, sl, sw, ct, st, amp = (feats[k, 0], feats[k, 1], feats[k, 2], feats[k, 3],
                                          feats[k, 4], feats[k, 5], feats[k, 6])
            dx = xi - cx
            dy = yi - cy
            p = dx * ct + dy * st
            q = -dx * st + dy * ct
            e = 0.5 * (p * p / (sl * sl) + q * q / (sw * sw))
            if e > 12.0:                      # _CUTOFF
                continue
            ge = amp * math.exp(-e)
            g = ge                            # gradient of the shifted term below
            u += (ge - amp * 6.14421235332821e-06) / (1.0 - 6.14421235332821e-06)
            gp = -p / (sl * sl)
            gq = -q / (sw * sw)
            g /= 1.0 - 6.14421235332821e-06
            ux += g * (gp * ct - gq * st)
            uy += g * (gp * st + gq * ct)
        if u > 0:
            t = math.tanh(u)
            dt = 1 - t * t
        else:
            t = 0.0
            dt = 0.0
        H[i] = thickness + relief * t
        HX[i] = relief * dt * ux
        HY[i] = relief * dt * uy


class CoinRelief:
    """Callable ``(x, y) -> (h, dh/dx, dh/dy)`` of one seeded coin face (part frame)."""

    def __init__(self, radius: float, thickness: float, relief: float, seed: int = 0):
        self.radius, self.thickness, self.relief = float(radius), float(thickness), float(relief)
        R = self.radius
        rng = np.random.default_rng(seed)
        rows = []

        def add(n, r_max, s_lo, s_hi, aspect, amp_lo, amp_hi, recessed):
            rr = R * r_max * np.sqrt(rng.uniform(0, 1, n))
            aa = rng.uniform(0, 2 * math.pi, n)
            sw = R * rng.uniform(s_lo, s_hi, n)
            sl = sw * aspect
            ori = rng.uniform(0, math.pi, n)
            amp = rng.uniform(amp_lo, amp_hi, n) * np.where(rng.uniform(0, 1, n) < recessed, -0.5, 1.0)
            rows.append(np.stack([rr * np.cos(aa), rr * np.sin(aa), sl, sw, np.cos(ori),
                                  np.sin(ori), amp], axis=1))

        add(14, 0.70, 0.06, 0.12, 1.0, 0.35, 1.0, 0.25)      # portrait bumps
        add(90, 0.78, 0.02, 0.045, 1.0, 0.3, 0.8, 0.2)       # small bumps
        add(40, 0.72, 0.02, 0.025, 3.0, 0.4, 0.9, 0.3)       # lettering strokes
        self.features = np.ascontiguousarray(np.concatenate(rows), dtype=np.float64)
        self.beads = 40.0
        self.feature = 0.02 * R
        self._build_cells()

    def _build_cells(self, ncell: int = 96):
        """Bin the features into a ``ncell x ncell`` grid over the face (CSR lists) so a
        height evaluation only visits features whose support (exponent < cutoff) can reach
        its cell. The function is the same with or without the grid."""
        R = self.radius
        f = self.features
        reach = np.sqrt(2 * _CUTOFF) * np.maximum(f[:, 2], f[:, 3])
        size = 2 * R / ncell
        lists = [[] for _ in range(ncell * ncell)]
        for k in range(len(f)):
            i0 = int(np.clip(np.floor((f[k, 0] - reach[k] + R) / size), 0, ncell - 1))
            i1 = int(np.clip(np.floor((f[k, 0] + reach[k] + R) / size), 0, ncell - 1))
            j0 = int(np.clip(np.floor((f[k, 1] - reach[k] + R) / size), 0, ncell - 1))
            j1 = int(np.clip(np.floor((f[k, 1] + reach[k] + R) / size), 0, ncell - 1))
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    lists[j * ncell + i].append(k)
        self.ncell = ncell
        self.cell0 = np.zeros(ncell * ncell + 1, np.int64)
        self.cell0[1:] = np.cumsum([len(c) for c in lists])
        self.cells = np.array([k for c in lists for k in c], np.int64)

    def __call__(self, x, y):
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        shape = np.broadcast(x, y).shape
        xf = np.ascontiguousarray(np.broadcast_to(x, shape).ravel())
        yf = np.ascontiguousarray(np.broadcast_to(y, shape).ravel())
        H, HX, HY = (np.empty(xf.size) for _ in range(3))
        with numba_threads(100 * xf.size):
            _relief(xf, yf, self.radius, self.beads, self.features, self.cell0, self.cells,
                    self.ncell, self.thickness, self.relief, H, HX, HY)
        return H.reshape(shape), HX.reshape(shape), HY.reshape(shape)
