"""Triangulation of camera rays with projector planes or rays (thesis 3.1.2, eqs. 45-48).

Frames: the camera frame is the world frame; ``X_proj = R X + T``. Camera rays are
undistorted once per lens (``Lens.pixel_rays``).

*Plane method* (one decoded coordinate, e.g. ``u_p``, or ``s`` at any fringe angle): in
undistorted normalised projector coordinates ``(x', y')`` a constant coordinate is the
line ``a x' + b y' + c = 0``, i.e. the plane ``n . X_proj = 0`` through the projector
centre with ``n = (a, b, c)``. Along the camera ray ``X = t d``:
``t = -(n . T) / (n . R d)``. Projector distortion bends that line into a curve; it is
handled exactly by iterating: estimate the point, project it to get the other projector
coordinate, undistort the pixel there, replace the curve by its tangent line, re-solve
(converges in 2-3 iterations to far below the phase noise).

*Ray method* (both ``u_p`` and ``v_p``): closest point between the camera ray and the
projector ray (midpoint), which is what the stereo form of eqs. 47-48 solves.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..lens import Lens
from ..rig import Rig

__all__ = ["PointMap", "triangulate", "triangulate_coordinate", "triangulate_rays"]


@dataclass
class PointMap:
    """Organised point map in the camera frame (mm)."""

    points: np.ndarray   # float32 (H, W, 3), NaN where invalid
    valid: np.ndarray    # bool (H, W)

    @property
    def shape(self) -> tuple[int, int]:
        return self.valid.shape

    @property
    def count(self) -> int:
        return int(self.valid.sum())

    def valid_points(self) -> np.ndarray:
        return self.points[self.valid]


def _line_coeffs(lens: Lens, angle_deg: float, s: np.ndarray):
    """``a x' + b y' + c = 0`` for ``s = cos(a) u + sin(a) v`` of an undistorted lens."""
    ca, sa = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    a = ca * lens.fx
    b = ca * lens.skew + sa * lens.fy
    c = ca * lens.cx + sa * lens.cy - s
    return np.full_like(s, a), np.full_like(s, b), c


def _intersect(d: np.ndarray, Rd: np.ndarray, T: np.ndarray, a, b, c,
               min_sin: float = 0.0) -> np.ndarray:
    """Ray ``t d`` against the projector plane ``(a, b, c) . X_proj = 0``; rays meeting the
    plane at less than ``asin(min_sin)`` are ill-conditioned (a depth error of
    1/sin(angle) per unit of coordinate error) and give NaN."""
    num = -(a * T[0] + b * T[1] + c * T[2])
    den = a * Rd[..., 0] + b * Rd[..., 1] + c * Rd[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
        sin_angle = np.abs(den) / (np.sqrt(a * a + b * b + c * c) * np.linalg.norm(d, axis=-1))
    t = np.where((sin_angle > max(min_sin, 1e-12)) & (t > 0), t, np.nan)
    return t[..., None] * d


def triangulate_coordinate(rig: Rig, s: np.ndarray, angle_deg: float = 0.0,
                           rays: np.ndarray | None = None, iterations: int = 3,
                           min_angle_deg: float = 1.0) -> np.ndarray:
    """3D points (float64 ``(..., 3)``) from projector coordinate ``s`` at ``angle_deg``.

    ``rays`` are undistorted camera rays ``(..., 2)``; by default every camera pixel's.
    Points whose ray meets the projector plane at less than ``min_angle_deg`` (fringes
    nearly along the epipolar lines, e.g. the pessimal angle of eq. 19) are NaN.
    """
    min_sin = math.sin(math.radians(min_angle_deg))
    s = np.asarray(s, dtype=np.float64)
    if rays is None:
        if s.shape != rig.camera.shape:
            raise ValueError(f"coordinate map {s.shape[::-1]} does not match the camera "
                             f"{rig.camera.width}x{rig.camera.height}")
        rays = rig.camera.pixel_rays
    d = np.concatenate([rays, np.ones(rays.shape[:-1] + (1,))], axis=-1)
    Rd = d @ rig.R.T
    T = rig.T
    proj = rig.projector
    a, b, c = _line_coeffs(proj, angle_deg, s)
    X = _intersect(d, Rd, T, a, b, c, min_sin)
    if not proj.has_distortion:
        return X
    ang = math.radians(angle_deg)
    ca, sa = math.cos(ang), math.sin(ang)
    for _ in range(iterations):
        uv = proj.project(rig.to_projector(X))
        o = -sa * uv[..., 0] + ca * uv[..., 1]          # the coordinate along the fringe
        # distorted pixels on the measured fringe at o and o + 1 px: tangent of the curve
        u0, v0 = ca * s - sa * o, sa * s + ca * o
        u1, v1 = u0 - sa, v0 + ca
        x0, y0 = proj.undistort_pixels(u0, v0)
        x1, y1 = proj.undistort_pixels(u1, v1)
        # line through (x0, y0) and (x1, y1): a x + b y + c = 0
        a = y1 - y0
        b = x0 - x1
        c = -(a * x0 + b * y0)
        ok = np.isfinite(o)
        Xn = _intersect(d, Rd, T, np.where(ok, a, np.nan), np.where(ok, b, np.nan),
                        np.where(ok, c, np.nan), min_sin)
        X = Xn
    return X


def triangulate_rays(rig: Rig, u: np.ndarray, v: np.ndarray,
                     rays: np.ndarray | None = None) -> np.ndarray:
    """Midpoint of camera ray and projector ray from both projector coordinates."""
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    if rays is None:
        rays = rig.camera.pixel_rays
    d1 = np.concatenate([rays, np.ones(rays.shape[:-1] + (1,))], axis=-1)
    xp, yp = rig.projector.undistort_pixels(u, v)
    dp = np.stack([xp, yp, np.ones_like(xp)], axis=-1) @ rig.R      # R^T applied to rows
    c2 = rig.projector_center
    # solve min |t1 d1 - (c2 + t2 d2)|
    a = np.einsum("...i,...i", d1, d1)
    b = np.einsum("...i,...i", d1, dp)
    cc = np.einsum("...i,...i", dp, dp)
    w = -c2
    d_ = np.einsum("...i,i", d1, w)
    e = np.einsum("...i,i", dp, w)
    den = a * cc - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (b * e - cc * d_) / den
        t2 = (a * e - b * d_) / den
    P1 = t1[..., None] * d1
    P2 = c2 + t2[..., None] * dp
    X = 0.5 * (P1 + P2)
    bad = ~(np.abs(den) > 1e-15) | ~(t1 > 0) | ~(t2 > 0)
    X[bad] = np.nan
    return X


def triangulate(rig: Rig, corr, method: str = "plane", channel: str | None = None,
                min_angle_deg: float = 1.0) -> PointMap:
    """Point map from a :class:`~slgui.core.decode.Correspondence`.

    ``method="plane"`` uses one channel (``channel``, default ``u`` if decoded, else the
    first) and drops ill-conditioned points (ray-plane angle below ``min_angle_deg``);
    ``"rays"`` needs ``u`` and ``v``.
    """
    h, w = corr.shape
    if (w, h) != (rig.camera.width, rig.camera.height):
        raise ValueError(f"decoded maps are {w}x{h} but the rig camera is "
                         f"{rig.camera.width}x{rig.camera.height}")
    pw, ph = corr.projector_size
    if (pw, ph) != (0, 0) and (pw, ph) != (rig.projector.width, rig.projector.height):
        raise ValueError(f"pattern set is for a {pw}x{ph} projector but the rig projector is "
                         f"{rig.projector.width}x{rig.projector.height}")
    if method == "plane":
        name = channel or ("u" if "u" in corr.coords else next(iter(corr.coords)))
        if name not in corr.coords:
            raise ValueError(f"channel {name!r} was not decoded")
        valid = corr.valid.copy()
        s = np.where(valid, corr.coords[name], np.nan)
        X = triangulate_coordinate(rig, s, corr.angles[name], min_angle_deg=min_angle_deg)
    elif method == "rays":
        if corr.u is None or corr.v is None:
            raise ValueError("ray triangulation needs both u and v channels decoded")
        valid = corr.valid.copy()
        X = triangulate_rays(rig, np.where(valid, corr.u, np.nan), np.where(valid, corr.v, np.nan))
    else:
        raise ValueError(f"unknown triangulation method {method!r}")
    valid &= np.isfinite(X).all(axis=-1)
    pts = X.astype(np.float32)
    pts[~valid] = np.nan
    return PointMap(points=pts, valid=valid)
