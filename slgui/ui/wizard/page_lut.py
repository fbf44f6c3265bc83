"""Intensity LUT step: the intensity panel inside the wizard (optional).

The LUT made here pre-distorts the calibration patterns (and is stored in the rig file's
``intensity_lut`` key) when *Use for the calibration patterns* is ticked. On a twin rig a
white plane is put under the sensor for the sweep.
"""
from __future__ import annotations

from PySide6.QtWidgets import QCheckBox

from ..diagnostics import IntensityPanel
from .page_base import WizardPage
from .pages import Page
from .twin_board import place_scene, twin_kind

__all__ = ["LutPage"]


class LutPage(WizardPage):
    def __init__(self, wiz):
        super().__init__(wiz, "Intensity LUT (optional)",
                         "Measure the camera-projector response and linearise it (thesis "
                         "3.2.1, Figs 22-26). Skip with Next to calibrate without a LUT.")
        self.panel = IntensityPanel(self.bridge)
        self.panel.layout().setContentsMargins(0, 0, 0, 0)
        self.use = QCheckBox("Use this LUT for the calibration patterns (and store it in the "
                             "rig file)")
        self.use.setChecked(True)
        self.use.setToolTip("Pre-distort the fringe patterns of the board poses with the LUT")
        self.body.addWidget(self.panel, 1)
        self.body.addWidget(self.use)
        self.run.hide()                       # the panel has its own progress and banner
        self.banner.hide()
        self.panel.run.runningChanged.connect(lambda _r: self._changed())
        self.panel.lutChanged.connect(lambda _l: self._changed())
        self._placed = False

    @property
    def busy(self) -> bool:
        return super().busy or self.panel.run.running or self.panel.jobs.busy

    def initializePage(self) -> None:   # noqa: N802
        bench = self.bridge.bench
        if bench is not None and twin_kind(self.bridge) == "macro" and not self._placed:
            self.panel.setEnabled(False)

            def placed(_s=None):
                self.panel.setEnabled(True)

            def failed(msg):
                placed()
                self.panel.banner.error(msg)

            self.submit(place_scene, bench, "plane", done=placed, failed=failed)
            self._placed = True
            self.panel.banner.note("digital twin: a white plane is under the sensor for the "
                                   "sweep")

    def validatePage(self) -> bool:   # noqa: N802
        self.state.lut = self.panel.state.lut
        self.state.use_lut = self.use.isChecked() and self.state.lut is not None
        return True

    def nextId(self) -> int:   # noqa: N802
        return Page.POSES
