"""Camera calibration on OpenCV's sample captures (read in place from ../shared/realdata).

Published references (README.txt of each folder): the left camera of the 9x6 stereo
chessboard set, 13 views, CALIB_FIX_ASPECT_RATIO: fx = fy = 535.91573, cx = 342.28315,
cy = 235.57083, avg reprojection error 0.39259 px, left02 the poor view; ChArUco 5x7
board, 24 inner corners in each of the four tutorial images.
"""
import cv2
import numpy as np
import pytest

from slgui.core.calibration import (BoardSpec, CalibrationSession, LensModel, PoseData,
                                    calibrate_rig)
from slgui.core.calibration.detect import detect_board
from slgui.core.calibration.session import CalibrationOptions
from slgui.io.opencv_yaml import load_camera_yaml

PUBLISHED_LEFT = dict(fx=535.91573, fy=535.91573, cx=342.28315, cy=235.57083, rms=0.39259)
FRAMES = ["01", "02", "03", "04", "05", "06", "07", "08", "09", "11", "12", "13", "14"]


@pytest.fixture(scope="module")
def chess(realdata):
    d = realdata / "opencv_chessboard_9x6_stereo"
    board = BoardSpec.parse("checker:9x6:25")
    left = {f: cv2.imread(str(d / f"left{f}.jpg"), cv2.IMREAD_GRAYSCALE) for f in FRAMES}
    right = {f: cv2.imread(str(d / f"right{f}.jpg"), cv2.IMREAD_GRAYSCALE) for f in FRAMES}
    return d, board, left, right


def _session(board, images, model):
    s = CalibrationSession(board, options=CalibrationOptions(camera_model=model))
    for name, img in images.items():
        s.add_camera_view(img, name=f"left{name}")
    return s


def test_left_camera_matches_opencv_published(chess):
    d, board, left, _ = chess
    s = _session(board, left, LensModel(fix_aspect=True))
    res = s.solve()
    pub = load_camera_yaml(d / "opencv_reference" / "left_intrinsics.yml")
    assert pub.fx == pytest.approx(PUBLISHED_LEFT["fx"], abs=1e-4)      # reference read right
    K = res.camera.K
    for got, ref in ((K[0, 0], pub.fx), (K[1, 1], pub.fy), (K[0, 2], pub.cx), (K[1, 2], pub.cy)):
        assert abs(got - ref) <= 0.003 * ref
    assert K[0, 0] == pytest.approx(K[1, 1], rel=1e-12)                  # aspect fixed
    assert abs(res.camera_rms - PUBLISHED_LEFT["rms"]) <= 0.02
    # per-view errors: left02 is the poor view and gets flagged
    assert res.outlier_views == ["left02"]
    errs = {v["name"]: v["camera_rms_px"] for v in res.per_view}
    assert errs["left02"] > 1.0 and max(v for k, v in errs.items() if k != "left02") < 0.5
    cov = s.coverage()["camera"]
    assert 0.4 < cov.cell_fraction <= 1.0 and 0.3 < cov.hull_fraction <= 1.0
    # dropping the flagged view and re-solving lowers the RMS
    s.set_enabled("left02", False)
    res2 = s.solve()
    assert res2.camera_rms < res.camera_rms - 0.1 and "left02" not in res2.names


def test_user_flags_change_the_model(chess):
    _, board, left, _ = chess
    few = {k: left[k] for k in FRAMES[:8]}
    r0 = _session(board, few, LensModel(radial=2, tangential=False)).solve()
    assert r0.camera.dist[2] == 0 and r0.camera.dist[3] == 0 and r0.camera.dist[4] == 0
    assert r0.camera.fx != pytest.approx(r0.camera.fy, rel=1e-9)
    r1 = _session(board, few, LensModel(radial=1, tangential=True)).solve()
    assert r1.camera.dist[1] == 0 and r1.camera.dist[4] == 0 and r1.camera.dist[2] != 0
    assert r1.metadata["camera"]["model"]["radial"] == 1


def test_stereo_pair_calibrates_with_the_joint_solver(chess):
    """The two cameras as a 'rig' (second camera in the projector slot)."""
    _, board, left, right = chess
    poses = []
    for f in FRAMES:
        dl, dr = detect_board(left[f], board), detect_board(right[f], board)
        poses.append(PoseData(f, dl.object_points, dl.points, dr.points))
    rc = calibrate_rig(poses, (640, 480), (640, 480), LensModel(), LensModel())
    ba = rc.bundle
    # OpenCV stereoCalibrate (fixed intrinsics): RMS 0.447, T = (-3.344, 0.042, 0.053) squares
    assert ba.stereo_rms < 0.447
    assert ba.T[0] == pytest.approx(-3.344 * 25, rel=0.01)
    assert abs(ba.T[1]) < 3 and abs(ba.T[2]) < 3
    ang = np.degrees(np.linalg.norm(cv2.Rodrigues(ba.R)[0]))
    assert ang < 1.0
    assert ba.projector.fx == pytest.approx(542.3, rel=0.01)      # right camera, README


def test_charuco_finds_all_24_corners_and_calibrates(realdata):
    d = realdata / "opencv_charuco_5x7"
    board = BoardSpec.parse("charuco:5x7:40:20:DICT_6X6_250")
    s = CalibrationSession(board)
    for k in range(4):
        img = cv2.imread(str(d / f"img_{k:02d}.jpg"))          # colour JPEG
        rec = s.add_camera_view(img, name=f"img_{k:02d}")
        assert rec.n_camera == 24 and rec.detection.complete
        assert list(rec.detection.ids) == list(range(24))
    res = s.solve()
    pub = load_camera_yaml(d / "tutorial_camera_charuco.yml")
    assert res.camera_rms < 0.3
    # four views constrain the focal length weakly (README: OpenCV itself lands ~1 % off)
    assert res.camera.fx == pytest.approx(pub.fx, rel=0.03)
    assert res.camera.cx == pytest.approx(pub.cx, abs=10)
