"""The four plots of the intensity-LUT panel (thesis Figs 22-28)."""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QGridLayout, QWidget

from .common import COLORS, PEN, plot

__all__ = ["IntensityPlots"]


def _brush(name: str, alpha: int):
    c = pg.mkColor(COLORS.get(name, name))
    c.setAlpha(alpha)
    return pg.mkBrush(c)


class IntensityPlots(QWidget):
    """Response (Figs 22-24), linearised response (Fig 25), error (Fig 26), drift (27-28).

    The response plot carries a draggable region: the linear range the user chooses;
    dragging it emits ``rangeChanged(lo, hi)``.
    """

    rangeChanged = Signal(float, float)

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        g = QGridLayout(self)
        g.setContentsMargins(0, 0, 0, 0)
        g.setSpacing(6)
        self.response = plot("Camera-projector response (Figs 22-24)", "projected level",
                             None, "captured grey level", None)
        self.linearised = plot("With the LUT applied (Fig 25)", "desired level", None,
                               "grey level / command", None)
        self.error = plot("Deviation from a straight line (Fig 26)", "level", None,
                          "error (grey levels)", None)
        self.drift = plot("Noise over time (Figs 27-28)", "time", "min",
                          "error (grey levels)", None)
        g.addWidget(self.response, 0, 0)
        g.addWidget(self.linearised, 0, 1)
        g.addWidget(self.error, 1, 0)
        g.addWidget(self.drift, 1, 1)
        for w, tip in ((self.response, "ROI mean of the camera against the projected uniform "
                        "level; the shaded band is the linear range (drag its edges)"),
                       (self.linearised, "Response re-measured through the LUT, against the "
                        "desired (linear) level, and the LUT's command curve"),
                       (self.error, "Deviation from the best straight line, before and after "
                        "the LUT, with the thesis' +-2.5 grey-level band"),
                       (self.drift, "Error of the lowest and highest level over repeated "
                        "sweeps (random noise vs accumulating drift)")):
            w.setToolTip(tip)
        pr = self.response.getPlotItem()
        self._usable = pg.LinearRegionItem(orientation="vertical", movable=False,
                                           brush=_brush("grey", 30), pen=pg.mkPen(None))
        self._usable.setZValue(-20)
        self.region = pg.LinearRegionItem(orientation="vertical", movable=True,
                                          brush=_brush("band", 45),
                                          pen=pg.mkPen(COLORS["band"], width=2))
        self.region.setZValue(-10)
        self.region.setToolTip("Linear range used by the 'linear' LUT: drag the edges")
        self.region.sigRegionChangeFinished.connect(self._region_moved)
        self._sat_line = pg.InfiniteLine(angle=90, movable=False,
                                         pen=PEN("bad", 1.4, Qt.PenStyle.DashLine),
                                         label="camera saturation",
                                         labelOpts={"position": 0.12, "color": COLORS["bad"]})
        self._resp_pts = pr.plot([], [], pen=None, symbol="o", symbolSize=4,
                                 symbolBrush=COLORS["data"], symbolPen=None, name="captured (ROI mean)")
        self._fit = pr.plot([], [], pen=PEN("fit", 2), name="linear fit")
        self._gamma = pr.plot([], [], pen=PEN("alt", 1.4, Qt.PenStyle.DashLine), name="gamma fit")
        for item in (self._usable, self.region, self._sat_line):
            pr.addItem(item)
        self.region.hide()
        self._usable.hide()
        self._sat_line.hide()
        pl = self.linearised.getPlotItem()
        self._lut_curve = pl.plot([], [], pen=PEN("grey", 1.4, Qt.PenStyle.DashLine),
                                  name="LUT command")
        self._lin_pts = pl.plot([], [], pen=None, symbol="o", symbolSize=4,
                                symbolBrush=COLORS["data"], symbolPen=None, name="captured via LUT")
        self._lin_fit = pl.plot([], [], pen=PEN("fit", 2), name="straight line")
        pe = self.error.getPlotItem()
        self._band = pg.LinearRegionItem(values=(-2.5, 2.5), orientation="horizontal",
                                         movable=False, brush=_brush("band", 40),
                                         pen=pg.mkPen(COLORS["band"], width=1,
                                                      style=Qt.PenStyle.DashLine))
        self._band.setZValue(-10)
        pe.addItem(self._band)
        self._err_raw = pe.plot([], [], pen=None, symbol="t", symbolSize=5,
                                symbolBrush=COLORS["grey"], symbolPen=None, name="without LUT")
        self._err_lut = pe.plot([], [], pen=PEN("data", 1.2), symbol="o", symbolSize=4,
                                symbolBrush=COLORS["data"], symbolPen=None, name="with LUT")
        self._drift_items: list = []

    # -- response ------------------------------------------------------------------------
    def show_response(self, cal, raw=None) -> None:
        c = cal.curve
        self._resp_pts.setData(c.levels, c.mean)
        x = np.linspace(cal.linear[0], cal.linear[1], 32)
        self._fit.setData(x, cal.slope * x + cal.intercept)
        mx = float(c.projector_max)
        xs = np.linspace(cal.usable[0], cal.usable[1], 96)
        self._gamma.setData(xs, cal.gamma_offset + cal.gamma_gain * (xs / mx) ** cal.gamma)
        self._usable.setRegion(cal.usable)
        self._usable.show()
        self.region.blockSignals(True)
        self.region.setBounds((float(c.levels[0]), float(c.levels[-1])))
        self.region.setRegion(cal.linear)
        self.region.blockSignals(False)
        self.region.show()
        if cal.camera_saturation_level is not None:
            self._sat_line.setValue(cal.camera_saturation_level)
            self._sat_line.show()
        else:
            self._sat_line.hide()
        if raw is not None:
            self._err_raw.setData(raw.levels, raw.residual)
        self._err_lut.setData([], [])
        self._lin_pts.setData([], [])
        self._lin_fit.setData([], [])
        self.response.getPlotItem().enableAutoRange()
        self.error.getPlotItem().enableAutoRange()

    def set_range(self, lo: float, hi: float) -> None:
        self.region.blockSignals(True)
        self.region.setRegion((lo, hi))
        self.region.blockSignals(False)

    def _region_moved(self) -> None:
        lo, hi = self.region.getRegion()
        self.rangeChanged.emit(float(lo), float(hi))

    # -- LUT / verification ------------------------------------------------------------------
    def show_lut(self, lut) -> None:
        mx = lut.max_level
        lv = np.arange(mx + 1, dtype=float)
        self._lut_curve.setData(lv, lut.encode_float(lv / mx))

    def show_check(self, curve, check) -> None:
        self._lin_pts.setData(curve.levels, curve.mean)
        x = check.levels
        self._lin_fit.setData(x, check.slope * x + check.intercept)
        self._err_lut.setData(check.levels, check.residual)
        self._band.setRegion((-check.tol, check.tol))
        self.linearised.getPlotItem().enableAutoRange()
        self.error.getPlotItem().enableAutoRange()

    def set_tolerance(self, tol: float) -> None:
        self._band.setRegion((-tol, tol))

    # -- drift -------------------------------------------------------------------------------
    def show_drift(self, times_min, report) -> None:
        pd = self.drift.getPlotItem()
        for it in self._drift_items:
            pd.removeItem(it)
        self._drift_items = []
        if report is None:
            return
        cols = ("data", "fit", "alt", "warn")
        for i, lv in enumerate(report.levels):
            kind = "drift" if report.accumulating[i] else "random"
            it = pd.plot(report.times_min, report.error[i], pen=PEN(cols[i % 4], 1.4),
                         symbol="o", symbolSize=5, symbolBrush=COLORS[cols[i % 4]],
                         symbolPen=None, name=f"level {lv:g} ({kind}, +-{report.peak[i]:.2f})")
            self._drift_items.append(it)
        pd.enableAutoRange()

    def clear_drift(self) -> None:
        self.show_drift([], None)
