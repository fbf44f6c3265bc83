"""Coverage maps: every active pose's corners over the camera and the projector image.

The shaded grid is :meth:`CalibrationSession.coverage` (features per cell, empty cells
clear); each pose's corners are dots of its own colour. Distortion and the principal point
are only determined where corners were seen, so the empty regions are where to aim the
next pose.
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg

from ..diagnostics.common import plot

__all__ = ["CoverageView", "pose_color"]

_PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442",
            "#000000")


def pose_color(i: int) -> str:
    return _PALETTE[i % len(_PALETTE)]


class _Map:
    def __init__(self, title: str):
        self.title = title
        self.widget = plot(title, "u", "px", "v", "px", legend=False)
        self.pi = self.widget.getPlotItem()
        self.pi.invertY(True)
        self.pi.setAspectLocked(True)
        self.grid = pg.ImageItem(axisOrder="row-major")
        self.grid.setZValue(-10)
        cmap = pg.ColorMap([0.0, 1.0], [(255, 255, 255, 0), (0, 158, 115, 150)])
        self.grid.setLookupTable(cmap.getLookupTable(0.0, 1.0, 64, alpha=True))
        self.pi.addItem(self.grid)
        self.frame = self.pi.plot([], [], pen=pg.mkPen("#444", width=1.5))
        self.scatters: list = []
        self.size: tuple[int, int] | None = None

    def set_size(self, size) -> None:
        w, h = size
        self.size = (int(w), int(h))
        self.frame.setData([0, w, w, 0, 0], [0, 0, h, h, 0])
        self.pi.setRange(xRange=(0, w), yRange=(0, h), padding=0.03)

    def show(self, point_sets, cov) -> None:
        for s in self.scatters:
            self.pi.removeItem(s)
        self.scatters = []
        for i, pts in point_sets:
            p = np.asarray(pts, float).reshape(-1, 2)
            p = p[np.isfinite(p).all(axis=1)]
            s = pg.ScatterPlotItem(p[:, 0], p[:, 1], size=4, pen=None,
                                   brush=pg.mkBrush(pose_color(i)))
            self.pi.addItem(s)
            self.scatters.append(s)
        if cov is not None and self.size is not None:
            c = np.asarray(cov.counts, float)
            self.grid.setImage((c > 0).astype(float) * 0.5 + np.clip(c / max(c.max(), 1), 0, 1) * 0.5,
                               levels=(0, 1))
            w, h = self.size
            self.grid.setRect(0, 0, w, h)
            self.pi.setTitle(f"{self.title}: {100 * cov.cell_fraction:.0f} % of cells, "
                             f"{100 * cov.hull_fraction:.0f} % area", color="#222", size="10pt")
        else:
            self.grid.clear()
            self.pi.setTitle(self.title, color="#222", size="10pt")


class CoverageView:
    """The two maps (``camera.widget``, ``projector.widget``: lay them out as you like)."""

    def __init__(self):
        self.camera = _Map("Camera image")
        self.projector = _Map("Projector image")
        self.camera.widget.setToolTip("Corners of all active poses in the camera image; shaded "
                                      "cells hold at least one corner")
        self.projector.widget.setToolTip("The same corners in projector pixels (decoded from "
                                         "the phase maps)")

    def update_from(self, session) -> None:
        if session.camera_size:
            self.camera.set_size(session.camera_size)
        if session.projector_size:
            self.projector.set_size(session.projector_size)
        cov = session.coverage() if session.active else {}
        act = [(i, p) for i, p in enumerate(session.poses) if p.enabled]
        self.camera.show([(i, p.camera_points) for i, p in act], cov.get("camera"))
        self.projector.show([(i, p.projector_points) for i, p in act if p.projector is not None],
                            cov.get("projector"))
