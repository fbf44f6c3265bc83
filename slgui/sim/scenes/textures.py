"""Albedo textures ``f(x, y, face) -> albedo`` in a surface's local frame (mm).

Used for calibration targets (checkerboard, circle grids, dot grid, ChArUco bitmap) and for
albedo variation on measured parts. Edges are hard; anti-aliasing comes from the camera's
pixel integration (supersampling) in the renderer, as on a real sensor.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Checker", "Dots", "Bitmap", "SmoothNoise", "Bordered"]


@dataclass(frozen=True)
class Checker:
    """Squares of ``square`` mm; ``(x, y)`` in [-square, cols*square] x [-square, rows*square]
    holds the ``(cols + 1) x (rows + 1)`` squares around ``cols x rows`` inner corners (the
    first inner corner at the origin). Outside that area: ``margin_albedo``.
    """

    cols: int
    rows: int
    square: float
    dark: float = 0.05
    light: float = 0.9
    margin_albedo: float = 0.9

    def __call__(self, x, y, face=None):
        s = self.square
        ix = np.floor(x / s)
        iy = np.floor(y / s)
        inside = (ix >= -1) & (ix <= self.cols - 1) & (iy >= -1) & (iy <= self.rows - 1)
        black = ((ix + iy) % 2) == 0
        return np.where(inside, np.where(black, self.dark, self.light), self.margin_albedo)


@dataclass(frozen=True)
class Dots:
    """Round dots of ``diameter`` centred on ``centers`` (N, 2), on a light background.

    Centres sit on a regular lattice so lookup is O(1): ``centers`` must be
    ``origin + (j * dx, i * dy)`` lattice points with optional per-dot offsets (used for
    the asymmetric circle grid and for the dot grid's manufacturing tolerance).
    """

    lattice_dx: float
    lattice_dy: float
    nx: int
    ny: int
    diameter: float
    offsets: np.ndarray | None = None     # (ny, nx, 2) per-dot displacement, mm
    present: np.ndarray | None = None     # (ny, nx) bool: which lattice sites hold a dot
    dot: float = 0.05
    background: float = 0.9

    def __call__(self, x, y, face=None):
        j = np.rint(x / self.lattice_dx).astype(np.int64)
        i = np.rint(y / self.lattice_dy).astype(np.int64)
        ok = (j >= 0) & (j < self.nx) & (i >= 0) & (i < self.ny)
        jc = np.clip(j, 0, self.nx - 1)
        ic = np.clip(i, 0, self.ny - 1)
        cx = jc * self.lattice_dx
        cy = ic * self.lattice_dy
        if self.offsets is not None:
            cx = cx + self.offsets[ic, jc, 0]
            cy = cy + self.offsets[ic, jc, 1]
        if self.present is not None:
            ok &= self.present[ic, jc]
        r2 = (x - cx) ** 2 + (y - cy) ** 2
        in_dot = ok & (r2 <= (0.5 * self.diameter) ** 2)
        return np.where(in_dot, self.dot, self.background)


@dataclass(frozen=True, eq=False)
class Bitmap:
    """Grey image texture: pixel ``(r, c)`` covers ``x0 + c/ppmm .. x0 + (c+1)/ppmm`` (mm).

    Nearest-texel lookup (the image is drawn at a resolution far above the camera's
    footprint, e.g. ChArUco boards from ``cv2.aruco``); outside the image: ``outside``.
    """

    image: np.ndarray
    px_per_mm: float
    x0: float = 0.0
    y0: float = 0.0
    outside: float = 0.9
    dark: float = 0.05
    light: float = 0.9

    def __call__(self, x, y, face=None):
        img = self.image
        c = np.floor((x - self.x0) * self.px_per_mm).astype(np.int64)
        r = np.floor((y - self.y0) * self.px_per_mm).astype(np.int64)
        ok = (r >= 0) & (r < img.shape[0]) & (c >= 0) & (c < img.shape[1])
        v = img[np.clip(r, 0, img.shape[0] - 1), np.clip(c, 0, img.shape[1] - 1)] / 255.0
        return np.where(ok, self.dark + (self.light - self.dark) * v, self.outside)


@dataclass(frozen=True, eq=False)
class SmoothNoise:
    """Seeded smooth albedo variation: ``mean + amplitude * sum of random plane waves``.

    ``scale`` is the typical feature size (mm). Reproducible from ``seed``.
    """

    mean: float = 0.7
    amplitude: float = 0.2
    scale: float = 5.0
    seed: int = 0
    waves: int = 12

    def _params(self):
        rng = np.random.default_rng(self.seed)
        ang = rng.uniform(0, 2 * math.pi, self.waves)
        k = 2 * math.pi / (self.scale * rng.uniform(0.7, 2.0, self.waves))
        ph = rng.uniform(0, 2 * math.pi, self.waves)
        return np.cos(ang) * k, np.sin(ang) * k, ph

    def __call__(self, x, y, face=None):
        kx, ky, ph = self._params()
        acc = np.zeros(np.shape(x))
        for a, b, p in zip(kx, ky, ph):
            acc += np.cos(a * x + b * y + p)
        acc /= math.sqrt(self.waves / 2.0)
        return np.clip(self.mean + self.amplitude * acc / 2.0, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class Bordered:
    """Texture ``inner`` inside ``(x0, x1, y0, y1)`` and ``outside`` elsewhere."""

    inner: object
    extent: tuple
    outside: float = 0.9

    def __call__(self, x, y, face=None):
        x0, x1, y0, y1 = self.extent
        ok = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        return np.where(ok, self.inner(x, y, face), self.outside)
