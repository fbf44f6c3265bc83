"""Scenes of the digital twin with exact ground truth (camera frame, mm).

Parts: :func:`plane`, :func:`sphere`, :func:`step_block`, :func:`square_block`,
:func:`gear`, :func:`coin`, :func:`ball_bar`. Targets: :func:`checkerboard`,
:func:`circle_grid`, :func:`thesis_circle_plane`, :func:`charuco`, :func:`dot_grid`.
:func:`make` builds any of them by name (CLI ``--scene NAME``) at the macro or micro
twin's stand-off; :func:`board_poses` gives varied, in-view poses for calibration sets.
"""
from __future__ import annotations

import math

import numpy as np

from . import textures
from .base import FACING_CAMERA, Material, Scene, Surface, Truth, pose, rotation
from .parts import STANDOFF_MM, ball_bar, coin, gear, plane, sphere, square_block, step_block
from .targets import charuco, checkerboard, circle_grid, dot_grid, target_pose, thesis_circle_plane

__all__ = ["Scene", "Surface", "Material", "Truth", "textures", "pose", "rotation",
           "FACING_CAMERA", "plane", "sphere", "step_block", "square_block", "gear", "coin",
           "ball_bar", "checkerboard", "circle_grid", "thesis_circle_plane", "charuco",
           "dot_grid", "target_pose", "make", "NAMES", "board_poses", "STANDOFF_MM"]

MICRO_STANDOFF_MM = 20.0


def _macro(name: str, z: float, **kw) -> Scene:
    c = (0.0, 0.0, z)
    if name == "plane":
        return plane(point=c, **kw)
    if name == "sphere":
        return sphere(center=(0.0, 0.0, z - 10.0), **kw)
    if name == "step-block":
        return step_block(center=c, **kw)
    if name == "square-block":
        return square_block(center=c, **kw)
    if name == "gear":
        return gear(center=c, **kw)
    if name == "coin":
        return coin(center=c, **kw)
    if name == "ball-bar":
        return ball_bar(center=(0.0, 0.0, z - 10.0), **kw)
    if name == "checkerboard":
        return checkerboard(distance=z, **kw)
    if name == "circle-grid":
        return circle_grid(distance=z, **kw)
    if name == "thesis-circle-plane":
        return thesis_circle_plane(distance=z, **kw)
    if name == "charuco":
        return charuco(distance=z, **kw)
    if name == "dot-grid":
        return dot_grid(distance=z, nx=kw.pop("nx", 41), ny=kw.pop("ny", 31),
                        pitch=kw.pop("pitch", 2.5), diameter=kw.pop("diameter", 1.25), **kw)
    raise ValueError(f"unknown scene {name!r}; choose from {', '.join(NAMES)}")


def _micro(name: str, z: float, **kw) -> Scene:
    c = (0.0, 0.0, z)
    if name == "plane":
        return plane(point=c, **kw)
    if name == "sphere":
        r = kw.pop("radius", 0.5)
        return sphere(center=(0.0, 0.0, z + r), radius=r, **kw)   # apex on the focal plane
    if name == "step-block":
        kw.setdefault("steps", (0.01, 0.025, 0.05))
        kw.setdefault("step_width", 0.15)
        kw.setdefault("depth", 0.4)
        return step_block(center=c, **kw)
    if name == "square-block":
        kw.setdefault("size", 0.25)
        kw.setdefault("height", 0.05)
        return square_block(center=c, **kw)
    if name == "gear":
        kw.setdefault("teeth", 12)
        kw.setdefault("module", 0.04)
        kw.setdefault("thickness", 0.05)
        kw.setdefault("bore", 0.06)
        return gear(center=c, **kw)
    if name == "coin":
        kw.setdefault("radius", 1.2)
        kw.setdefault("thickness", 0.2)
        kw.setdefault("relief", 0.03)
        # coin face (not its base) on the focal plane
        return coin(center=(0.0, 0.0, z + kw["thickness"]), **kw)
    if name == "dot-grid":
        return dot_grid(distance=z, **kw)
    if name == "checkerboard":
        kw.setdefault("square", 0.05)
        return checkerboard(distance=z, **kw)
    raise ValueError(f"scene {name!r} has no micro version; micro scenes: "
                     "plane, sphere, step-block, square-block, gear, coin, dot-grid, checkerboard")


NAMES = ("plane", "sphere", "step-block", "square-block", "gear", "coin", "ball-bar",
         "checkerboard", "circle-grid", "thesis-circle-plane", "charuco", "dot-grid")


def make(name: str, micro: bool = False, standoff: float | None = None, **kw) -> Scene:
    """Scene ``name`` (see :data:`NAMES`) placed for the macro (356 mm) or micro (20 mm)
    twin; keyword arguments go to the factory."""
    name = str(name).lower().replace("_", "-")
    if name not in NAMES:
        raise ValueError(f"unknown scene {name!r}; choose from {', '.join(NAMES)}")
    if micro:
        return _micro(name, MICRO_STANDOFF_MM if standoff is None else standoff, **kw)
    return _macro(name, STANDOFF_MM if standoff is None else standoff, **kw)


def board_poses(board: Scene, n: int = 12, distance: float = STANDOFF_MM, max_tilt_deg: float = 30.0,
                depth_range: float = 60.0, lateral: float = 15.0, seed: int = 0,
                camera=None, margin_px: float = 4.0, max_tries: int = 2000):
    """``n`` varied board poses (R, t) around ``(0, 0, distance)``: tilts up to
    ``max_tilt_deg`` spread over all directions, in-plane rotation up to 20 deg, depth
    spread ``depth_range`` and lateral offsets up to ``lateral`` (mm). Reproducible from
    ``seed``. With ``camera`` (a :class:`~slgui.core.lens.Lens`, e.g. ``twin.rig.camera``)
    only poses whose every feature projects ``margin_px`` inside the image are kept.

    Poses are absolute (board frame -> camera frame): rebuild the board with ``pose=``
    or use ``board.moved(...)`` from the identity pose.
    """
    rng = np.random.default_rng(seed)
    obj = np.asarray(board.truth("object_points"), float)
    out = []
    tries = 0
    while len(out) < int(n):
        tries += 1
        if tries > max_tries:
            raise ValueError(f"could not find {n} in-view poses for board {board.name!r}; "
                             "reduce tilt, depth range or lateral offsets, or use a smaller board")
        k = len(out)
        ang = 2 * math.pi * k / max(n, 1) + rng.uniform(-0.3, 0.3)
        tilt = max_tilt_deg * (0.35 + 0.65 * rng.uniform())
        rx, ry = tilt * math.sin(ang), tilt * math.cos(ang)
        rz = rng.uniform(-20, 20)
        R = rotation(rx, ry, rz)
        dz = rng.uniform(-depth_range / 2, depth_range / 2)
        off = (rng.uniform(-lateral, lateral), rng.uniform(-lateral, lateral), dz)
        pose_ = target_pose(obj, distance, R, off)
        if camera is not None:
            px = camera.project(obj @ pose_[0].T + pose_[1])
            m = margin_px
            if not (np.isfinite(px).all() and (px[:, 0] >= m).all() and (px[:, 1] >= m).all()
                    and (px[:, 0] <= camera.width - 1 - m).all()
                    and (px[:, 1] <= camera.height - 1 - m).all()):
                continue
        out.append(pose_)
    return out
