"""Calibration targets render where their true features project: OpenCV finds the corners,
circles and ChArUco corners at the ground-truth positions (sub-pixel)."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from slgui.sim import TwinRig, scenes

from .helpers import uniform


@pytest.fixture(scope="module")
def twin():
    # pixel integration 4x4 so hard texture edges are anti-aliased like a real sensor
    return TwinRig.macro(camera=(320, 240), seed=11, supersample=4)


def _white(twin, scene):
    view = twin.view(scene)
    return view, twin.capture(view, uniform(twin, 1.0), exposure=1.2)


def _truth_px(twin, scene):
    return twin.rig.camera.project(scene.features)


def test_checkerboard_corners_at_truth(twin):
    board = scenes.checkerboard(9, 6, 8.0, pose=scenes.pose(rx=15, ry=-20, rz=5, t=(-30, -18, 356)))
    view, img = _white(twin, board)
    ok, corners = cv2.findChessboardCorners(img, (9, 6))
    assert ok
    corners = cv2.cornerSubPix(img, corners, (5, 5), (-1, -1),
                               (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 50, 1e-4))
    c = corners.reshape(-1, 2)
    t = _truth_px(twin, board)
    if np.linalg.norm(c[0] - t[0]) > np.linalg.norm(c[0] - t[-1]):
        c = c[::-1]                                   # OpenCV may start at the other end
    e = c - t
    err = np.linalg.norm(e, axis=1)
    # cornerSubPix itself scatters ~0.05-0.09 px even on exact-area synthetic boards;
    # no bias (a pixel-centre or scale error would show as a mean offset)
    assert err.max() < 0.2, err.max()
    assert np.sqrt((err ** 2).mean()) < 0.1
    assert np.linalg.norm(e.mean(axis=0)) < 0.02


def test_asymmetric_circle_grid_centres_at_truth(twin):
    grid = scenes.circle_grid(4, 11, 5.0, asymmetric=True,
                              pose=scenes.pose(rx=10, ry=12, rz=90, t=(25, -15, 350)))
    view, img = _white(twin, grid)
    ok, centres = cv2.findCirclesGrid(img, (4, 11), flags=cv2.CALIB_CB_ASYMMETRIC_GRID)
    assert ok
    c = centres.reshape(-1, 2)
    t = _truth_px(twin, grid)
    # match each detection to its nearest true centre (OpenCV ordering may differ)
    d = np.linalg.norm(c[:, None, :] - t[None, :, :], axis=2)
    err = d.min(axis=1)
    assert len(set(d.argmin(axis=1))) == len(t)
    assert err.max() < 0.25, err.max()


def test_charuco_corners_at_truth(twin):
    board = scenes.charuco(7, 5, 12.0, 9.0, "DICT_5X5_100",
                           pose=scenes.pose(rx=-15, ry=20, t=(-42, -30, 360)))
    view, img = _white(twin, board)
    dic = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_5X5_100)
    cb = cv2.aruco.CharucoBoard((7, 5), 12.0, 9.0, dic)
    det = cv2.aruco.CharucoDetector(cb)
    corners, ids, _, _ = det.detectBoard(img)
    assert ids is not None and len(ids) >= 20
    t = _truth_px(twin, board)
    err = np.linalg.norm(corners.reshape(-1, 2) - t[ids.ravel()], axis=1)
    assert err.max() < 0.3, err.max()
    assert np.median(err) < 0.1


def test_dot_grid_tolerance_moves_the_true_centres():
    g0 = scenes.dot_grid(tolerance=0.0)
    g1 = scenes.dot_grid(tolerance=0.001, seed=4)
    d = g1.features - g0.features
    assert np.abs(d).max() <= 0.001 + 1e-15
    assert np.abs(d).max() > 0.0009
    np.testing.assert_allclose(g1.nominal_points, g0.object_points)
    assert g1.pitch == 0.125 and g1.diameter == 0.0625


def test_dot_grid_dots_are_dark_where_truth_says(micro_small):
    grid = scenes.dot_grid(tolerance=0.001, seed=2)
    view = micro_small.view(grid)
    img = micro_small.capture(view, uniform(micro_small, 1.0)).astype(float)
    px = micro_small.rig.camera.project(grid.features)
    h, w = img.shape
    inside = (px[:, 0] > 8) & (px[:, 0] < w - 9) & (px[:, 1] > 8) & (px[:, 1] < h - 9)
    inside &= view.valid[np.clip(np.rint(px[:, 1]).astype(int), 0, h - 1),
                         np.clip(np.rint(px[:, 0]).astype(int), 0, w - 1)]
    assert inside.sum() >= 6
    # dot centroid (dark-weighted, local window) against the projected true centre
    for u, v in px[inside]:
        ui, vi = int(round(u)), int(round(v))
        win = img[vi - 8:vi + 9, ui - 8:ui + 9]
        wgt = np.clip(win.max() - win, 0, None)
        wgt = np.where(wgt > 0.5 * wgt.max(), wgt, 0)
        yy, xx = np.mgrid[vi - 8:vi + 9, ui - 8:ui + 9]
        cu, cv = (wgt * xx).sum() / wgt.sum(), (wgt * yy).sum() / wgt.sum()
        assert np.hypot(cu - u, cv - v) < 0.3


def test_board_poses_keep_the_board_in_view(twin):
    board = scenes.checkerboard(9, 6, 8.0)
    poses = scenes.board_poses(board, n=12, seed=1, max_tilt_deg=30, camera=twin.rig.camera)
    assert len(poses) == 12
    tilts = []
    for R, t in poses:
        placed = scenes.checkerboard(9, 6, 8.0, pose=(R, t))
        px = twin.rig.camera.project(placed.features)
        assert (px[:, 0] > 0).all() and (px[:, 0] < 319).all()
        assert (px[:, 1] > 0).all() and (px[:, 1] < 239).all()
        tilts.append(np.degrees(np.arccos(R[2, 2])))
    assert max(tilts) > 15 and np.std(tilts) > 3
    with pytest.raises(ValueError, match="in-view poses"):
        scenes.board_poses(scenes.checkerboard(20, 15, 8.0), n=3, camera=twin.rig.camera,
                           max_tries=50)
