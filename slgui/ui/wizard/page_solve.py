"""Solve: camera, projector as an inverse camera, stereo, joint bundle adjustment.

Per-view reprojection errors are plotted and listed; flagged outliers can be dropped (or
any view unticked) and the session re-solved. On a digital-twin rig the result is also
compared with the twin's true calibration.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QComboBox, QGroupBox, QHBoxLayout, QLabel, QSplitter, QVBoxLayout,
                               QWidget)

from ...core.calibration.model import LensModel
from ..diagnostics.common import COLORS, SPACING, button, form, install_shortcuts, plot
from .page_base import WizardPage
from .pages import Page
from .pose_table import PoseTable

__all__ = ["SolvePage", "truth_comparison"]

_MODELS = (("full", "k1 k2 k3 p1 p2"), ("radial2", "k1 k2 + p1 p2"),
           ("radial2-notan", "k1 k2"), ("radial1-notan", "k1"), ("linear", "no distortion"))


def truth_comparison(result, truth) -> dict:
    """Relative focal-length and absolute principal-point / T errors against a known rig."""
    out = {}
    for dev in ("camera", "projector"):
        a, b = getattr(result.rig, dev), getattr(truth, dev)
        out[f"{dev}_f_pct"] = 100.0 * (a.fx / b.fx - 1.0)
        out[f"{dev}_pp_px"] = float(np.hypot(a.cx - b.cx, a.cy - b.cy))
    out["T_mm"] = float(np.linalg.norm(result.rig.T - truth.T))
    dR = result.rig.R @ truth.R.T
    out["R_deg"] = float(np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1))))
    return out


def _model_combo(default: str, tip: str) -> QComboBox:
    c = QComboBox()
    for k, desc in _MODELS:
        c.addItem(f"{k} ({desc})", k)
    c.setCurrentIndex([k for k, _ in _MODELS].index(default))
    c.setToolTip(tip)
    return c


class SolvePage(WizardPage):
    def __init__(self, wiz):
        super().__init__(wiz, "Solve",
                         "Calibrate camera and projector from the poses, then refine all "
                         "jointly. Drop views whose error stands out and solve again.")
        opts = QGroupBox("Lens models")
        f = form(opts)
        self.cam_model = _model_combo("radial2", "Distortion terms estimated for the camera; "
                                      "k3 only pays off with corners out to the image corners "
                                      "(wide-angle lenses)")
        self.proj_model = _model_combo("radial2", "Distortion terms for the projector (the "
                                       "thesis found a linear projector model sufficient)")
        f.addRow("Camera", self.cam_model)
        f.addRow("Projector", self.proj_model)
        self.solve_button = button("Solve", "Run the calibration", "F8", self.solve)
        self.solve_button.setMinimumHeight(34)
        self.drop_button = button("Drop flagged views", "Untick the outlier views and solve "
                                  "again", "Ctrl+D", self.drop_flagged)
        self.summary = QLabel("Not solved yet.")
        self.summary.setTextFormat(Qt.TextFormat.RichText)
        self.summary.setWordWrap(True)
        self.summary.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        self.summary.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        left.addWidget(opts)
        left.addWidget(self.solve_button)
        left.addWidget(self.drop_button)
        left.addWidget(self.summary, 1)
        lw = QWidget()
        lw.setLayout(left)
        lw.setMaximumWidth(360)
        self.errors = plot("Per-view reprojection error", "view", None, "RMS", "px")
        self.errors.setToolTip("Camera (blue) and projector (orange) RMS of each view; red "
                               "outline: flagged outlier")
        self.table = PoseTable(with_errors=True)
        self.table.enabledChanged.connect(self._toggle)
        right = QSplitter(Qt.Orientation.Vertical)
        right.addWidget(self.errors)
        right.addWidget(self.table)
        row = QHBoxLayout()
        row.setSpacing(SPACING)
        row.addWidget(lw)
        row.addWidget(right, 1)
        self.body.addLayout(row, 1)
        self._bars: list = []
        self.truth: dict | None = None
        install_shortcuts(self)

    def initializePage(self) -> None:   # noqa: N802
        s = self.state.session
        if s is not None:
            self.table.update_from(s)
        if self.state.result is None and s is not None and len(s.active) >= 3:
            self.solve()
        self.sync()

    def sync(self) -> None:
        have = self.state.session is not None
        self.solve_button.setEnabled(have and not self.busy)
        res = self.state.result
        self.drop_button.setEnabled(not self.busy and res is not None and bool(res.outlier_views))

    def _options(self):
        s = self.state.session
        return replace(s.options, camera_model=LensModel.parse(self.cam_model.currentData()),
                       projector_model=LensModel.parse(self.proj_model.currentData()))

    def solve(self) -> bool:
        s = self.state.session
        if s is None:
            self.banner.error("no poses: capture board poses first")
            return False
        s.options = self._options()
        self.state.result = None
        self.run.bar.setRange(0, 0)
        self.run.bar.setFormat("solving: camera, projector, stereo, bundle adjustment ...")
        self.banner.note(f"solving from {len(s.active)} views ...")
        self.submit(s.solve, done=self._solved, failed=self._failed)
        return True

    def _failed(self, msg: str) -> None:
        self.run.bar.setRange(0, 1)
        self.run.bar.setFormat("solve failed")
        self.banner.error(f"calibration failed: {msg}")

    def _solved(self, res) -> None:
        self.run.bar.setRange(0, 1)
        self.run.bar.setValue(1)
        self.run.bar.setFormat("solved")
        self.state.result = res
        self.state.verify = None
        s = self.state.session
        self.table.update_from(s)
        self._plot(res)
        truth = self.bridge.bench.rig if self.bridge.bench is not None else None
        self.truth = truth_comparison(res, truth) if truth is not None and res.rig else None
        self._summarise(res)
        if res.outlier_views:
            self.banner.warn(f"flagged views: {', '.join(res.outlier_views)} — drop them "
                             "(Ctrl+D) or untick others and solve again")
        else:
            self.banner.ok(f"solved: stereo RMS {res.stereo_rms:.3f} px over {len(res.names)} "
                           "views")
        self._changed()

    def _plot(self, res) -> None:
        pi = self.errors.getPlotItem()
        for b in self._bars:
            pi.removeItem(b)
        self._bars = []
        pv = res.per_view
        x = np.arange(len(pv))
        cam = np.array([v["camera_rms_px"] or 0.0 for v in pv])
        prj = np.array([v["projector_rms_px"] or 0.0 for v in pv])
        out = np.array([v["outlier"] for v in pv], bool)
        pens = [pg.mkPen(COLORS["bad"], width=2.5) if o else pg.mkPen(None) for o in out]
        b1 = pg.BarGraphItem(x=x - 0.18, height=cam, width=0.34, brush=COLORS["data"], pens=pens,
                             name="camera")
        b2 = pg.BarGraphItem(x=x + 0.18, height=prj, width=0.34, brush=COLORS["fit"], pens=pens,
                             name="projector")
        for b in (b1, b2):
            pi.addItem(b)
            self._bars.append(b)
        pi.getAxis("bottom").setTicks([[(i, v["name"].replace("pose_", "")) for i, v in
                                        enumerate(pv)]])
        pi.enableAutoRange()

    def _summarise(self, res) -> None:
        c, p, rig = res.camera, res.projector, res.rig

        def lens(l):
            return (f"f<sub>x</sub> {l.fx:.2f}, f<sub>y</sub> {l.fy:.2f}, c {l.cx:.1f}, "
                    f"{l.cy:.1f} px")
        rows = [("camera RMS", f"{res.camera_rms:.3f} px"),
                ("projector RMS", f"{res.projector_rms:.3f} px"),
                ("stereo RMS", f"{res.stereo_rms:.3f} px"), ("camera", lens(c))]
        if p is not None:
            rows.append(("projector", lens(p)))
        if rig is not None:
            rows.append(("baseline", f"{rig.baseline_mm:.2f} mm"))
        if self.truth:
            t = self.truth
            rows.append(("vs twin truth", f"f: camera {t['camera_f_pct']:+.2f} %, projector "
                         f"{t['projector_f_pct']:+.2f} %; T {t['T_mm']:.2f} mm; "
                         f"R {t['R_deg']:.3f}°"))
        html = "".join(f"<tr><td style='color:#555;padding-right:8px'>{k}</td><td><b>{v}</b>"
                       f"</td></tr>" for k, v in rows)
        self.summary.setText(f"<table>{html}</table>")

    def _toggle(self, name: str, on: bool) -> None:
        self.state.session.set_enabled(name, on)
        self.state.result = None
        self.banner.note(f"{name} {'included' if on else 'dropped'}: solve again (F8)")
        self._changed()

    def drop_flagged(self) -> None:
        res = self.state.result
        if res is None or not res.outlier_views:
            return
        for n in res.outlier_views:
            self.state.session.set_enabled(n, False)
        self.solve()

    def ready(self) -> bool:
        return self.state.result is not None and self.state.result.rig is not None

    def nextId(self) -> int:   # noqa: N802
        return Page.VERIFY
