"""Joint Levenberg-Marquardt refinement of the camera and projector microscope models
(thesis 5.4.2 "Parameter optimization", eq. 49).

    theta_c, theta_p = argmin sum_k ||g(P_w(k), theta_c) - P_c(k)||^2
                                   + ||g(P_w(k), theta_p) - P_p(k)||^2

with ``theta = (f_m + d_tube, u0, v0, k1, sx, R, T)`` per device (``f_m`` fixed: only the
image distance is observable, see :mod:`.model`) and ``g`` the projection of eqs 38-44.
The reference points are the stage-moved dot grid: dot ``(j, i)`` at stage position ``s``
lies at ``(j p, i p, 0) + s a`` in the grid frame, and the stage direction ``a`` (unit,
two free angles) is refined with the devices instead of being assumed perpendicular to
the grid. Solved with ``scipy.optimize.least_squares`` (``method="lm"``, or ``"trf"``
with a robust loss).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .model import MicroscopeModel, rotation_from_rvec, rvec_from_rotation

__all__ = ["JointResult", "stage_axis_from_angles", "world_points", "refine_joint"]

_NP = 11  # parameters per device: f, u0, v0, k1, sx, rvec(3), T(3)


def stage_axis_from_angles(ax: float, ay: float) -> np.ndarray:
    """Unit stage direction with slopes ``(ax, ay)`` per unit z in the grid frame."""
    a = np.array([ax, ay, 1.0])
    return a / np.linalg.norm(a)


def world_points(grid_xy: np.ndarray, stage: np.ndarray, axis) -> np.ndarray:
    """Grid-frame positions of dots at ``grid_xy`` (N, 2) mm after stage travel ``stage`` (N,)."""
    a = np.asarray(axis, np.float64)
    a = a / np.linalg.norm(a)
    xy = np.asarray(grid_xy, np.float64)
    return np.c_[xy, np.zeros(len(xy))] + np.asarray(stage, np.float64)[:, None] * a[None, :]


def _pack(m: MicroscopeModel) -> np.ndarray:
    return np.r_[m.f, m.u0, m.v0, m.k1, m.sx, rvec_from_rotation(m.R), m.T]


def _unpack(m: MicroscopeModel, p: np.ndarray) -> MicroscopeModel:
    return m.with_(d_tube=float(p[0] - m.f_m), u0=float(p[1]), v0=float(p[2]), k1=float(p[3]),
                   sx=float(p[4]), R=rotation_from_rvec(p[5:8]), T=np.asarray(p[8:11], float),
                   d=float(p[10] - m.f_m))


@dataclass(frozen=True, eq=False)
class JointResult:
    camera: MicroscopeModel
    projector: MicroscopeModel
    stage_axis: np.ndarray
    camera_residuals: np.ndarray      # (N, 2) px
    projector_residuals: np.ndarray   # (M, 2) px
    initial_rms: tuple
    nfev: int
    success: bool
    message: str

    @property
    def camera_rms(self) -> float:
        return float(np.sqrt((self.camera_residuals ** 2).sum(axis=1).mean()))

    @property
    def projector_rms(self) -> float:
        return float(np.sqrt((self.projector_residuals ** 2).sum(axis=1).mean()))


def refine_joint(grid_xy: np.ndarray, stage: np.ndarray, cam_uv: np.ndarray, proj_uv: np.ndarray,
                 camera: MicroscopeModel, projector: MicroscopeModel,
                 stage_axis=(0.0, 0.0, 1.0), refine_axis: bool = True, refine_k1: bool = True,
                 refine_sx=(True, False), refine_pp: bool = True, pp_weight: float = 0.01,
                 loss: str = "linear", f_scale: float = 1.0, max_nfev: int = 200) -> JointResult:
    """Minimise eq. 49 over both devices (and the stage direction); see module docstring.

    ``proj_uv`` may hold NaN rows (dots without a projector correspondence).
    ``refine_sx``: per device (camera, projector) whether the scale factor sx is free; the
    thesis refines the camera's (frame-grabber timing, Tsai) and keeps the DMD's at 1
    (square mirrors; Table 21), which also removes a trade between the projector's sx and
    the stage axis. ``refine_pp=False`` holds both principal points at their start values.

    ``pp_weight`` adds a weak prior pulling each principal point to its sensor centre
    (residual ``pp_weight * (u0 - c_x)`` in px: 100 px off costs as much as one point 1 px
    off). Over a microscope's few-degree field the principal point is nearly unobservable
    (it trades against the pose); without the prior it wanders by hundreds of pixels and
    tilts the camera frame by degrees, with no change of the reprojection error.
    """
    xy = np.asarray(grid_xy, np.float64)
    s = np.asarray(stage, np.float64).ravel()
    cu = np.asarray(cam_uv, np.float64)
    pu = np.asarray(proj_uv, np.float64)
    n = len(xy)
    if xy.shape != (n, 2) or s.shape != (n,) or cu.shape != (n, 2) or pu.shape != (n, 2):
        raise ValueError("refine_joint: grid_xy, stage, cam_uv, proj_uv must have matching lengths")
    cam_ok = np.isfinite(cu).all(axis=1)
    proj_ok = np.isfinite(pu).all(axis=1)
    if cam_ok.sum() < 14 or proj_ok.sum() < 14:
        raise ValueError(f"refine_joint: need >= 14 points per device, have camera "
                         f"{int(cam_ok.sum())}, projector {int(proj_ok.sum())}")
    a0 = np.asarray(stage_axis, np.float64)
    a0 = a0 / np.linalg.norm(a0)
    if a0[2] <= 0:
        raise ValueError("stage axis must have a positive z component in the grid frame")
    ang0 = a0[:2] / a0[2]

    free = np.ones(2 * _NP + 2, bool)
    sx_free = (bool(refine_sx), bool(refine_sx)) if np.ndim(refine_sx) == 0 else tuple(map(bool, refine_sx))
    for off, sxf in zip((0, _NP), sx_free):
        free[off + 1] = free[off + 2] = refine_pp
        free[off + 3] = refine_k1
        free[off + 4] = sxf
    free[2 * _NP:] = refine_axis
    full0 = np.r_[_pack(camera), _pack(projector), ang0]

    def split(p):
        full = full0.copy()
        full[free] = p
        return full

    def resid(p):
        full = split(p)
        cm = _unpack(camera, full[:_NP])
        pm = _unpack(projector, full[_NP:2 * _NP])
        Xw = world_points(xy, s, stage_axis_from_angles(*full[2 * _NP:]))
        rc = (cm.project(Xw[cam_ok]) - cu[cam_ok]).ravel()
        rp = (pm.project(Xw[proj_ok]) - pu[proj_ok]).ravel()
        prior = pp_weight * np.array([cm.u0 - (cm.width - 1) / 2.0, cm.v0 - (cm.height - 1) / 2.0,
                                      pm.u0 - (pm.width - 1) / 2.0, pm.v0 - (pm.height - 1) / 2.0])
        r = np.r_[rc, rp, prior]
        return np.where(np.isfinite(r), r, 1e6)

    p0 = full0[free]
    r0 = resid(p0)
    nc, npj = 2 * int(cam_ok.sum()), 2 * int(proj_ok.sum())
    init = (float(np.sqrt(np.mean(r0[:nc] ** 2) * 2)),
            float(np.sqrt(np.mean(r0[nc:nc + npj] ** 2) * 2)))
    method = "lm" if loss == "linear" else "trf"
    kw = dict(x_scale="jac", max_nfev=max_nfev * len(p0) if method == "lm" else max_nfev)
    if method == "trf":
        kw.update(loss=loss, f_scale=f_scale)
    sol = least_squares(resid, p0, method=method, **kw)
    full = split(sol.x)
    cm = _unpack(camera, full[:_NP])
    pm = _unpack(projector, full[_NP:2 * _NP])
    axis = stage_axis_from_angles(*full[2 * _NP:])
    Xw = world_points(xy, s, axis)
    rc = cm.project(Xw[cam_ok]) - cu[cam_ok]
    rp = pm.project(Xw[proj_ok]) - pu[proj_ok]
    return JointResult(camera=cm, projector=pm, stage_axis=axis, camera_residuals=rc,
                       projector_residuals=rp, initial_rms=init, nfev=int(sol.nfev),
                       success=bool(sol.success), message=str(sol.message))
