"""Geometric fits for evaluation and acceptance: plane and sphere, with outlier allowance.

Least-squares (Gaussian) fits as VDI/VDE 2634 part 2 prescribes, plus:

* ``exclude_fraction`` -- the standard's allowance: up to that fraction of the points
  (0.3 %) with the largest absolute residuals is dropped and the fit repeated once;
* ``loss`` -- for the sphere, a robust loss (``"soft_l1"``, ``"huber"``, ``"cauchy"``) for
  data with gross outliers (a robust start for the allowance, or a robust result).

Residuals are signed distances: from the plane along its normal, from the sphere surface
radially (positive outside).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

__all__ = ["PlaneFit", "SphereFit", "fit_plane", "fit_sphere", "as_points"]


def as_points(points, min_points: int, what: str) -> np.ndarray:
    """Finite ``(N, 3)`` float64 points from an array of any leading shape."""
    P = np.asarray(points, dtype=np.float64)
    if P.ndim < 2 or P.shape[-1] != 3:
        raise ValueError(f"{what}: points must have shape (..., 3), got {P.shape}")
    P = P.reshape(-1, 3)
    P = P[np.isfinite(P).all(axis=1)]
    if len(P) < min_points:
        raise ValueError(f"{what}: needs at least {min_points} valid points, got {len(P)}")
    return P


def _n_excluded(n: int, fraction: float) -> int:
    if not 0 <= fraction < 0.5:
        raise ValueError(f"exclude_fraction must be in [0, 0.5), got {fraction}")
    return int(math.floor(n * fraction))


def _keep_mask(res: np.ndarray, fraction: float) -> np.ndarray:
    k = _n_excluded(len(res), fraction)
    keep = np.ones(len(res), bool)
    if k:
        keep[np.argpartition(-np.abs(res), k - 1)[:k]] = False
    return keep


@dataclass(frozen=True)
class PlaneFit:
    normal: np.ndarray       # unit normal, oriented towards the camera (n_z < 0)
    d: float                 # plane: n . x + d = 0
    centroid: np.ndarray
    residuals: np.ndarray    # signed distances of the kept points
    n_points: int            # points used
    n_excluded: int

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.residuals ** 2)))

    @property
    def std(self) -> float:
        return float(np.std(self.residuals))

    @property
    def flatness(self) -> float:
        """Range of the signed distances (VDI/VDE 2634-2 flatness measurement error F)."""
        return float(self.residuals.max() - self.residuals.min())

    def distance(self, points) -> np.ndarray:
        return np.asarray(points, dtype=np.float64) @ self.normal + self.d

    def z_at(self, x, y) -> np.ndarray:
        """Height of the plane above ``(x, y)`` (needs a non-vertical plane)."""
        n = self.normal
        if abs(n[2]) < 1e-9:
            raise ValueError("plane is parallel to the z axis")
        return -(self.d + n[0] * np.asarray(x) + n[1] * np.asarray(y)) / n[2]


def _plane_lsq(P: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    c = P.mean(axis=0)
    _, s, vt = np.linalg.svd(P - c, full_matrices=False)
    if s[1] < 1e-9 * max(s[0], 1e-300):
        raise ValueError("plane fit: points are collinear")
    n = vt[2]
    if n[2] > 0:
        n = -n
    return n, float(-n @ c), c


def fit_plane(points, exclude_fraction: float = 0.0) -> PlaneFit:
    """Least-squares plane (orthogonal distances); optionally drop the worst fraction once."""
    P = as_points(points, 3, "plane fit")
    n, d, c = _plane_lsq(P)
    k = 0
    if exclude_fraction > 0:
        keep = _keep_mask(P @ n + d, exclude_fraction)
        k = int((~keep).sum())
        if k:
            P = P[keep]
            n, d, c = _plane_lsq(P)
    return PlaneFit(normal=n, d=d, centroid=c, residuals=P @ n + d, n_points=len(P),
                    n_excluded=k)


@dataclass(frozen=True)
class SphereFit:
    center: np.ndarray
    radius: float
    residuals: np.ndarray    # radial distance minus radius, kept points
    n_points: int
    n_excluded: int
    radius_fixed: bool

    @property
    def diameter(self) -> float:
        return 2.0 * self.radius

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.residuals ** 2)))

    @property
    def form_range(self) -> float:
        """Range of radial residuals (VDI/VDE 2634-2 probing error form PF)."""
        return float(self.residuals.max() - self.residuals.min())


def _sphere_algebraic(P: np.ndarray) -> tuple[np.ndarray, float]:
    """Linear fit of ``|x|^2 = 2 c.x + k``; the start for the geometric fit."""
    A = np.column_stack([2 * P, np.ones(len(P))])
    b = (P * P).sum(axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    c = sol[:3]
    r2 = sol[3] + c @ c
    if not np.isfinite(r2) or r2 <= 0:
        raise ValueError("sphere fit: points do not lie on a sphere (degenerate)")
    return c, math.sqrt(r2)


def _sphere_geometric(P, c0, r0, radius, loss, f_scale):
    if radius is None:
        def fun(x):
            return np.linalg.norm(P - x[:3], axis=1) - x[3]
        x0 = np.r_[c0, r0]
    else:
        def fun(x):
            return np.linalg.norm(P - x, axis=1) - radius
        x0 = np.asarray(c0, float)
    sol = least_squares(fun, x0, loss=loss, f_scale=f_scale, method="trf" if loss != "linear"
                        else "lm", x_scale="jac")
    if radius is None:
        c, r = sol.x[:3], float(abs(sol.x[3]))
    else:
        c, r = sol.x, float(radius)
    return c, r


def fit_sphere(points, radius: float | None = None, exclude_fraction: float = 0.0,
               loss: str = "linear", f_scale: float | None = None) -> SphereFit:
    """Geometric least-squares sphere (free radius, or fixed ``radius``).

    ``loss`` other than ``"linear"`` gives a robust fit (scipy's ``least_squares``) with
    ``f_scale`` the inlier residual scale (default: 3 x the MAD of the algebraic fit).
    ``exclude_fraction`` then drops the worst residuals once and refits with least squares.
    """
    P = as_points(points, 4 if radius is None else 3, "sphere fit")
    if radius is not None and not radius > 0:
        raise ValueError(f"sphere fit: radius must be positive, got {radius}")
    if loss not in ("linear", "soft_l1", "huber", "cauchy", "arctan"):
        raise ValueError(f"sphere fit: unknown loss {loss!r}")
    ext = np.ptp(P, axis=0)
    if np.sort(ext)[1] < 1e-9:
        raise ValueError("sphere fit: points are collinear")
    c0, r0 = _sphere_algebraic(P)
    if radius is not None:
        r0 = radius
    if f_scale is None:
        res0 = np.linalg.norm(P - c0, axis=1) - r0
        mad = float(np.median(np.abs(res0 - np.median(res0))))
        f_scale = max(3 * 1.4826 * mad, 1e-9)
    c, r = _sphere_geometric(P, c0, r0, radius, loss, f_scale)
    k = 0
    if exclude_fraction > 0:
        res = np.linalg.norm(P - c, axis=1) - r
        keep = _keep_mask(res, exclude_fraction)
        k = int((~keep).sum())
        if k:
            P = P[keep]
            c, r = _sphere_geometric(P, c, r if radius is None else radius, radius,
                                     "linear", 1.0)
    res = np.linalg.norm(P - c, axis=1) - r
    return SphereFit(center=np.asarray(c, float), radius=r, residuals=res, n_points=len(P),
                     n_excluded=k, radius_fixed=radius is not None)
