"""One-pixel line test: N trials through the engine, line position per trial (Figs 76/83)."""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (QGroupBox, QHBoxLayout, QLabel, QVBoxLayout,
                               QWidget)

from ...engine.sequences import VibrationTrials
from .common import (COLORS, PEN, SPACING, Banner, FrameTap, Jobs, RunControl, button, dspin,
                     form, ispin, plot)
from .vibration_model import LineBand, line_trials_from_band, set_twin_jitter, twin_jitter

__all__ = ["LineTrialsView"]


def _band_brush():
    c = pg.mkColor(COLORS["band"])
    c.setAlpha(40)
    return pg.mkBrush(c)


class LineTrialsView(QWidget):
    """Controls, the two per-trial plots and the ±pixel summary.

    ``trialsDone(dict)`` carries ``{"vertical": LineTrials, "horizontal": LineTrials}``.
    """

    trialsDone = Signal(dict)

    def __init__(self, bridge, banner: Banner, parent: QWidget | None = None):
        super().__init__(parent)
        self.bridge = bridge
        self.banner = banner
        self.result: dict | None = None
        self._tap: FrameTap | None = None
        self.jobs = Jobs(self, "slgui-vibration")
        self.run = RunControl(bridge, banner)
        self.run.runningChanged.connect(lambda _r: self._sync())

        box = QGroupBox("One-pixel line test (thesis 5.3.3)")
        f = form(box)
        self.trials = ispin(50, 2, 10000, 1, "trials", "Trials, each a vertical and a horizontal "
                            "one-pixel line (thesis: 50)")
        self.column = ispin(-1, -1, 65535, 1, "px", "Projector column of the vertical line",
                            special="centre")
        self.row = ispin(-1, -1, 65535, 1, "px", "Projector row of the horizontal line",
                         special="centre")
        self.interval = dspin(0.0, 0.0, 3600.0, 0.1, "s", 2, "Pause between trials")
        self.exposure = dspin(0.0, 0.0, 1e7, 100.0, "µs", 0, "Camera exposure; 'profile' uses "
                              "the rig profile's", special="profile")
        self.jitter = dspin(0.0, 0.0, 20.0, 0.5, "px", 2, "Digital twin only: vibration "
                            "injected as a random per-frame pattern shift of up to ± this many "
                            "projector pixels")
        self.jitter.valueChanged.connect(self._set_jitter)
        for lab, w in (("Trials", self.trials), ("Line column", self.column),
                       ("Line row", self.row), ("Interval", self.interval),
                       ("Exposure", self.exposure), ("Twin jitter ±", self.jitter)):
            f.addRow(lab, w)
        self.run_button = button("Run line test", "Project and capture the lines N times",
                                 "F8", self.start)
        f.addRow(self.run_button)
        self.summary = QLabel("No trials yet.")
        self.summary.setTextFormat(Qt.TextFormat.RichText)
        self.summary.setWordWrap(True)
        self.summary.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        f.addRow(self.summary)
        box.setMaximumWidth(360)

        self.hplot = plot("Horizontal vibration (vertical line)", "trial", None,
                          "line column", "px", legend=False)
        self.vplot = plot("Vertical vibration (horizontal line)", "trial", None,
                          "line row", "px", legend=False)
        self._curves, self._bands, self._means = {}, {}, {}
        for key, w, col in (("vertical", self.hplot, "data"), ("horizontal", self.vplot, "fit")):
            pi = w.getPlotItem()
            band = pg.LinearRegionItem(orientation="horizontal", movable=False,
                                       brush=_band_brush(), pen=pg.mkPen(None))
            band.setZValue(-10)
            band.hide()
            pi.addItem(band)
            mean = pg.InfiniteLine(angle=0, movable=False, pen=PEN("grey", 1, Qt.PenStyle.DashLine))
            mean.hide()
            pi.addItem(mean)
            self._curves[key] = pi.plot([], [], pen=PEN(col, 1.2), symbol="o", symbolSize=5,
                                        symbolBrush=COLORS[col], symbolPen=None)
            self._bands[key], self._means[key] = band, mean
            w.setToolTip("Camera-pixel position of the line per trial; the band spans the "
                         "largest deviation from the mean (the ± figure)")
        plots = QHBoxLayout()
        plots.setSpacing(SPACING)
        plots.addWidget(self.hplot)
        plots.addWidget(self.vplot)
        right = QVBoxLayout()
        right.setSpacing(SPACING)
        right.addLayout(plots, 1)
        right.addWidget(self.run)
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(SPACING)
        lay.addWidget(box)
        lay.addLayout(right, 1)
        bridge.connectedChanged.connect(self._on_connected)
        self._on_connected(bridge.is_connected)

    def _on_connected(self, on: bool) -> None:
        bench = self.bridge.bench if on else None
        self.jitter.setEnabled(bench is not None)
        if bench is not None:
            self.jitter.blockSignals(True)
            self.jitter.setValue(twin_jitter(bench))
            self.jitter.blockSignals(False)
        self._sync()

    def _sync(self) -> None:
        self.run_button.setEnabled(self.bridge.is_connected and not self.run.running
                                   and not self.jobs.busy)

    def _set_jitter(self, v: float) -> None:
        bench = self.bridge.bench
        if bench is None:
            return
        try:
            set_twin_jitter(bench, v)
        except ValueError as e:
            self.banner.error(str(e))
            return
        self.banner.note(f"twin vibration: patterns jitter by up to ±{v:g} projector px per frame")

    def start(self) -> bool:
        """Run the N trials (F8)."""
        try:
            seq = VibrationTrials(trials=self.trials.value(),
                                  column=None if self.column.value() < 0 else self.column.value(),
                                  row=None if self.row.value() < 0 else self.row.value(),
                                  interval_s=self.interval.value(),
                                  exposure_us=self.exposure.value() or None)
        except ValueError as e:
            self.banner.error(str(e))
            return False
        self._tap = FrameTap(LineBand())
        self._tap.arm(self.bridge.engine)
        if not self.run.start(seq, self._finished):
            self._tap.disarm()
            self._tap = None
            return False
        self.banner.note(f"line test: {seq.trials} trials ...")
        return True

    def _finished(self, res) -> None:
        tap, self._tap = self._tap, None
        items = tap.disarm() if tap is not None else []
        if not res.ok:
            self._sync()
            return
        self.jobs.submit(line_trials_from_band, items, done=self._analysed,
                         failed=self._failed)
        self._sync()

    def _failed(self, msg: str) -> None:
        self.banner.error(f"line test: {msg}")
        self._sync()

    def _analysed(self, out: dict) -> None:
        self.result = out
        txt = []
        for key in ("vertical", "horizontal"):
            lt = out[key]
            n = np.arange(1, lt.positions.size + 1)
            self._curves[key].setData(n, lt.positions)
            self._bands[key].setRegion((lt.mean - lt.plus_minus, lt.mean + lt.plus_minus))
            self._bands[key].show()
            self._means[key].setValue(lt.mean)
            self._means[key].show()
            what = "horizontal" if key == "vertical" else "vertical"
            txt.append(f"<tr><td style='color:#555;padding-right:8px'>{what} vibration</td>"
                       f"<td><b>±{lt.plus_minus:.2f} px</b> (std {lt.std:.2f}, p-p "
                       f"{lt.peak_to_peak:.2f})</td></tr>")
        for w in (self.hplot, self.vplot):
            w.getPlotItem().enableAutoRange()
        self.summary.setText(f"<table>{''.join(txt)}</table><span style='color:#555'>camera "
                             f"pixels over {out['vertical'].positions.size} trials</span>")
        self.banner.ok(f"line test: horizontal ±{out['vertical'].plus_minus:.2f} px, vertical "
                       f"±{out['horizontal'].plus_minus:.2f} px")
        self._sync()
        self.trialsDone.emit(out)
