"""Joint refinement of a projector-camera rig: bundle adjustment over every board pose.

The objective is the thesis' eq. 49 (sum of squared camera and projector reprojection
errors of the reference points, minimised together) extended to every board pose at
once, with the rigid transforms of eq. 40 (board -> camera -> projector).

Free parameters: camera intrinsics, projector intrinsics (each per its
:class:`LensModel`), the projector extrinsics ``X_proj = R X_cam + T`` and the pose
``(r_i, t_i)`` of every board (board -> camera). Residuals are the reprojection errors of
all board points in the camera (eqs 38-44) and, through ``R, T``, in the projector (the
projector as an inverse camera). Solved with ``scipy.optimize.least_squares`` (trust-region
reflective, robust loss) with the Jacobian's sparsity pattern given, so finite differences
cost a few dozen function evaluations whatever the number of poses.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix

from ..lens import Lens
from .model import LensModel

__all__ = ["Observations", "BundleResult", "bundle_adjust", "rodrigues", "rotation_vector",
           "LOSSES"]

LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")


def rodrigues(r: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(n, 3)`` -> rotation matrices ``(n, 3, 3)``."""
    r = np.asarray(r, dtype=np.float64).reshape(-1, 3)
    th = np.linalg.norm(r, axis=1)
    small = th < 1e-12
    k = r / np.where(small, 1.0, th)[:, None]
    Kx = np.zeros((len(r), 3, 3))
    Kx[:, 0, 1], Kx[:, 0, 2] = -k[:, 2], k[:, 1]
    Kx[:, 1, 0], Kx[:, 1, 2] = k[:, 2], -k[:, 0]
    Kx[:, 2, 0], Kx[:, 2, 1] = -k[:, 1], k[:, 0]
    s = np.where(small, 0.0, np.sin(th))[:, None, None]
    c = np.where(small, 0.0, 1.0 - np.cos(th))[:, None, None]
    R = np.eye(3)[None] + s * Kx + c * (Kx @ Kx)
    if small.any():  # first order for tiny angles
        rs = r[small]
        Ks = np.zeros((len(rs), 3, 3))
        Ks[:, 0, 1], Ks[:, 0, 2] = -rs[:, 2], rs[:, 1]
        Ks[:, 1, 0], Ks[:, 1, 2] = rs[:, 2], -rs[:, 0]
        Ks[:, 2, 0], Ks[:, 2, 1] = -rs[:, 1], rs[:, 0]
        R[small] = np.eye(3)[None] + Ks
    return R


def rotation_vector(R: np.ndarray) -> np.ndarray:
    import cv2

    return cv2.Rodrigues(np.asarray(R, dtype=np.float64))[0].ravel()


@dataclass(frozen=True, eq=False)
class Observations:
    """Board points seen by one device: pose index, board point ``(m, 3)``, pixel ``(m, 2)``."""

    pose: np.ndarray
    obj: np.ndarray
    uv: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "pose", np.asarray(self.pose, dtype=np.int64).ravel())
        object.__setattr__(self, "obj", np.asarray(self.obj, dtype=np.float64).reshape(-1, 3))
        object.__setattr__(self, "uv", np.asarray(self.uv, dtype=np.float64).reshape(-1, 2))
        if not (len(self.pose) == len(self.obj) == len(self.uv)):
            raise ValueError("observations: pose, obj and uv lengths differ")

    @property
    def m(self) -> int:
        return len(self.pose)


@dataclass(frozen=True, eq=False)
class BundleResult:
    camera: Lens
    projector: Lens
    R: np.ndarray
    T: np.ndarray
    pose_rvecs: np.ndarray           # (n, 3)
    pose_tvecs: np.ndarray           # (n, 3)
    camera_residuals: np.ndarray     # (m_c, 2) px
    projector_residuals: np.ndarray  # (m_p, 2) px
    camera_rms: float
    projector_rms: float
    stereo_rms: float
    camera_view_rms: np.ndarray      # (n,) NaN where a pose has no points
    projector_view_rms: np.ndarray
    std: dict                        # "camera.fx", "projector.cy", "T.x", "R.x" (deg) ...
    n_iterations: int
    success: bool
    message: str


def _rms(r: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(r * r, axis=1)))) if len(r) else float("nan")


def _view_rms(r: np.ndarray, pose: np.ndarray, n: int) -> np.ndarray:
    sq = np.bincount(pose, weights=np.sum(r * r, axis=1), minlength=n)
    cnt = np.bincount(pose, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cnt > 0, np.sqrt(sq / np.maximum(cnt, 1)), np.nan)


def bundle_adjust(camera: Lens, projector: Lens, R: np.ndarray, T: np.ndarray,
                  pose_rvecs: np.ndarray, pose_tvecs: np.ndarray,
                  cam_obs: Observations, proj_obs: Observations,
                  camera_model: LensModel = LensModel(),
                  projector_model: LensModel = LensModel(),
                  loss: str = "soft_l1", f_scale: float = 1.0,
                  fix_camera: bool = False, max_nfev: int | None = None,
                  sparse: bool = True) -> BundleResult:
    """Refine everything jointly from an initial rig and board poses (see module doc).

    ``sparse=False`` drops the Jacobian sparsity (dense finite differences, exact
    trust-region solver): the same solution, slower; kept as the benchmark's baseline.
    """
    if loss not in LOSSES:
        raise ValueError(f"unknown robust loss {loss!r}; choose from {', '.join(LOSSES)}")
    if not f_scale > 0:
        raise ValueError("robust loss scale must be > 0 px")
    n = len(pose_rvecs)
    nc, npj = camera_model.size, projector_model.size
    oc, op, oe, ob = 0, nc, nc + npj, nc + npj + 6
    x0 = np.concatenate([camera_model.pack(camera), projector_model.pack(projector),
                         rotation_vector(R), np.asarray(T, float).ravel(),
                         np.hstack([np.asarray(pose_rvecs, float).reshape(n, 3),
                                    np.asarray(pose_tvecs, float).reshape(n, 3)]).ravel()])
    free = np.ones(x0.size, bool)
    if fix_camera:
        free[oc:oc + nc] = False

    def full(x):
        if free.all():
            return x
        xf = x0.copy()
        xf[free] = x
        return xf

    def residuals(xf):
        P = xf[ob:].reshape(n, 6)
        Rs = rodrigues(P[:, :3])
        Xc = np.einsum("mij,mj->mi", Rs[cam_obs.pose], cam_obs.obj) + P[cam_obs.pose, 3:]
        rc = camera_model.project(xf[oc:oc + nc], camera, Xc) - cam_obs.uv
        Xq = np.einsum("mij,mj->mi", Rs[proj_obs.pose], proj_obs.obj) + P[proj_obs.pose, 3:]
        Re = rodrigues(xf[oe:oe + 3])[0]
        Xp = Xq @ Re.T + xf[oe + 3:oe + 6]
        rp = projector_model.project(xf[op:op + npj], projector, Xp) - proj_obs.uv
        return rc, rp

    def fun(x):
        rc, rp = residuals(full(x))
        return np.concatenate([rc.ravel(), rp.ravel()])

    # sparsity: camera rows -> camera intrinsics + own pose; projector rows -> projector
    # intrinsics + extrinsics + own pose
    rows, cols = [], []
    mc, mp = cam_obs.m, proj_obs.m
    rc_idx = np.arange(2 * mc)
    pc = np.repeat(cam_obs.pose, 2)
    for j in range(nc):
        rows.append(rc_idx); cols.append(np.full(2 * mc, oc + j))
    for j in range(6):
        rows.append(rc_idx); cols.append(ob + 6 * pc + j)
    rp_idx = 2 * mc + np.arange(2 * mp)
    pp = np.repeat(proj_obs.pose, 2)
    for j in range(npj):
        rows.append(rp_idx); cols.append(np.full(2 * mp, op + j))
    for j in range(6):
        rows.append(rp_idx); cols.append(np.full(2 * mp, oe + j))
        rows.append(rp_idx); cols.append(ob + 6 * pp + j)
    rr, cc = np.concatenate(rows), np.concatenate(cols)
    S = coo_matrix((np.ones(rr.size), (rr, cc)), shape=(2 * (mc + mp), x0.size)).tocsc()
    S = S[:, np.flatnonzero(free)]
    if S.shape[0] < S.shape[1]:
        raise ValueError(f"bundle adjustment: {S.shape[0]} residuals for {S.shape[1]} unknowns")

    common = dict(method="trf", loss=loss, f_scale=f_scale, x_scale="jac", xtol=1e-12,
                  ftol=1e-12, gtol=1e-10, max_nfev=max_nfev)
    if sparse:
        # LSMR to near machine precision: inexact steps otherwise cost thousands of
        # iterations on this badly scaled problem
        res = least_squares(fun, x0[free], jac_sparsity=S, tr_solver="lsmr",
                            tr_options={"atol": 1e-14, "btol": 1e-14, "maxiter": 4 * x0.size},
                            **common)
    else:
        res = least_squares(fun, x0[free], tr_solver="exact", **common)
    xf = full(res.x)
    rc, rp = residuals(xf)
    cam = camera_model.unpack(xf[oc:oc + nc], camera)
    proj = projector_model.unpack(xf[op:op + npj], projector)
    Rf = rodrigues(xf[oe:oe + 3])[0]
    P = xf[ob:].reshape(n, 6)

    std = _std(res, free, rc, rp, camera_model, projector_model, oc, op, oe, nc, npj)
    all_r = np.concatenate([rc, rp])
    return BundleResult(
        camera=cam, projector=proj, R=Rf, T=xf[oe + 3:oe + 6].copy(),
        pose_rvecs=P[:, :3].copy(), pose_tvecs=P[:, 3:].copy(),
        camera_residuals=rc, projector_residuals=rp, camera_rms=_rms(rc),
        projector_rms=_rms(rp), stereo_rms=_rms(all_r),
        camera_view_rms=_view_rms(rc, cam_obs.pose, n),
        projector_view_rms=_view_rms(rp, proj_obs.pose, n), std=std,
        n_iterations=int(res.nfev), success=bool(res.success), message=str(res.message))


def _std(res, free, rc, rp, cm: LensModel, pm: LensModel, oc, op, oe, nc, npj) -> dict:
    """1-sigma parameter uncertainties from the Gauss-Newton covariance at the solution."""
    J = res.jac
    JtJ = (J.T @ J)
    JtJ = JtJ.toarray() if hasattr(JtJ, "toarray") else np.asarray(JtJ)
    m = 2 * (len(rc) + len(rp))
    dof = max(m - JtJ.shape[0], 1)
    sigma2 = float(np.sum(rc * rc) + np.sum(rp * rp)) / dof
    try:
        cov = np.linalg.pinv(JtJ) * sigma2
    except np.linalg.LinAlgError:
        return {}
    sd = np.full(free.size, np.nan)
    sd[np.flatnonzero(free)] = np.sqrt(np.clip(np.diag(cov), 0, None))
    out = {}
    for prefix, model, off in (("camera", cm, oc), ("projector", pm, op)):
        for k, name in enumerate(model.names()):
            if np.isfinite(sd[off + k]):
                out[f"{prefix}.{name}"] = float(sd[off + k])
    for k, ax in enumerate("xyz"):
        out[f"R.{ax}_deg"] = float(np.degrees(sd[oe + k]))
        out[f"T.{ax}"] = float(sd[oe + 3 + k])
    return out
