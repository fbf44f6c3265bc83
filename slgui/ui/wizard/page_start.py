"""Start page: which rig is connected and which calibration path to follow."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QButtonGroup, QGroupBox, QLabel, QRadioButton, QVBoxLayout

from .page_base import WizardPage
from .state import MACRO, MICRO
from .twin_board import twin_kind

__all__ = ["StartPage"]

_MACRO_STEPS = ("rig check", "intensity LUT", "board poses", "solve", "verify", "save")
_MICRO_STEPS = ("stage and focus check", "dot-grid z sweep with focus stacks",
                "solve the microscope model", "verify", "save")


class StartPage(WizardPage):
    def __init__(self, wiz):
        super().__init__(wiz, "Calibrate the rig",
                         "Choose the calibration path. Every step can be revisited with Back; "
                         "nothing measured is lost until you close the wizard.")
        self.rig_label = QLabel()
        self.rig_label.setTextFormat(Qt.TextFormat.RichText)
        self.rig_label.setWordWrap(True)
        box = QGroupBox("Calibration path")
        v = QVBoxLayout(box)
        self.macro = QRadioButton("&Macro: projector-camera rig with a calibration board "
                                  "(thesis 3.2, projector as an inverse camera)")
        self.micro = QRadioButton("M&icro: microscope rig, stage-moved dot grid with focus "
                                  "stacks (thesis 5.4, 6.2)")
        self.macro.setToolTip(" → ".join(_MACRO_STEPS))
        self.micro.setToolTip(" → ".join(_MICRO_STEPS))
        self.group = QButtonGroup(self)
        for b in (self.macro, self.micro):
            self.group.addButton(b)
            v.addWidget(b)
        self.steps = QLabel()
        self.steps.setWordWrap(True)
        self.steps.setTextFormat(Qt.TextFormat.RichText)
        v.addWidget(self.steps)
        self.macro.toggled.connect(self._path_changed)
        self.body.addWidget(self.rig_label)
        self.body.addWidget(box)
        self.body.addStretch(1)
        self.run.hide()
        self.bridge.connectedChanged.connect(lambda _c: self.initializePage())

    def initializePage(self) -> None:   # noqa: N802
        b = self.bridge
        if not b.is_connected:
            self.rig_label.setText("<b>No rig connected.</b>")
            self.banner.error("connect a rig (the macro or micro twin, or a real rig) before "
                              "calibrating")
            self.completeChanged.emit()
            return
        self.banner.clear()
        prof = b.profile
        kind = twin_kind(b)
        devs = b.devices
        w, h = devs.projector.resolution
        ch, cw = devs.camera.sensor_shape
        self.state.projector_size = (int(w), int(h))
        twin = f" — digital twin ({kind})" if kind else ""
        self.rig_label.setText(
            f"Connected: <b>{prof.name if prof else 'rig'}</b>{twin}<br>camera {cw} × {ch} px, "
            f"projector {w} × {h} px, stage {'yes' if devs.stage else 'no'}, focus drive "
            f"{'yes' if devs.focus else 'no'}")
        micro_possible = devs.stage is not None and devs.focus is not None
        self.micro.setEnabled(micro_possible)
        if not self.group.checkedButton():
            want_micro = kind == "micro" or (kind is None and micro_possible)
            (self.micro if want_micro and micro_possible else self.macro).setChecked(True)
        self._path_changed()
        self.completeChanged.emit()

    def _path_changed(self, *_a) -> None:
        path = MICRO if self.micro.isChecked() else MACRO
        if path != self.state.path:
            self.state.path = path
        steps = _MICRO_STEPS if path == MICRO else _MACRO_STEPS
        self.steps.setText("Steps: " + " → ".join(f"<b>{s}</b>" for s in steps))

    def ready(self) -> bool:
        return self.bridge.is_connected and self.group.checkedButton() is not None

    def nextId(self) -> int:   # noqa: N802
        from .pages import Page

        return Page.MICRO_CHECK if self.state.path == MICRO else Page.RIG
