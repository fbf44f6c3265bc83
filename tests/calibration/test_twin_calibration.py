"""Full projector-camera calibration on the digital twin against its true rig.

Sixteen board poses (11x8 corners, 7 mm; tilts up to 45 deg) are rendered at the macro
twin's default 640x480 camera and default noise under the multi-frequency pattern set on
both axes, decoded by the real decoder and calibrated through the session (camera by
Zhang, projector as an inverse camera with local-homography corners, joint bundle
adjustment). Corners are refined on a 1 px Gaussian-smoothed image: the twin renders
edges without optical blur (2x supersampled), and smoothing removes their staircase.
Then a twin sphere is scanned with the recovered rig.
"""
import numpy as np
import pytest
from scipy import ndimage

from slgui.core.calibration import BoardSpec, CalibrationOptions, CalibrationSession
from slgui.core.evaluate.fit import fit_sphere
from slgui.core.patterns import make_preset
from slgui.core.pipeline import reconstruct
from slgui.core.rig import rotation_angle_deg
from slgui.io.rigfile import load_rig, save_rig
from slgui.sim import TwinRig, scenes

COLS, ROWS, SQUARE = 11, 8, 7.0


@pytest.fixture(scope="module")
def calibrated():
    twin = TwinRig.macro(camera="640x480", seed=0)
    ps = make_preset("multifreq-xy", 1024, 768)
    board = scenes.checkerboard(COLS, ROWS, square=SQUARE)
    poses = scenes.board_poses(board, n=16, seed=1, lateral=10, depth_range=60, max_tilt_deg=45)
    s = CalibrationSession(BoardSpec("checker", COLS, ROWS, SQUARE), ps,
                           CalibrationOptions(subpix_blur_px=1.0))
    truth, skipped = {}, []
    for k, pose in enumerate(poses):
        scene = scenes.checkerboard(COLS, ROWS, square=SQUARE, pose=pose)
        frames = twin.capture_set(twin.view(scene), ps)
        try:
            rec = s.add_pose(frames, name=f"pose{k:02d}")
        except ValueError as e:            # board partly outside the camera's view
            skipped.append(str(e))
            continue
        X = np.asarray(scene.truth("features"))
        truth[rec.name] = (twin.rig.camera.project(X),
                           twin.rig.projector.project(twin.rig.to_projector(X)))
    res = s.solve()
    return twin, ps, s, res, truth, skipped


def test_enough_poses_with_accurate_corners(calibrated):
    _, _, s, _, truth, skipped = calibrated
    assert len(s.poses) >= 10 and len(skipped) <= 3
    for rec in s.poses:
        tc, tp = truth[rec.name]
        if np.linalg.norm(rec.camera_points[0] - tc[0]) > np.linalg.norm(rec.camera_points[0] - tc[-1]):
            tc, tp = tc[::-1], tp[::-1]          # 180-degree corner order: same points
        assert rec.n_projector == rec.n_camera == COLS * ROWS
        ec = np.sqrt(np.mean(np.sum((rec.camera_points - tc) ** 2, axis=1)))
        ep = np.sqrt(np.mean(np.sum((rec.projector_points - tp) ** 2, axis=1)))
        assert ec < 0.08 and ep < 0.1, (rec.name, ec, ep)


def test_recovered_rig_matches_the_truth(calibrated, capsys):
    twin, _, s, res, _, _ = calibrated
    tr = twin.rig
    rows = []
    for name, got, ref in (("camera", res.camera, tr.camera), ("projector", res.projector, tr.projector)):
        df = max(abs(got.fx / ref.fx - 1), abs(got.fy / ref.fy - 1))
        dp = max(abs(got.cx - ref.cx), abs(got.cy - ref.cy))
        rows.append(f"{name} focal {100 * df:.4f} %, principal point {dp:.2f} px")
        assert df <= 1e-3 and dp <= 1.0, rows[-1]
    dR = rotation_angle_deg(res.rig.R, tr.R)
    dT = np.abs(res.rig.T - tr.T).max()
    with capsys.disabled():
        print(f"\ntwin calibration ({len(res.names)} poses): " + "; ".join(rows)
              + f"; R {dR:.4f} deg; T {dT:.4f} mm; RMS camera {res.camera_rms:.3f}, "
              f"projector {res.projector_rms:.3f}, stereo {res.stereo_rms:.3f} px")
    assert dR <= 0.02 and dT <= 0.1
    assert res.camera_rms <= 0.1 and res.projector_rms <= 0.15
    assert res.projector.cy > 700                     # DLP offset (truth 701.8) kept
    assert res.outlier_views == []
    cov = s.coverage()
    assert cov["camera"].cell_fraction > 0.8 and cov["projector"].hull_fraction > 0.4


def test_sphere_scanned_with_the_recovered_rig(calibrated, tmp_path, capsys):
    _, ps_cal, _, res, _, _ = calibrated
    p = tmp_path / "twin_rig.json"
    save_rig(res.rig, p, name="twin")
    rig = load_rig(p)
    assert rig.extra["calibration"]["n_poses"] == len(res.names)
    twin = TwinRig.macro(camera="640x480", seed=5)
    scene = scenes.make("sphere")
    view = twin.view(scene)
    ps = make_preset("multifreq", 1024, 768)
    scan = reconstruct(rig, ps, twin.capture_set(view, ps))
    on = ndimage.binary_erosion(view.region("sphere"), iterations=2) & scan.valid
    fit = fit_sphere(scan.points[on])
    r_true = scene.truth("radius")
    err = abs(fit.radius / r_true - 1)
    with capsys.disabled():
        print(f"twin sphere with the calibrated rig: radius {fit.radius:.4f} mm vs {r_true} "
              f"({100 * err:.4f} %), fit RMS {1000 * fit.rms:.1f} um")
    assert err <= 5e-4
