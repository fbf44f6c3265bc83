"""Calibration targets: textured planes with a known pose and exact feature positions.

Board frame as OpenCV's calibration uses it: features on ``Z = 0``, ``x`` along a row,
``y`` down the rows; the board's front face is seen from its ``-Z`` side, so with
``R = I`` it faces the camera. ``pose = (R, t)`` maps board -> camera frame
(``X_cam = R X_board + t``); the default centres the feature grid on the optical axis at
the twin's stand-off. Object-point conventions match ``slgui.core.calibration.boards``:

checkerboard   corner (i, j) at ``(j s, i s)``, ``cols x rows`` inner corners
circle grid    symmetric ``(j s, i s)``; asymmetric ``((2 j + i % 2) s, i s)``
ChArUco        chessboard corners from ``cv2.aruco.CharucoBoard`` (origin: board corner)
dot grid       ``(j p, i p)`` (Edmund fixed-frequency grid, thesis Table 18)

Truth entries (camera frame): ``features`` (N, 3), ``board_pose`` (R, t), ``normal``;
frame-independent: ``object_points`` (N, 3), ``pattern_size``.
"""
from __future__ import annotations

import numpy as np

from .base import Material, Scene, Truth, as_rotation
from .parts import STANDOFF_MM
from .primitives import FACE_MAIN, PlaneSurface
from .textures import Bitmap, Checker, Dots

__all__ = ["checkerboard", "circle_grid", "thesis_circle_plane", "charuco", "dot_grid",
           "target_pose"]


def target_pose(object_points: np.ndarray, distance: float = STANDOFF_MM, R=None,
                offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Pose putting the centre of ``object_points`` at ``(0, 0, distance) + offset``,
    rotated by ``R`` about that centre (camera frame)."""
    Rm = np.eye(3) if R is None else as_rotation(R, "target rotation")
    c = 0.5 * (object_points.min(axis=0) + object_points.max(axis=0))
    target = np.array([0.0, 0.0, float(distance)]) + np.asarray(offset, float)
    return Rm, target - Rm @ c


def _target_scene(name, texture, extent, obj, pose, extra_truth=None, pattern_size=None,
                  distance=STANDOFF_MM, description=""):
    if pose is None:
        R, t = target_pose(obj, distance)
    else:
        R, t = pose
        R = as_rotation(R, "target rotation")
        t = np.asarray(t, float).ravel()
        if t.shape != (3,):
            raise ValueError("target translation must have 3 values")
    surf = PlaneSurface(name=name, material=Material(albedo=texture), bounds=extent)
    truth = {"features": Truth("points", obj),
             "object_points": Truth("value", obj.copy()),
             "board_pose": Truth("pose", (np.eye(3), np.zeros(3))),
             "normal": Truth("vector", (0.0, 0.0, -1.0)),
             "pattern_size": Truth("value", pattern_size),
             "extent": Truth("value", tuple(extent))}
    truth.update(extra_truth or {})
    return Scene(name, [surf], truth, {"board": (0, FACE_MAIN)}, R=R, t=t,
                 description=description)


def checkerboard(cols=9, rows=6, square=4.0, pose=None, margin=None, distance=STANDOFF_MM,
                 dark=0.05, light=0.9) -> Scene:
    """Chessboard with ``cols x rows`` inner corners of ``square`` mm (thesis: 4 mm checkers,
    ch. 3 calibration). ``margin`` (default one square) of white around the squares."""
    if cols < 2 or rows < 2 or not square > 0:
        raise ValueError("checkerboard needs >= 2x2 inner corners and square > 0")
    s = float(square)
    mg = s if margin is None else float(margin)
    j, i = np.meshgrid(np.arange(cols), np.arange(rows))
    obj = np.stack([j.ravel() * s, i.ravel() * s, np.zeros(cols * rows)], 1)
    extent = (-s - mg, cols * s + mg, -s - mg, rows * s + mg)
    tex = Checker(cols, rows, s, dark=dark, light=light, margin_albedo=light)
    return _target_scene("checkerboard", tex, extent, obj, pose, pattern_size=(cols, rows),
                         distance=distance,
                         description=f"checkerboard {cols}x{rows} inner corners, {s:g} mm")


def circle_grid(cols=4, rows=11, spacing=5.0, diameter=None, asymmetric=True, pose=None,
                margin=None, distance=STANDOFF_MM, dark=0.05, light=0.9) -> Scene:
    """Dark circles on white; ``cols`` circles per row, ``rows`` rows (OpenCV layout).

    Symmetric: circle (i, j) at ``(j s, i s)``; asymmetric: ``((2 j + i % 2) s, i s)``.
    ``diameter`` defaults to ``s`` (asymmetric) or ``s / 2`` (symmetric).
    """
    if cols < 2 or rows < 2 or not spacing > 0:
        raise ValueError("circle grid needs >= 2x2 circles and spacing > 0")
    s = float(spacing)
    dia = (s if asymmetric else s / 2) if diameter is None else float(diameter)
    if not 0 < dia < (2 * s if asymmetric else s) * 0.999:
        raise ValueError(f"circle diameter {dia} mm overlaps neighbours at spacing {s} mm")
    j, i = np.meshgrid(np.arange(cols), np.arange(rows))
    jj = (2 * j + (i % 2)) if asymmetric else j
    obj = np.stack([jj.ravel() * s, i.ravel() * s, np.zeros(cols * rows)], 1)
    nx = 2 * cols if asymmetric else cols
    present = np.zeros((rows, nx), bool)
    present[i.ravel(), jj.ravel()] = True
    tex = Dots(s, s, nx, rows, dia, present=present, dot=dark, background=light)
    mg = s if margin is None else float(margin)
    extent = (-mg - dia / 2, obj[:, 0].max() + mg + dia / 2, -mg - dia / 2,
              obj[:, 1].max() + mg + dia / 2)
    kind = "asymmetric" if asymmetric else "symmetric"
    return _target_scene("circle-grid", tex, extent, obj, pose, pattern_size=(cols, rows),
                         distance=distance,
                         extra_truth={"diameter": Truth("value", dia),
                                      "asymmetric": Truth("value", bool(asymmetric))},
                         description=f"{kind} circle grid {cols}x{rows}, {s:g} mm")


def thesis_circle_plane(pose=None, spacing=8.0, diameter=4.0, distance=STANDOFF_MM) -> Scene:
    """The thesis' 12 x 10 circle plane (4.5, Fig. 49) used with the linear stage for
    error compensation. Its spacing was lost from the text; 8 mm spans 88 x 72 mm, inside
    the 95 x 75 mm working volume of Table 2."""
    sc = circle_grid(12, 10, spacing, diameter, asymmetric=False, pose=pose, distance=distance)
    sc.name = "thesis-circle-plane"
    return sc


def charuco(cols=7, rows=5, square=12.0, marker=9.0, dictionary="DICT_5X5_100", pose=None,
            px_per_mm=None, distance=STANDOFF_MM, margin=None) -> Scene:
    """ChArUco board of ``cols x rows`` squares drawn by ``cv2.aruco`` as a bitmap texture.

    Extra truth: ``marker_ids`` and ``marker_corners`` (board frame, (M, 4, 3)).
    """
    import cv2

    if cols < 3 or rows < 3 or not 0 < marker < square:
        raise ValueError("ChArUco needs >= 3x3 squares and 0 < marker < square")
    name = str(dictionary).upper()
    if not name.startswith("DICT_"):
        name = "DICT_" + name
    if not hasattr(cv2.aruco, name):
        raise ValueError(f"unknown ArUco dictionary {dictionary!r}")
    dic = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    board = cv2.aruco.CharucoBoard((int(cols), int(rows)), float(square), float(marker), dic)
    ppmm = float(px_per_mm) if px_per_mm else max(8.0, 240.0 / square)
    w_px = int(round(cols * square * ppmm))
    h_px = int(round(rows * square * ppmm))
    img = board.generateImage((w_px, h_px), marginSize=0, borderBits=1)
    ppmm_x = w_px / (cols * square)
    tex = Bitmap(img, ppmm_x, 0.0, 0.0, outside=0.9)
    obj = np.asarray(board.getChessboardCorners(), float).reshape(-1, 3)
    mg = square / 2 if margin is None else float(margin)
    extent = (-mg, cols * square + mg, -mg, rows * square + mg)
    ids = np.asarray(board.getIds()).ravel()
    mc = np.asarray(board.getObjPoints(), float).reshape(-1, 4, 3)
    extra = {"marker_ids": Truth("value", ids),
             "marker_corners": Truth("value", mc),
             "dictionary": Truth("value", name),
             "squares": Truth("value", (int(cols), int(rows)))}
    return _target_scene("charuco", tex, extent, obj, pose, extra, pattern_size=(cols - 1, rows - 1),
                         distance=distance,
                         description=f"ChArUco {cols}x{rows} squares {square:g}/{marker:g} mm {name}")


def dot_grid(nx=200, ny=200, pitch=0.125, diameter=0.0625, tolerance=0.0, seed=0,
             pose=None, distance=20.0, glass=50.8, dark=0.08, light=0.85) -> Scene:
    """Edmund fixed-frequency grid distortion target (thesis Table 18): chrome dots of
    62.5 um on opal at 125 um pitch over 25 x 25 mm, on a 50.8 mm glass.

    ``tolerance`` (mm, e.g. 0.001 for the +-1 um spec) displaces each dot uniformly within
    +-tolerance per axis (seeded); truth ``features`` are the *actual* centres and
    ``nominal_points`` the ideal lattice. Default pose centres the grid at the micro
    twin's working distance (20 mm, thesis Table 15).
    """
    if nx < 2 or ny < 2 or not 0 < diameter < pitch:
        raise ValueError("dot grid needs >= 2x2 dots and 0 < diameter < pitch")
    rng = np.random.default_rng(seed)
    off = None
    if tolerance > 0:
        off = rng.uniform(-tolerance, tolerance, (ny, nx, 2))
    j, i = np.meshgrid(np.arange(nx), np.arange(ny))
    nominal = np.stack([j.ravel() * pitch, i.ravel() * pitch, np.zeros(nx * ny)], 1)
    obj = nominal.copy()
    if off is not None:
        obj[:, 0] += off[..., 0].ravel()
        obj[:, 1] += off[..., 1].ravel()
    tex = Dots(pitch, pitch, nx, ny, diameter, offsets=off, dot=dark, background=light)
    cx, cy = (nx - 1) * pitch / 2, (ny - 1) * pitch / 2
    extent = (cx - glass / 2, cx + glass / 2, cy - glass / 2, cy + glass / 2)
    if pose is None:
        pose = (np.eye(3), np.array([-cx, -cy, float(distance)]))
    sc = _target_scene("dot-grid", tex, extent, obj, pose,
                       {"nominal_points": Truth("value", nominal),
                        "pitch": Truth("value", float(pitch)),
                        "diameter": Truth("value", float(diameter)),
                        "tolerance": Truth("value", float(tolerance))},
                       pattern_size=(nx, ny),
                       description=f"dot grid {nx}x{ny}, {pitch * 1e3:g} um pitch")
    return sc
