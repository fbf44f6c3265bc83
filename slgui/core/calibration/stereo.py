"""Projector-camera calibration from board poses: separate, stereo, then joint.

1. The camera is calibrated from the board corners it sees (Zhang, via OpenCV).
2. The projector is calibrated as an inverse camera from the same corners carried into
   the projector image by the decoded phase maps (thesis 3.2.3).
3. Stereo extrinsics: each pose gives the camera's and the projector's extrinsic matrix
   with respect to the board, ``M_C = [R_C T_C]`` and ``M_P = [R_P T_P]`` (thesis eqs.
   17-18); every pose seen by both gives ``R_i = R_p,i R_c,i^T`` and
   ``T_i = t_p,i - R_i t_c,i``; their chordal mean / median start the joint solve.
4. Joint bundle adjustment of both lenses, ``R, T`` and all board poses
   (:func:`slgui.core.calibration.bundle.bundle_adjust`).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..lens import Lens
from .bundle import BundleResult, Observations, bundle_adjust, rodrigues
from .camera import DeviceCalibration, calibrate_device, flag_outlier_views
from .model import LensModel

__all__ = ["PoseData", "RigCalibration", "calibrate_rig", "mean_extrinsics"]


@dataclass(frozen=True, eq=False)
class PoseData:
    """One board pose: board points, their camera pixels and projector pixels (NaN = none)."""

    name: str
    obj: np.ndarray                 # (n, 3) board points
    camera: np.ndarray              # (n, 2)
    projector: np.ndarray | None    # (n, 2) NaN rows where no correspondence; None = camera only

    @property
    def projector_mask(self) -> np.ndarray:
        if self.projector is None:
            return np.zeros(len(self.obj), bool)
        return np.isfinite(self.projector).all(axis=1)


@dataclass(frozen=True, eq=False)
class RigCalibration:
    camera_alone: DeviceCalibration
    projector_alone: DeviceCalibration
    bundle: BundleResult
    names: tuple[str, ...]
    projector_pose_index: np.ndarray    # poses used for the projector (indices into names)
    camera_outliers: np.ndarray         # (n,) bool, from joint per-view errors
    projector_outliers: np.ndarray      # (n,) bool (False where no projector points)

    @property
    def camera(self) -> Lens:
        return self.bundle.camera

    @property
    def projector(self) -> Lens:
        return self.bundle.projector


def mean_extrinsics(Rs: np.ndarray, Ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chordal L2 mean of rotations ``(n, 3, 3)`` and component-wise median of ``(n, 3)``."""
    U, _, Vt = np.linalg.svd(np.sum(Rs, axis=0))
    R = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
    return R, np.median(np.asarray(Ts), axis=0)


def calibrate_rig(poses: list[PoseData], camera_size: tuple[int, int],
                  projector_size: tuple[int, int], camera_model: LensModel = LensModel(),
                  projector_model: LensModel = LensModel(), loss: str = "soft_l1",
                  f_scale: float = 1.0, camera_lens: Lens | None = None,
                  min_projector_points: int = 6) -> RigCalibration:
    """Full projector-camera calibration from ``poses`` (see module doc).

    ``camera_lens`` given: the camera intrinsics are held fixed at it (a prior camera
    calibration). Poses with fewer than ``min_projector_points`` projector correspondences
    only constrain the camera.
    """
    if len(poses) < 3:
        raise ValueError(f"{len(poses)} usable poses; at least 3 are needed")
    cam = calibrate_device([p.obj for p in poses], [p.camera for p in poses], camera_size,
                           camera_model, what="camera", initial=camera_lens)
    pidx = np.array([i for i, p in enumerate(poses)
                     if p.projector_mask.sum() >= min_projector_points], dtype=np.int64)
    if len(pidx) < 3:
        raise ValueError(f"only {len(pidx)} poses have >= {min_projector_points} projector "
                         "correspondences; at least 3 are needed for the projector")
    proj = calibrate_device([poses[i].obj[poses[i].projector_mask] for i in pidx],
                            [poses[i].projector[poses[i].projector_mask] for i in pidx],
                            projector_size, projector_model, what="projector")
    Rc, Rp = rodrigues(cam.rvecs[pidx]), rodrigues(proj.rvecs)
    Rrel = Rp @ np.transpose(Rc, (0, 2, 1))
    Trel = proj.tvecs - np.einsum("nij,nj->ni", Rrel, cam.tvecs[pidx])
    R0, T0 = mean_extrinsics(Rrel, Trel)

    cam_lens = cam.lens if camera_lens is None else camera_lens
    n = len(poses)
    pose_c = np.concatenate([np.full(len(p.obj), i) for i, p in enumerate(poses)])
    cam_obs = Observations(pose_c, np.concatenate([p.obj for p in poses]),
                           np.concatenate([p.camera for p in poses]))
    sel = [(i, poses[i].projector_mask) for i in pidx]
    proj_obs = Observations(np.concatenate([np.full(m.sum(), i) for i, m in sel]),
                            np.concatenate([poses[i].obj[m] for i, m in sel]),
                            np.concatenate([poses[i].projector[m] for i, m in sel]))
    rv, tv = cam.rvecs.copy(), cam.tvecs.copy()
    if camera_lens is not None:   # re-seat the board poses under the fixed camera lens
        for i, p in enumerate(poses):
            ok, r, t = cv2.solvePnP(p.obj, p.camera, camera_lens.K, camera_lens.dist)
            if ok:
                rv[i], tv[i] = r.ravel(), t.ravel()
    ba = bundle_adjust(cam_lens, proj.lens, R0, T0, rv, tv, cam_obs, proj_obs,
                       camera_model, projector_model, loss=loss, f_scale=f_scale,
                       fix_camera=camera_lens is not None)
    p_out = np.zeros(n, bool)
    pv = ba.projector_view_rms[pidx]
    p_out[pidx] = flag_outlier_views(pv)
    return RigCalibration(camera_alone=cam, projector_alone=proj, bundle=ba,
                          names=tuple(p.name for p in poses), projector_pose_index=pidx,
                          camera_outliers=flag_outlier_views(ba.camera_view_rms),
                          projector_outliers=p_out)
