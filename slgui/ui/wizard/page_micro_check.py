"""Micro: stage and focus check. Move the stage, sweep the focus drive under white light,
find the in-focus position (depth from focus over the image, thesis 5.5) -- the start of
the dot-grid sweep. On a twin rig the dot grid is put under the microscope."""
from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QGroupBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from ...core.focus import depth_from_focus, focus_measure
from ...engine.sequences import FocusStack
from ..diagnostics.common import (COLORS, PEN, SPACING, button, dspin, form, install_shortcuts,
                                  ispin, plot)
from .page_base import WizardPage, image_view, show_image
from .pages import Page
from .twin_board import place_scene, twin_kind

__all__ = ["MicroCheckPage", "best_focus"]


def best_focus(slices, positions) -> tuple[float, np.ndarray]:
    """In-focus position of a flat target (median depth from focus) and each slice's mean
    focus measure (normalised grey-level variance)."""
    imgs = [np.asarray(s, np.float64) for s in slices]
    fd = depth_from_focus(imgs, positions)
    ok = fd.confidence > 0.05
    pos = float(np.median(fd.depth[ok])) if ok.any() else float(np.median(fd.depth))
    curve = np.array([float(focus_measure(i).mean()) for i in imgs])
    return pos, curve


class MicroCheckPage(WizardPage):
    def __init__(self, wiz):
        super().__init__(wiz, "Stage and focus check",
                         "Check that stage and focus drive move, and find the in-focus "
                         "position of the microscope on the target.")
        sbox = QGroupBox("Stage")
        f = form(sbox)
        self.stage_pos = QLabel("—")
        self.stage_to = dspin(0.0, -1000.0, 1000.0, 0.01, "mm", 4, "Stage target position")
        self.move_button = button("Move stage", "Move the stage to the target", "Ctrl+M",
                                  self.move_stage)
        f.addRow("Position", self.stage_pos)
        f.addRow("Move to", self.stage_to)
        f.addRow(self.move_button)
        fbox = QGroupBox("Focus sweep (white light)")
        f2 = form(fbox)
        self.centre = dspin(0.0, -1000.0, 1000.0, 0.001, "mm", 4, "Centre of the focus sweep")
        self.half = dspin(0.02, 0.0001, 100.0, 0.001, "mm", 4, "Half range of the sweep")
        self.steps = ispin(9, 3, 201, 1, "slices", "Focus positions of the sweep")
        for lab, w in (("Centre", self.centre), ("± range", self.half), ("Slices", self.steps)):
            f2.addRow(lab, w)
        self.sweep_button = button("Run focus sweep", "Capture white frames through the focus "
                                   "range and find the best focus", "F8", self.sweep)
        f2.addRow(self.sweep_button)
        self.focus_label = QLabel("Not measured yet.")
        self.focus_label.setTextFormat(Qt.TextFormat.RichText)
        self.focus_label.setWordWrap(True)
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        left.addWidget(sbox)
        left.addWidget(fbox)
        left.addWidget(self.focus_label, 1)
        lw = QWidget()
        lw.setLayout(left)
        lw.setMaximumWidth(340)
        self.curve_plot = plot("Focus measure", "focus position", "mm", "mean NGLV", None,
                               legend=False)
        self.curve = self.curve_plot.getPlotItem().plot([], [], pen=PEN("data", 1.5), symbol="o",
                                                        symbolSize=5, symbolBrush=COLORS["data"])
        from pyqtgraph import InfiniteLine

        self.best_line = InfiniteLine(angle=90, pen=PEN("fit", 1.5))
        self.best_line.hide()
        self.curve_plot.getPlotItem().addItem(self.best_line)
        self.view, self.vb, self.img = image_view("Sharpest slice")
        right = QVBoxLayout()
        right.addWidget(self.curve_plot, 1)
        right.addWidget(self.view, 1)
        row = QHBoxLayout()
        row.setSpacing(SPACING)
        row.addWidget(lw)
        row.addLayout(right, 1)
        self.body.addLayout(row, 1)
        self.measured = False
        self._placed = False
        install_shortcuts(self)

    def initializePage(self) -> None:   # noqa: N802
        devs = self.bridge.devices
        if devs is None or devs.stage is None or devs.focus is None:
            self.banner.error("the micro path needs a stage and a focus drive")
            self.sync()
            return
        lo, hi = devs.stage.limits
        self.stage_to.setRange(lo, hi)
        flo, fhi = devs.focus.limits
        self.centre.setRange(flo, fhi)
        self.centre.setValue(float(devs.focus.position))
        self.stage_pos.setText(f"{devs.stage.position:.4f} mm (limits {lo:g} … {hi:g})")
        bench = self.bridge.bench
        if bench is not None and twin_kind(self.bridge) == "micro" and not self._placed:
            self._placed = True
            self.banner.note("digital twin: the dot grid goes under the microscope ...")
            self.submit(place_scene, bench, "dot-grid", micro=True,
                        done=lambda _s: self.banner.ok("dot grid in place"))
        self.sync()

    def sync(self) -> None:
        devs = self.bridge.devices
        ok = devs is not None and devs.stage is not None and devs.focus is not None
        for b in (self.move_button, self.sweep_button):
            b.setEnabled(ok and not self.busy)

    def move_stage(self) -> bool:
        z = self.stage_to.value()

        def moved(_r):
            self.stage_pos.setText(f"{self.bridge.devices.stage.position:.4f} mm")
            self.banner.ok(f"stage at {self.bridge.devices.stage.position:.4f} mm")
        return self.command("stage", lambda d: self.bridge.move_stage(z, done=d), moved)

    def sweep(self) -> bool:
        c, h, n = self.centre.value(), self.half.value(), self.steps.value()
        pos = tuple(float(p) for p in np.linspace(c - h, c + h, n))
        try:
            seq = FocusStack(positions=pos, patterns=None, label="focus check")
        except ValueError as e:
            self.banner.error(str(e))
            return False
        self._positions = pos
        return self.run.start(seq, self._swept)

    def _swept(self, res) -> None:
        if not res.ok:
            return
        slices = [s["white"] for s in res.data.slices]
        self.submit(best_focus, slices, self._positions,
                    done=lambda out: self._found(out, slices))

    def _found(self, out, slices) -> None:
        pos, curve = out
        self.curve.setData(self._positions, curve)
        self.best_line.setValue(pos)
        self.best_line.show()
        show_image(self.img, slices[int(np.argmax(curve))])
        self.state.focus0 = pos
        self.measured = True
        edge = min(abs(pos - self._positions[0]), abs(pos - self._positions[-1]))
        step = abs(self._positions[1] - self._positions[0])
        self.focus_label.setText(f"best focus <b>{pos:.4f} mm</b> (sharpest slice at "
                                 f"{self._positions[int(np.argmax(curve))]:.4f} mm)")
        if edge < step:
            self.banner.warn("the best focus is at the edge of the sweep: widen or move it")
        else:
            self.banner.ok(f"in focus at {pos:.4f} mm: the sweep starts here")
        self._changed()

    def ready(self) -> bool:
        return self.measured

    def nextId(self) -> int:   # noqa: N802
        return Page.MICRO_SWEEP
