"""ImageCanvas: a pyqtgraph image view for camera frames and decoded maps.

Histogram and levels, zoom/pan (mouse wheel / drag; right-click menu), pixel axes, a
crosshair with a value readout, an optional saturation overlay (coloured through a
two-entry lookup table, cheap even on 4-megapixel frames) and a rectangular ROI whose
statistics (mean, std, min, max, saturated pixels) update with every image.
"""
from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QHBoxLayout, QSizePolicy, QVBoxLayout, QWidget

from .fields import value_label
from .image_stats import RoiStats, auto_levels, roi_stats, saturation_mask
from .plotting import pg

__all__ = ["ImageCanvas", "SATURATION_RGBA"]

SATURATION_RGBA = (255, 0, 200, 230)


class ImageCanvas(QWidget):
    roiChanged = Signal(object)          # RoiStats or None

    def __init__(self, parent=None, cmap: str | None = None, roi: bool = True,
                 units: str = "DN"):
        super().__init__(parent)
        self.units = units
        self._image: np.ndarray | None = None
        self._sat_level: float | None = None
        self._levels_set = False
        self.auto_levels = False
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(2)
        self.plot = pg.PlotItem()
        self.plot.setAspectLocked(True)
        self.plot.invertY(True)
        self.plot.showGrid(x=False, y=False)
        for ax in ("left", "bottom"):
            self.plot.getAxis(ax).enableAutoSIPrefix(False)
        self.plot.setLabel("bottom", "u", units="px")
        self.plot.setLabel("left", "v", units="px")
        self.view = pg.ImageView(view=self.plot)
        self.view.ui.roiBtn.hide()
        self.view.ui.menuBtn.hide()
        if cmap:
            self.view.setColorMap(pg.colormap.get(cmap))
        lay.addWidget(self.view, 1)

        self.sat_item = pg.ImageItem()
        self.sat_item.setLookupTable(np.array([(0, 0, 0, 0), SATURATION_RGBA], np.uint8))
        self.sat_item.setLevels((0, 1))
        self.sat_item.setZValue(10)
        self.sat_item.setVisible(False)
        self.plot.addItem(self.sat_item)

        pen = pg.mkPen((255, 210, 0, 180), width=1, style=Qt.PenStyle.DashLine)
        self.vline = pg.InfiniteLine(angle=90, movable=False, pen=pen)
        self.hline = pg.InfiniteLine(angle=0, movable=False, pen=pen)
        for ln in (self.vline, self.hline):
            ln.setZValue(20)
            self.plot.addItem(ln, ignoreBounds=True)
        self.set_crosshair(True)

        self.roi = None
        if roi:
            self.roi = pg.RectROI((0, 0), (10, 10), pen=pg.mkPen("#4fc3f7", width=2))
            self.roi.addScaleHandle((0, 0), (1, 1))
            self.roi.setZValue(30)
            self.roi.sigRegionChanged.connect(self._emit_roi)
            self.plot.addItem(self.roi)
            self.roi.setVisible(False)

        bottom = QHBoxLayout()
        bottom.setContentsMargins(6, 0, 6, 2)
        self.readout = value_label("", "Pixel under the cursor: column u, row v and its value")
        self.stats_label = value_label("", "Statistics of the ROI rectangle (drag it; "
                                           "resize from its corners)")
        for lab in (self.readout, self.stats_label):
            lab.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
            lab.setMinimumWidth(40)
        self.stats_label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        bottom.addWidget(self.readout, 2)
        bottom.addWidget(self.stats_label, 5)
        lay.addLayout(bottom)
        self.bottom_bar = bottom
        self.plot.scene().sigMouseMoved.connect(self._mouse_moved)

    # -- image ---------------------------------------------------------------------------
    @property
    def image(self) -> np.ndarray | None:
        return self._image

    def set_image(self, img: np.ndarray, levels: tuple[float, float] | None = None,
                  fit_levels: bool = False) -> None:
        """Show ``img``; levels: given, refitted (``fit_levels``/auto levels/first image) or
        kept as the user left them."""
        a = np.asarray(img)
        first = self._image is None or self._image.shape != a.shape
        self._image = a
        if levels is None and (fit_levels or self.auto_levels or not self._levels_set):
            levels = auto_levels(np.nan_to_num(a, nan=float(np.nanmin(a)) if np.isfinite(a).any() else 0.0))
        self.view.setImage(a, autoRange=first, autoLevels=False,
                           autoHistogramRange=first or fit_levels,
                           levels=levels if levels is not None else self.view.getLevels())
        if levels is not None:
            self._levels_set = True
        if first and self.roi is not None:
            h, w = a.shape[:2]
            self.roi.setPos((w * 0.375, h * 0.375), finish=False)
            self.roi.setSize((w * 0.25, h * 0.25), finish=False)
        self._update_saturation()
        self._emit_roi()

    def clear(self) -> None:
        self._image = None
        self._levels_set = False
        self.view.clear()
        self.sat_item.clear()
        self.stats_label.setText("")
        self.readout.setText("")

    def reset_levels(self) -> None:
        self._levels_set = False
        if self._image is not None:
            self.set_image(self._image)

    # -- overlays ------------------------------------------------------------------------
    def set_saturation_level(self, level: float | None, redraw: bool = True) -> None:
        """Overlay pixels at/above ``level`` (None: no overlay); ``redraw=False`` when a
        new image follows anyway."""
        changed = level != self._sat_level
        self._sat_level = level
        self.sat_item.setVisible(level is not None)
        if redraw and changed:
            self._update_saturation()
            self._emit_roi()

    def _update_saturation(self) -> None:
        if self._sat_level is None or self._image is None or self._image.ndim != 2:
            return
        self.sat_item.setImage(saturation_mask(self._image, self._sat_level), autoLevels=False,
                               levels=(0, 1))

    def saturated_count(self) -> int:
        if self._sat_level is None or self._image is None:
            return 0
        return int(np.count_nonzero(self._image >= self._sat_level))

    def set_crosshair(self, on: bool) -> None:
        self.vline.setVisible(on)
        self.hline.setVisible(on)

    def set_roi_visible(self, on: bool) -> None:
        if self.roi is not None:
            self.roi.setVisible(on)
            self._emit_roi()

    # -- readouts ---------------------------------------------------------------------------
    def roi_stats(self) -> RoiStats | None:
        if self.roi is None or not self.roi.isVisible() or self._image is None or self._image.ndim != 2:
            return None
        (x, y), (w, h) = self.roi.pos(), self.roi.size()
        sat = self._sat_level if self._sat_level is not None else math.inf
        try:
            return roi_stats(self._image, x, y, w, h, sat)
        except ValueError:
            return None

    def _emit_roi(self, *_a) -> None:
        s = self.roi_stats()
        if s is None:
            self.stats_label.setText("")
        else:
            u = self.units
            self.stats_label.setText(f"ROI {s.width}×{s.height}  mean {s.mean:.2f}  std {s.std:.2f}"
                                     f"  min {s.min:g}  max {s.max:g} {u}"
                                     + (f"  saturated {s.saturated}" if self._sat_level is not None else ""))
            self.stats_label.setToolTip(f"ROI at ({s.x}, {s.y}) px, {s.width}×{s.height} px: "
                                        f"mean {s.mean:.3f} {u}, std {s.std:.3f} {u}, "
                                        f"min {s.min:g}, max {s.max:g}, saturated {s.saturated}")
        self.roiChanged.emit(s)

    def pixel_text(self, col: int, row: int) -> str:
        a = self._image
        if a is None or not (0 <= row < a.shape[0] and 0 <= col < a.shape[1]):
            return ""
        v = a[row, col]
        vs = f"{v:g}" if np.ndim(v) == 0 else str(v)
        return f"u {col}  v {row}   {vs} {self.units}"

    def _mouse_moved(self, pos) -> None:
        vb = self.plot.getViewBox()
        if not self.plot.sceneBoundingRect().contains(pos):
            return
        p = vb.mapSceneToView(pos)
        self.vline.setPos(p.x())
        self.hline.setPos(p.y())
        self.readout.setText(self.pixel_text(int(math.floor(p.x())), int(math.floor(p.y()))))
