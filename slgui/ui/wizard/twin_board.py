"""On a digital-twin rig, "place the board at a new pose" is done by the twin itself.

:class:`TwinBoard` builds the board scene matching the session's :class:`BoardSpec`
(checkerboard or circle grid) and walks through :func:`slgui.sim.scenes.board_poses`: every
:meth:`place` puts the board at the next pose on the twin bench (``TwinBench.set_scene``)
and renders its geometry once (``TwinBench.view``) so the capture that follows runs at
frame rate. Qt-free; call :meth:`place` off the GUI thread (the geometry takes a moment).
"""
from __future__ import annotations

import numpy as np

from ...sim import scenes

__all__ = ["TwinBoard", "twin_kind", "place_scene"]

POSE_COUNT = 24


def twin_kind(bridge) -> str | None:
    """``"macro"`` / ``"micro"`` for twin rigs, None for real ones."""
    prof = bridge.profile
    if bridge.bench is None or prof is None or prof.twin is None:
        return None
    return str(prof.twin.get("kind", "macro"))


def _board_scene(board, pose=None):
    if board.kind == "checker":
        return scenes.checkerboard(board.cols, board.rows, board.pitch, pose=pose)
    if board.kind == "circles":
        return scenes.circle_grid(board.cols, board.rows, board.pitch, pose=pose)
    raise ValueError(f"the digital twin has no {board.kind} board; use a checker or circles "
                     "board on the twin")


def _in_view(lens, points, margin: float) -> bool:
    px = lens.project(points)
    return bool(np.isfinite(px).all() and (px[:, 0] >= margin).all()
                and (px[:, 0] <= lens.width - 1 - margin).all() and (px[:, 1] >= margin).all()
                and (px[:, 1] <= lens.height - 1 - margin).all())


class TwinBoard:
    """The twin's "operator": varied poses spread across the field (``lateral`` mm), each
    keeping the whole board inside the camera and the projector image, as a person placing
    the board would."""

    def __init__(self, bench, board, seed: int = 0, n: int = POSE_COUNT, lateral: float = 18.0,
                 margin_px: float = 2.0):
        self.bench = bench
        self.board = board
        ref = _board_scene(board)
        rig = bench.rig
        obj = np.asarray(ref.truth("object_points"), float)
        corners = obj[[0, board.pattern_size[0] - 1, -board.pattern_size[0], -1]]
        pad = np.array([[-1, -1, 0], [1, -1, 0], [-1, 1, 0], [1, 1, 0]]) * 0.5 * board.spacing
        outline = corners + pad
        keep = []
        for R, t in scenes.board_poses(ref, n=6 * n, seed=seed, lateral=lateral):
            X = outline @ np.asarray(R).T + t
            if _in_view(rig.camera, X, margin_px) and \
                    _in_view(rig.projector, rig.to_projector(X), margin_px):
                keep.append((R, t))
        if len(keep) < 3:
            raise ValueError(f"the {board} board does not fit the twin's field of view")
        # candidates tilt in slowly turning directions: take them in golden-ratio order so
        # consecutive poses tilt differently, as a person turning the board would
        order = np.argsort((np.arange(len(keep)) * 0.6180339887) % 1.0)
        self.poses = [keep[i] for i in order[:n]]
        self.next_index = 0

    def place(self, index: int | None = None) -> int:
        """Put the board at pose ``index`` (default: the next one); returns the index used."""
        k = self.next_index if index is None else int(index)
        pose = self.poses[k % len(self.poses)]
        self.bench.set_scene(_board_scene(self.board, pose))
        self.bench.view()
        self.next_index = k + 1
        return k


def place_scene(bench, name: str, micro: bool = False, **params):
    """Put scene ``name`` on the bench and render its geometry; returns the scene."""
    sc = scenes.make(name, micro=micro, **params)
    bench.set_scene(sc)
    bench.view()
    return sc
