"""Micro: dot-grid z sweep with focus stacks -> the reference table (thesis 6.2).

At each stage position the engine refocuses and captures a focus stack of the calibration
patterns (both projector axes); the stack is fused with one per-pixel selection for every
frame, the dots are found in the fused texture and mapped to the projector through the
decoded phase (:func:`slgui.core.micro.collect_reference`, run on a background thread with
the engine as its stack source).
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtWidgets import (QAbstractItemView, QGroupBox, QHBoxLayout, QHeaderView, QLabel,
                               QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from ...core.calibration.dotgrid import EDMUND_DIAMETER_MM, EDMUND_PITCH_MM
from ...core.decode import DecodeOptions
from ...core.micro import collect_reference, focus_offsets, stage_positions
from ..diagnostics.common import SPACING, button, dspin, form, install_shortcuts, ispin
from .micro_source import EngineStackSource
from .page_base import WizardPage, image_view
from .pages import Page

__all__ = ["MicroSweepPage"]


class _Relay(QObject):
    plane = Signal(int, int, object)     # k, n, detection (from the worker thread)


class MicroSweepPage(WizardPage):
    def __init__(self, wiz):
        super().__init__(wiz, "Dot-grid z sweep",
                         "Move the dot grid through the measurement depth with the stage; at "
                         "every position capture a focus stack of the calibration patterns.")
        box = QGroupBox("Sweep (thesis 6.2)")
        f = form(box)
        self.positions = ispin(20, 2, 500, 1, "positions", "Stage positions (thesis: 20)")
        self.step = dspin(0.01, 0.0001, 10.0, 0.001, "mm", 4, "Stage step (thesis: 0.01 mm)")
        self.start_z = dspin(0.0, -1000.0, 1000.0, 0.01, "mm", 4, "First stage position")
        self.levels = ispin(5, 1, 100, 1, "levels", "Focus levels per position (thesis: 28)")
        self.focus_step = dspin(0.003, 0.0001, 1.0, 0.0005, "mm", 4, "Focus step between levels")
        self.follow = dspin(1.0, -10.0, 10.0, 0.1, "× stage", 2, "How far the focus drive moves "
                            "per stage move to stay in focus (1: the stage moves the part "
                            "along the optical axis)")
        self.pitch = dspin(EDMUND_PITCH_MM * 1000, 1.0, 10000.0, 1.0, "µm", 1,
                           "Dot pitch (Edmund fixed-frequency grid: 125 µm)")
        self.diameter = dspin(EDMUND_DIAMETER_MM * 1000, 0.0, 10000.0, 1.0, "µm", 1,
                              "Dot diameter (62.5 µm); 'any' = not checked", special="any")
        self.max_dots = ispin(30, 0, 100000, 1, "dots", "Dots per plane kept (thesis: 30); "
                              "'all' keeps every dot", special="all")
        for lab, w in (("Positions", self.positions), ("Stage step", self.step),
                       ("Start", self.start_z), ("Focus levels", self.levels),
                       ("Focus step", self.focus_step), ("Focus follows", self.follow),
                       ("Dot pitch", self.pitch), ("Dot diameter", self.diameter),
                       ("Dots per plane", self.max_dots)):
            f.addRow(lab, w)
        self.sweep_button = button("Run sweep", "Capture and process every stage position",
                                   "F8", self.sweep)
        self.sweep_button.setMinimumHeight(34)
        self.stop_button = button("Stop", "Stop after the current position", None, self.stop)
        self.summary = QLabel("No reference table yet.")
        self.summary.setTextFormat(Qt.TextFormat.RichText)
        self.summary.setWordWrap(True)
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        left.addWidget(box)
        r = QHBoxLayout()
        r.addWidget(self.sweep_button, 1)
        r.addWidget(self.stop_button)
        left.addLayout(r)
        left.addWidget(self.summary, 1)
        lw = QWidget()
        lw.setLayout(left)
        lw.setMaximumWidth(360)
        self.table = QTableWidget(0, 4)
        self.table.setHorizontalHeaderLabels(["plane", "stage z (mm)", "dots", "bias corrected"])
        self.table.verticalHeader().setVisible(False)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.view, self.vb, self.img = image_view("Dots of the last plane (camera pixels)")
        self.dots = pg.ScatterPlotItem(size=8, pen=pg.mkPen("#00e08a", width=1.5),
                                       brush=pg.mkBrush(0, 0, 0, 0))
        self.view.setBackground("#ffffff")
        self.vb.addItem(self.dots)
        right = QVBoxLayout()
        right.addWidget(self.view, 2)
        right.addWidget(self.table, 1)
        row = QHBoxLayout()
        row.setSpacing(SPACING)
        row.addWidget(lw)
        row.addLayout(right, 1)
        self.body.addLayout(row, 1)
        self.relay = _Relay(self)
        self.relay.plane.connect(self._plane)
        self.source: EngineStackSource | None = None
        install_shortcuts(self)

    def sync(self) -> None:
        self.sweep_button.setEnabled(self.bridge.is_connected and not self.busy)
        self.stop_button.setEnabled(self.busy and self.source is not None)

    def initializePage(self) -> None:   # noqa: N802
        devs = self.bridge.devices
        if devs is not None and devs.stage is not None:
            lo, hi = devs.stage.limits
            self.start_z.setRange(lo, hi)
        self.sync()

    def _plan(self):
        stages = stage_positions(self.positions.value(), self.step.value(), self.start_z.value())
        devs = self.bridge.devices
        lo, hi = devs.stage.limits
        if stages.min() < lo or stages.max() > hi:
            raise ValueError(f"the sweep {stages.min():.4f} … {stages.max():.4f} mm leaves the "
                             f"stage limits {lo:g} … {hi:g} mm")
        offs = focus_offsets(self.levels.value(), self.focus_step.value())
        return stages, offs

    def sweep(self) -> bool:
        s = self.state
        try:
            stages, offs = self._plan()
            src = EngineStackSource(self.bridge.engine, focus0=s.focus0, z0=0.0,
                                    follow=self.follow.value())
            ps = s.pattern_set()
        except ValueError as e:
            self.banner.error(str(e))
            return False
        self.source = src
        self.table.setRowCount(0)
        self._stages = stages
        bits = int(self.bridge.devices.camera.bit_depth)
        kw = dict(pitch=self.pitch.value() * 1e-3,
                  diameter=(self.diameter.value() * 1e-3) or None,
                  max_dots=self.max_dots.value() or None,
                  options=DecodeOptions(sensor_bits=bits),
                  progress=lambda k, n, det: self.relay.plane.emit(k, n, det))
        self.run.bar.setRange(0, len(stages))
        self.run.bar.setValue(0)
        self.run.bar.setFormat("stage positions: %v / %m")
        self.banner.note(f"sweeping {len(stages)} positions × {len(offs)} focus levels × "
                         f"{len(ps.frames)} patterns ...")
        self.submit(collect_reference, src, ps, stages, offs, done=self._done,
                    failed=self._failed, **kw)
        return True

    def stop(self) -> None:
        if self.source is not None:
            self.source.stop.set()
            self.bridge.cancel()

    def _plane(self, k: int, n: int, det) -> None:
        z = float(self._stages[k])
        r = self.table.rowCount()
        self.table.insertRow(r)
        for c, v in enumerate((str(k + 1), f"{z:.4f}", str(det.n),
                               f"yes ({det.max_bias:.3f} px)" if det.bias_corrected else "no")):
            it = QTableWidgetItem(v)
            it.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
            self.table.setItem(r, c, it)
        self.run.bar.setValue(k + 1)
        pts = np.asarray(det.image_points)
        self.dots.setData(pts[:, 0], pts[:, 1])
        w, h = self.source.camera_shape[1], self.source.camera_shape[0]
        self.vb.setRange(xRange=(0, w), yRange=(0, h))

    def _failed(self, msg: str) -> None:
        self.source = None
        self.run.bar.setFormat("sweep stopped")
        if "canceled" in msg:
            self.banner.warn("sweep stopped; the reference table was not built")
        else:
            self.banner.error(f"dot-grid sweep failed: {msg}")
        self.sync()

    def _done(self, vol) -> None:
        self.source = None
        self.state.reference = vol
        self.state.micro = None
        t = vol.table
        self.run.bar.setFormat("sweep complete")
        self.summary.setText(f"reference table: <b>{t.n}</b> points on <b>{t.n_planes}</b> "
                             f"planes (thesis: 600 = 30 dots × 20 planes)")
        self.banner.ok(f"{t.n} reference points on {t.n_planes} planes")
        self._changed()

    def ready(self) -> bool:
        return self.state.reference is not None

    def nextId(self) -> int:   # noqa: N802
        return Page.MICRO_SOLVE
