"""Closed-form initial estimate of a microscope model from 3-D reference points (DLT).

Eqs 45-48 are, per reference point, two equations linear in the entries of the 3x4
projection matrix ``P = K [R | T]``; the thesis solves them by a pseudo-inverse and asks
for at least 14 non-coplanar reference points. Here the points are Hartley-normalised,
the homogeneous system is solved by SVD, ``P`` is split into ``K`` and the pose (RQ
decomposition, ``cv2.decomposeProjectionMatrix``) and ``K`` becomes the microscope
parameters (:meth:`MicroscopeModel.from_pinhole`; ``k1 = 0``).

Stage-moved grids: the DLT is run in the *stage coordinates* ``(x, y, s)`` (grid position
and stage travel), which are affine world coordinates whatever the stage direction ``a``:
``P~ = K R [e1 e2 a | t]``. The third column mixes ``K R e3`` with ``a``; a zero-skew
``K`` fixes one combination of ``(a_x, a_y)`` per device, so the stage axis shared by the
camera and the projector follows from both devices' projections
(:func:`stage_axis_from_projections`) before the models are split out.
"""
from __future__ import annotations

import cv2
import numpy as np
import scipy.linalg
from scipy.optimize import least_squares

from .model import MicroscopeModel

__all__ = ["MIN_POINTS", "dlt_projection", "decompose_projection", "dlt_microscope",
           "check_reference_points", "grid_frame_projection", "stage_axis_from_projections",
           "microscope_from_projection"]

MIN_POINTS = 14


def check_reference_points(X: np.ndarray, uv: np.ndarray, what: str = "reference points"):
    X = np.asarray(X, np.float64)
    uv = np.asarray(uv, np.float64)
    if X.ndim != 2 or X.shape[1] != 3:
        raise ValueError(f"{what}: world points must be (N, 3), got {X.shape}")
    if uv.shape != (X.shape[0], 2):
        raise ValueError(f"{what}: need one (u, v) per world point, got {uv.shape} for {X.shape[0]}")
    ok = np.isfinite(X).all(axis=1) & np.isfinite(uv).all(axis=1)
    X, uv = X[ok], uv[ok]
    if len(X) < MIN_POINTS:
        raise ValueError(f"{what}: need at least {MIN_POINTS} reference points with finite "
                         f"coordinates (thesis 5.4.2), got {len(X)}")
    c = X - X.mean(axis=0)
    sv = np.linalg.svd(c, compute_uv=False)
    if sv[2] <= 1e-9 * max(sv[0], 1e-300):
        raise ValueError(f"{what}: the reference points are coplanar; the closed-form estimate "
                         "needs points on several planes (move the stage in z)")
    return X, uv


def _normaliser(p: np.ndarray) -> np.ndarray:
    c = p.mean(axis=0)
    s = np.sqrt(((p - c) ** 2).sum(axis=1).mean())
    dim = p.shape[1]
    k = np.sqrt(dim) / s if s > 0 else 1.0
    Tm = np.eye(dim + 1)
    Tm[:dim, :dim] *= k
    Tm[:dim, dim] = -k * c
    return Tm


def dlt_projection(X: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """3x4 projection matrix from >= 14 non-coplanar points (eqs 45-46), normalised DLT."""
    X, uv = check_reference_points(X, uv)
    Tx, Tu = _normaliser(X), _normaliser(uv)
    Xn = np.c_[X, np.ones(len(X))] @ Tx.T
    un = np.c_[uv, np.ones(len(uv))] @ Tu.T
    n = len(X)
    A = np.zeros((2 * n, 12))
    A[0::2, 0:4] = Xn
    A[0::2, 8:12] = -un[:, 0:1] * Xn
    A[1::2, 4:8] = Xn
    A[1::2, 8:12] = -un[:, 1:2] * Xn
    _, _, Vt = np.linalg.svd(A, full_matrices=False)
    Pn = Vt[-1].reshape(3, 4)
    P = np.linalg.inv(Tu) @ Pn @ Tx
    # sign: points in front of the device
    depth = np.c_[X, np.ones(n)] @ P[2]
    if np.median(depth) < 0:
        P = -P
    return P / np.linalg.norm(P[2, :3])


def decompose_projection(P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``P = K [R | T]`` -> ``(K, R, T)`` with positive focal lengths, ``K[2, 2] = 1``."""
    K, R, C, *_ = cv2.decomposeProjectionMatrix(np.asarray(P, np.float64))
    K = K / K[2, 2]
    D = np.diag(np.sign(np.diag(K)))
    K, R = K @ D, D @ R
    if np.linalg.det(R) < 0:
        R = -R
    C = (C[:3] / C[3]).ravel()
    T = -R @ C
    return K, R, T


def dlt_microscope(X: np.ndarray, uv: np.ndarray, width: int, height: int, pixel_size: float,
                   f_m: float) -> MicroscopeModel:
    """Initial microscope model from reference points ``X`` (world, mm) and pixels ``uv``."""
    P = dlt_projection(X, uv)
    K, R, T = decompose_projection(P)
    return MicroscopeModel.from_pinhole(K, R, T, width, height, pixel_size, f_m)


def grid_frame_projection(P_stage: np.ndarray, axis) -> np.ndarray:
    """Projection in the orthonormal grid frame from the stage-coordinate projection
    ``P~`` and the stage direction ``axis`` (unit, grid frame)."""
    a = np.asarray(axis, np.float64)
    a = a / np.linalg.norm(a)
    M = np.asarray(P_stage, np.float64)
    m3 = (M[:, 2] - a[0] * M[:, 0] - a[1] * M[:, 1]) / a[2]
    return np.c_[M[:, 0], M[:, 1], m3, M[:, 3]]


def _skew(P: np.ndarray) -> float:
    K, _ = scipy.linalg.rq(P[:, :3])
    return float(K[0, 1] / K[1, 1])


def stage_axis_from_projections(projections, x0=(0.0, 0.0)) -> np.ndarray:
    """Stage direction (grid frame) that gives every device a zero-skew ``K``."""
    Ps = [np.asarray(P, np.float64) for P in projections]
    if len(Ps) < 2:
        raise ValueError("the stage axis needs the projections of at least two devices")

    def res(p):
        a = np.array([p[0], p[1], 1.0])
        return [_skew(grid_frame_projection(P, a)) for P in Ps]

    sol = least_squares(res, np.asarray(x0, float), method="lm", xtol=1e-15, ftol=1e-15)
    a = np.array([sol.x[0], sol.x[1], 1.0])
    return a / np.linalg.norm(a)


def microscope_from_projection(P_stage: np.ndarray, axis, width: int, height: int,
                               pixel_size: float, f_m: float) -> MicroscopeModel:
    """Microscope model (grid frame) from a stage-coordinate projection and the axis."""
    K, R, T = decompose_projection(grid_frame_projection(P_stage, axis))
    return MicroscopeModel.from_pinhole(K, R, T, width, height, pixel_size, f_m)
