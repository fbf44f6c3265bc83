"""Projector-camera calibration math on exact synthetic correspondences.

A DLP-like projector (principal point below the DMD's bottom edge) and a distorted
camera; board corners projected exactly, then noise. Checks the separate Zhang
calibrations, the stereo start and the joint sparse bundle adjustment.
"""
import cv2
import numpy as np
import pytest

from slgui.core.calibration import LensModel, PoseData, calibrate_device, calibrate_rig
from slgui.core.calibration.boards import BoardSpec
from slgui.core.calibration.bundle import rodrigues
from slgui.core.lens import Lens
from slgui.core.rig import rotation_angle_deg

CAM = Lens(640, 480, [[800, 0, 322], [0, 801, 238], [0, 0, 1]], [-0.1, 0.05, 0.001, -0.0005, 0])
PROJ = Lens(1024, 768, [[1500, 0, 510], [0, 1500, 820], [0, 0, 1]], [0.02, 0, 0, 0, 0])
R_TRUE = rodrigues(np.radians([2, -15, 1]))[0]
T_TRUE = np.array([150.0, 5.0, 20.0])
OBJ = BoardSpec.parse("checker:9x7:15").object_points() - [60, 45, 0]


def make_poses(n=12, noise=0.05, seed=0, camera_only=(), parallel=False):
    rng = np.random.default_rng(seed)
    poses = []
    for i in range(n):
        rv = np.radians(rng.uniform(-30, 30, 3))
        if parallel:
            rv = np.radians([20.0, 10.0, 0.0])
        tv = np.array([rng.uniform(-40, 40), rng.uniform(-30, 30), rng.uniform(450, 600)])
        X = OBJ @ rodrigues(rv)[0].T + tv
        c = CAM.project(X) + rng.normal(0, noise, (len(X), 2))
        p = PROJ.project(X @ R_TRUE.T + T_TRUE) + rng.normal(0, noise, (len(X), 2))
        poses.append(PoseData(f"p{i}", OBJ, c, None if i in camera_only else p))
    return poses


def test_joint_solve_recovers_the_rig():
    rc = calibrate_rig(make_poses(), (640, 480), (1024, 768), LensModel(radial=2),
                       LensModel(radial=1, tangential=False))
    ba = rc.bundle
    assert ba.success
    for got, ref in ((ba.camera, CAM), (ba.projector, PROJ)):
        assert got.fx == pytest.approx(ref.fx, rel=2e-3) and got.fy == pytest.approx(ref.fy, rel=2e-3)
        assert abs(got.cx - ref.cx) < 3 and abs(got.cy - ref.cy) < 3
    assert ba.projector.cy > 768                    # DLP offset recovered
    assert rotation_angle_deg(ba.R, R_TRUE) < 0.3
    assert np.abs(ba.T - T_TRUE).max() < 1.0
    # every error within 4 reported standard deviations (the covariance is honest)
    # (rotation-vector parameters, the quantities the covariance is about)
    dR = np.degrees(cv2.Rodrigues(ba.R)[0].ravel() - cv2.Rodrigues(R_TRUE)[0].ravel())
    errs = {"camera.fx": ba.camera.fx - CAM.fx, "camera.cx": ba.camera.cx - CAM.cx,
            "camera.cy": ba.camera.cy - CAM.cy, "projector.fx": ba.projector.fx - PROJ.fx,
            "projector.cx": ba.projector.cx - PROJ.cx, "projector.cy": ba.projector.cy - PROJ.cy,
            **{f"T.{a}": e for a, e in zip("xyz", ba.T - T_TRUE)},
            **{f"R.{a}_deg": e for a, e in zip("xyz", dR)}}
    for k, e in errs.items():
        assert abs(e) < 4 * ba.std[k], (k, e, ba.std[k])
    # residuals at the noise level: 2-D RMS of N(0, 0.05) per axis is 0.05 sqrt(2)
    for r in (ba.camera_rms, ba.projector_rms, ba.stereo_rms):
        assert 0.05 < r < 0.085
    assert np.isfinite(ba.camera_view_rms).all() and ba.camera_view_rms.shape == (12,)
    assert {"camera.fx", "projector.cy", "T.z", "R.x_deg"} <= set(ba.std)
    # the separate calibrations start close; the joint one is at least as good
    assert abs(rc.projector_alone.lens.fx - PROJ.fx) < 0.01 * PROJ.fx


def test_camera_only_poses_and_fixed_camera():
    poses = make_poses(n=10, camera_only=(0, 1, 2))
    rc = calibrate_rig(poses, (640, 480), (1024, 768))
    assert list(rc.projector_pose_index) == list(range(3, 10))
    assert np.isnan(rc.bundle.projector_view_rms[:3]).all()
    assert np.isfinite(rc.bundle.camera_view_rms).all()
    fixed = calibrate_rig(make_poses(n=8), (640, 480), (1024, 768), camera_lens=CAM)
    assert np.array_equal(fixed.camera.K, CAM.K) and np.array_equal(fixed.camera.dist, CAM.dist)
    assert fixed.projector.fx == pytest.approx(PROJ.fx, rel=2e-3)
    assert not any(k.startswith("camera.") for k in fixed.bundle.std)


def test_linear_projector_model_and_robust_loss():
    poses = make_poses(n=10, noise=0.05, seed=2)
    # corrupt a few projector correspondences grossly (decoding errors)
    rng = np.random.default_rng(5)
    for p in poses[:4]:
        idx = rng.choice(len(OBJ), 3, replace=False)
        p.projector[idx] += rng.uniform(8, 15, (3, 2))
    robust = calibrate_rig(poses, (640, 480), (1024, 768), LensModel(radial=2),
                           LensModel.linear(), loss="soft_l1", f_scale=0.5)
    plain = calibrate_rig(poses, (640, 480), (1024, 768), LensModel(radial=2),
                          LensModel.linear(), loss="linear")
    assert np.array_equal(robust.projector.dist, np.zeros(5))
    err = lambda r: abs(r.projector.fx - PROJ.fx) + abs(r.projector.cy - PROJ.cy)  # noqa: E731
    assert err(robust) < 0.5 * err(plain)
    assert err(robust) < 6.0


def test_degenerate_and_too_few_poses_are_refused():
    with pytest.raises(ValueError, match="degenerate pose set: all 6 boards are parallel"):
        calibrate_rig(make_poses(n=6, parallel=True), (640, 480), (1024, 768))
    with pytest.raises(ValueError, match="at least 3"):
        calibrate_rig(make_poses(n=2), (640, 480), (1024, 768))
    with pytest.raises(ValueError, match="only 2 poses have >= 6 projector"):
        calibrate_rig(make_poses(n=5, camera_only=(0, 1, 2)), (640, 480), (1024, 768))
    with pytest.raises(ValueError, match="unknown robust loss"):
        calibrate_rig(make_poses(n=4), (640, 480), (1024, 768), loss="l2")
    with pytest.raises(ValueError, match="radial distortion terms must be 0..3"):
        LensModel(radial=4)


def test_lens_model_flags_and_packing():
    m = LensModel(radial=2, tangential=False, fix_aspect=True)
    assert m.names() == ["f", "cx", "cy", "k1", "k2"]
    lens = m.unpack(m.pack(CAM) * [1.01, 1, 1, 1, 1], CAM)
    assert lens.fx == pytest.approx(1.01 * CAM.fx) and lens.fy / lens.fx == pytest.approx(CAM.fy / CAM.fx)
    assert lens.dist[2] == lens.dist[3] == lens.dist[4] == 0
    assert LensModel.parse("radial1-notan") == LensModel(radial=1, tangential=False)
    assert LensModel.parse("linear").is_linear and not LensModel.parse("full").is_linear
    with pytest.raises(ValueError, match="unknown lens model"):
        LensModel.parse("fisheye")
    X = np.array([[10.0, -5.0, 400.0], [-30.0, 20.0, 500.0]])
    full = LensModel()
    assert np.allclose(full.project(full.pack(CAM), CAM, X), CAM.project(X))


def test_single_device_calibration_reports_per_view_errors_and_outliers():
    poses = make_poses(n=10, noise=0.05, seed=4)
    cam = [p.camera.copy() for p in poses]
    cam[6] = cam[6] + np.random.default_rng(1).normal(0, 1.0, cam[6].shape)   # a shaken view
    cal = calibrate_device([p.obj for p in poses], cam, (640, 480), LensModel(radial=2))
    assert cal.per_view_rms.shape == (10,)
    assert list(np.flatnonzero(cal.outliers)) == [6]
    assert cal.std["fx"] > 0 and cal.tilt_range_deg > 10
