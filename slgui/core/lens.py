"""Pinhole lens model with OpenCV's Brown-Conrady distortion (k1, k2, p1, p2, k3).

Shared by the camera and by the projector ("projector as an inverse camera", thesis ch. 2
and 3.2.3). Conventions: pixel centres sit at integer coordinates (OpenCV), ``K`` is the
3x3 intrinsic matrix, image arrays are row-major ``(height, width)``, units are mm.

The perspective projection is thesis eqs 38-39 (u = f X/Z, v = f Y/Z) extended with the
radial/tangential distortion of eqs 41-44 (the thesis keeps only k1 for microscope
lenses; here the full OpenCV five-term model is used and k1-only is a special case).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

__all__ = ["Lens"]


def _as_K(K) -> np.ndarray:
    K = np.asarray(K, dtype=np.float64)
    if K.shape != (3, 3):
        raise ValueError(f"K must be 3x3, got shape {K.shape}")
    if not np.isfinite(K).all() or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ValueError("K must be finite with positive focal lengths fx, fy")
    if abs(K[2, 2] - 1.0) > 1e-9 or K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0:
        raise ValueError("K must have the form [[fx,s,cx],[0,fy,cy],[0,0,1]]")
    return K


def _as_dist(dist) -> np.ndarray:
    d = np.zeros(5)
    if dist is None:
        return d
    a = np.asarray(dist, dtype=np.float64).ravel()
    if a.size > 5 or not np.isfinite(a).all():
        raise ValueError(f"dist must be up to 5 finite values (k1,k2,p1,p2,k3), got {a.size}")
    d[: a.size] = a
    return d


@dataclass(frozen=True, eq=False)
class Lens:
    """Intrinsics of one device: sensor size in pixels, ``K`` and ``dist``."""

    width: int
    height: int
    K: np.ndarray
    dist: np.ndarray = field(default_factory=lambda: np.zeros(5))

    def __post_init__(self):
        if int(self.width) <= 0 or int(self.height) <= 0:
            raise ValueError(f"lens size must be positive, got {self.width}x{self.height}")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        object.__setattr__(self, "K", _as_K(self.K))
        object.__setattr__(self, "dist", _as_dist(self.dist))
        self.K.setflags(write=False)
        self.dist.setflags(write=False)

    # -- convenience -------------------------------------------------------------------
    @property
    def fx(self) -> float:
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        return float(self.K[1, 2])

    @property
    def skew(self) -> float:
        return float(self.K[0, 1])

    @property
    def has_distortion(self) -> bool:
        return bool(np.any(self.dist != 0))

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape ``(height, width)`` as numpy arrays use it."""
        return (self.height, self.width)

    def with_(self, **changes) -> "Lens":
        kw = dict(width=self.width, height=self.height, K=self.K.copy(), dist=self.dist.copy())
        kw.update(changes)
        return Lens(**kw)

    def to_dict(self) -> dict:
        return {
            "width": self.width,
            "height": self.height,
            "K": self.K.tolist(),
            "dist": self.dist.tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict, what: str = "lens") -> "Lens":
        try:
            return cls(width=d["width"], height=d["height"], K=d["K"], dist=d.get("dist"))
        except KeyError as e:
            raise ValueError(f"{what}: missing key {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise ValueError(f"{what}: {e}") from None

    # -- distortion in normalised coordinates -------------------------------------------
    def distort_normalized(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Apply distortion to ideal normalised coordinates (eqs 41-42 generalised)."""
        k1, k2, p1, p2, k3 = self.dist
        r2 = x * x + y * y
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return xd, yd

    def undistort_normalized(
        self, xd: np.ndarray, yd: np.ndarray, iterations: int = 20
    ) -> tuple[np.ndarray, np.ndarray]:
        """Invert :meth:`distort_normalized` by fixed-point iteration (as OpenCV does)."""
        if not self.has_distortion:
            return xd, yd
        k1, k2, p1, p2, k3 = self.dist
        x, y = xd.copy(), yd.copy()
        for i in range(iterations):
            r2 = x * x + y * y
            radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
            dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
            xn = (xd - dx) / radial
            yn = (yd - dy) / radial
            if i >= 3 and i % 2 == 1:
                with np.errstate(invalid="ignore"):
                    step = np.nanmax(np.abs(xn - x), initial=0.0) + np.nanmax(np.abs(yn - y), initial=0.0)
                x, y = xn, yn
                if step < 1e-13:          # ~1e-10 px: converged
                    break
            else:
                x, y = xn, yn
        return x, y

    # -- pixels <-> normalised ----------------------------------------------------------
    def normalized_to_pixels(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distorted normalised -> pixel (eqs 43-44)."""
        u = self.fx * x + self.skew * y + self.cx
        v = self.fy * y + self.cy
        return u, v

    def pixels_to_normalized(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel -> distorted normalised coordinates (no undistortion)."""
        y = (np.asarray(v, dtype=np.float64) - self.cy) / self.fy
        x = (np.asarray(u, dtype=np.float64) - self.cx - self.skew * y) / self.fx
        return x, y

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project points ``(..., 3)`` given in this device's frame to pixels ``(..., 2)``.

        Points at or behind the projection centre give NaN.
        """
        P = np.asarray(points, dtype=np.float64)
        z = P[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            zz = np.where(z > 0, z, np.nan)
            x = P[..., 0] / zz
            y = P[..., 1] / zz
        xd, yd = self.distort_normalized(x, y)
        u, v = self.normalized_to_pixels(xd, yd)
        return np.stack([u, v], axis=-1)

    def undistort_pixels(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel -> ideal (undistorted) normalised coordinates ``(x, y)``: the ray (x, y, 1)."""
        xd, yd = self.pixels_to_normalized(u, v)
        return self.undistort_normalized(xd, yd)

    @cached_property
    def pixel_rays(self) -> np.ndarray:
        """Undistorted normalised ray ``(x, y)`` of every pixel centre, ``(H, W, 2)`` float64.

        Computed once per lens and cached ("undistort camera rays once per rig").
        """
        v, u = np.mgrid[0 : self.height, 0 : self.width].astype(np.float64)
        x, y = self.undistort_pixels(u, v)
        out = np.stack([x, y], axis=-1)
        out.setflags(write=False)
        return out
