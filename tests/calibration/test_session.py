"""Calibration session: pose bookkeeping and clear messages for bad input."""
import cv2
import numpy as np
import pytest

from slgui.core.calibration import (BoardNotFoundError, BoardSpec, CalibrationOptions,
                                    CalibrationSession)
from slgui.core.patterns import graycode_set

BOARD = BoardSpec.parse("checker:9x6:25")


@pytest.fixture(scope="module")
def left(realdata):
    d = realdata / "opencv_chessboard_9x6_stereo"
    return [cv2.imread(str(d / f"left{k:02d}.jpg"), cv2.IMREAD_GRAYSCALE) for k in (1, 3, 4, 5, 6)]


def test_live_pose_figures_and_editing(left):
    s = CalibrationSession(BOARD)
    rec = s.add_camera_view(left[0], name="a")
    assert rec.n_camera == 54 and rec.projector is None and rec.board_source == "image"
    assert 0.05 < rec.camera_hull_fraction < 1 and rec.camera_plane_rms < 5
    assert np.isnan(rec.camera_rms)                       # no solve yet
    for k, img in enumerate(left[1:]):
        s.add_camera_view(img)
    assert [p.name for p in s.poses] == ["a", "pose_01", "pose_02", "pose_03", "pose_04"]
    assert s.tilt_range_deg() > 10
    with pytest.raises(ValueError, match="already in the session"):
        s.add_camera_view(left[0], name="a")
    res = s.solve()
    assert res.rig is None and np.isnan(res.projector_rms) and len(res.per_view) == 5
    assert all(np.isfinite(p.camera_rms) for p in s.poses)
    s.set_enabled("pose_01", False)
    assert s.last_result is None
    res2 = s.solve()
    assert "pose_01" not in res2.names and np.isnan(s.pose("pose_01").camera_rms)
    s.remove("pose_02")
    assert len(s.poses) == 4 and len(s.active) == 3
    with pytest.raises(ValueError, match="no pose named"):
        s.pose("pose_02")
    s.remove("pose_03")
    with pytest.raises(ValueError, match="2 usable poses; at least 3"):
        s.solve()


def test_degenerate_pose_set_is_explained(left):
    s = CalibrationSession(BOARD)
    for k in range(3):              # the same view three times: all boards parallel
        s.add_camera_view(left[0], name=f"same{k}")
    with pytest.raises(ValueError, match="degenerate pose set: all 3 boards are parallel"):
        s.solve()


def test_wrong_image_size_and_board_not_found(left):
    s = CalibrationSession(BOARD, camera_size=(1280, 1024))
    with pytest.raises(ValueError, match="is 640x480 but the session's camera images are 1280x1024"):
        s.add_camera_view(left[0], name="small")
    s = CalibrationSession(BOARD)
    with pytest.raises(BoardNotFoundError, match="pose 'blank'.*checker:9x6:25 board not found"):
        s.add_camera_view(np.full((480, 640), 200, np.uint8), name="blank")
    assert s.poses == []


def test_pattern_pose_checks_frames_before_decoding():
    ps = graycode_set(1024, 768)
    s = CalibrationSession(BoardSpec.parse("checker:9x7:75"), ps)
    frames = {n: np.zeros((48, 64), np.uint8) for n in ps.names}
    short = {n: f for n, f in frames.items() if n not in ("vg_b3", "vg_b3i", "white")}
    with pytest.raises(ValueError, match=r"pose 'p0': 3 of 42 frames missing \(vg_b3, vg_b3i, white\)"):
        s.add_pose(short, name="p0")
    mixed = dict(frames, vg_b2=np.zeros((50, 64), np.uint8))
    with pytest.raises(ValueError, match="frame 'vg_b2' is 64x50"):
        s.add_pose(mixed, name="p1")
    with pytest.raises(BoardNotFoundError, match="not found in the white frame or the mean image"):
        s.add_pose(frames, name="p2")
    with pytest.raises(ValueError, match="2-D grey image"):
        s.add_pose(dict(frames, white=np.zeros((48, 64, 3), np.uint8)), name="p3")
    cam_only = CalibrationSession(BOARD)
    with pytest.raises(ValueError, match="no pattern set"):
        cam_only.add_pose(frames)


def test_decoded_pose_validation(left):
    s = CalibrationSession(BOARD)
    u = np.zeros((480, 640), np.float32)
    with pytest.raises(ValueError, match="projector size unknown"):
        s.add_decoded_pose(left[0], u, u)
    s = CalibrationSession(BOARD, projector_size=(1024, 768))
    with pytest.raises(ValueError, match="u map is"):
        s.add_decoded_pose(left[0], u[:10], u)
    # a constant map (nothing decoded usefully) gives no projector points: a camera-only pose
    rec = s.add_decoded_pose(left[0], u, u, name="flat")
    assert rec.n_camera == 54 and rec.n_projector == 0
    assert rec.warnings == ["54 of 54 corners have no projector correspondence (shadow, low "
                            "modulation or outside the projector)",
                            "too few projector correspondences: this pose only constrains "
                            "the camera"]


def test_options_are_validated():
    with pytest.raises(ValueError, match="unknown projector-corner method"):
        CalibrationOptions(corner_method="nearest")
    with pytest.raises(ValueError, match="board source"):
        CalibrationOptions(board_source="black")
    with pytest.raises(ValueError, match="min_patch_fraction"):
        CalibrationOptions(min_patch_fraction=0)


def test_board_in_the_mean_image_of_a_phase_only_pattern_set():
    """No white frame: the board is found in the decoded mean image; its corners get
    projector coordinates from both phase maps (direct and local homography)."""
    import math

    from slgui.core.patterns import multifreq_set

    from .test_boards import _board_image

    ps = multifreq_set(256, 192, fringes=(1, 8), steps=4, axes=("u", "v"), white_black=False)
    board = BoardSpec.parse("checker:9x6:10")
    albedo = cv2.GaussianBlur(_board_image(board), (0, 0), 0.8).astype(np.float64) / 255
    h, w = albedo.shape
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    u, v = 0.45 * x + 0.05 * y + 3.0, 0.02 * x + 0.40 * y + 2.0
    frames = {}
    for f in ps.frames:
        a = math.radians(f.angle_deg)
        s = u * math.cos(a) + v * math.sin(a)
        lin = f.offset + f.amplitude * np.cos(2 * np.pi * s / f.period + f.shift)
        frames[f.name] = np.clip(np.rint(10 + 230 * (0.1 + 0.9 * albedo) * lin), 0, 255).astype(np.uint8)
    for method, tol in (("homography", 0.05), ("direct", 0.1)):
        s = CalibrationSession(board, ps, CalibrationOptions(corner_method=method))
        rec = s.add_pose(frames, name="p")
        assert rec.board_source == "mean" and rec.n_camera == 54 and rec.n_projector == 54
        c = rec.camera_points
        truth = np.stack([0.45 * c[:, 0] + 0.05 * c[:, 1] + 3.0,
                          0.02 * c[:, 0] + 0.40 * c[:, 1] + 2.0], axis=1)
        assert np.abs(rec.projector_points - truth).max() < tol, method
    with pytest.raises(ValueError, match="no white frame"):
        CalibrationSession(board, ps, CalibrationOptions(board_source="white")).add_pose(frames)
