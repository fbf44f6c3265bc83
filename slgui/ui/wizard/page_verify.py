"""Verify: scan a flat plane or a step block with the new calibration, show the error.

The scan runs through the engine without reconstruction; the frames are reconstructed
with the *new* rig (not the one the engine has loaded) and evaluated (:mod:`.verify_model`).
On a digital-twin rig the twin puts the chosen target under the sensor. Used by the macro
path and, with ``micro=True``, by the micro path.
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QComboBox, QGroupBox, QHBoxLayout, QLabel, QLineEdit,
                               QVBoxLayout, QWidget)

from ...core.patterns import make_preset
from ...engine.sequences import ScanSequence
from ..diagnostics.common import SPACING, button, form, install_shortcuts
from .page_base import WizardPage, image_view
from .pages import Page
from .twin_board import place_scene, twin_kind
from .verify_model import TARGETS, parse_heights, verify_scan

__all__ = ["VerifyPage"]


class VerifyPage(WizardPage):
    def __init__(self, wiz, micro: bool = False):
        super().__init__(wiz, "Verify" + (" (micro)" if micro else ""),
                         "Scan a known target with the new calibration: a flat plane (RMS "
                         "and flatness) or a certified step block (step heights).")
        self.micro = micro
        box = QGroupBox("Target")
        f = form(box)
        self.target = QComboBox()
        for k, v in TARGETS.items():
            self.target.addItem(v, k)
        self.target.setToolTip("What is under the sensor")
        self.heights = QLineEdit("0.01, 0.025, 0.05" if micro else "1, 2.5, 5")
        self.heights.setToolTip("Certified step heights in mm, lowest first")
        self.preset = QComboBox()
        self.preset.addItems(["multifreq", "graycode-ps", "thesis"])
        self.preset.setToolTip("Pattern set of the verification scan")
        f.addRow("Target", self.target)
        f.addRow("Step heights (mm)", self.heights)
        f.addRow("Patterns", self.preset)
        self.scan_button = button("Scan and evaluate", "Scan the target and measure the error",
                                  "F8", self.scan)
        self.scan_button.setMinimumHeight(34)
        self.result_label = QLabel("Not verified yet (optional: Next skips).")
        self.result_label.setTextFormat(Qt.TextFormat.RichText)
        self.result_label.setWordWrap(True)
        self.result_label.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        self.result_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        left.addWidget(box)
        left.addWidget(self.scan_button)
        left.addWidget(self.result_label, 1)
        lw = QWidget()
        lw.setLayout(left)
        lw.setMaximumWidth(360)
        self.view, self.vb, self.img = image_view("Residual map")
        self.map_title = pg.TextItem("", color="#dddddd", anchor=(0, 0))
        self.vb.addItem(self.map_title)
        self.cbar = pg.ColorBarItem(values=(-0.1, 0.1), colorMap=pg.colormap.get("CET-D1"),
                                    label="mm", interactive=False)
        self.cbar.setImageItem(self.img)
        self.view.ci.addItem(self.cbar, row=0, col=1)
        row = QHBoxLayout()
        row.setSpacing(SPACING)
        row.addWidget(lw)
        row.addWidget(self.view, 1)
        self.body.addLayout(row, 1)
        self.target.currentIndexChanged.connect(lambda _i: self.sync())
        self._ps = None
        install_shortcuts(self)

    def sync(self) -> None:
        self.heights.setEnabled(self.target.currentData() == "step")
        self.scan_button.setEnabled(self.bridge.is_connected and not self.busy
                                    and self.state.rig() is not None)

    def initializePage(self) -> None:   # noqa: N802
        if self.state.rig() is None:
            self.banner.error("no calibration to verify: solve first")
        self.sync()

    # -- scan -----------------------------------------------------------------------------------
    def scan(self) -> bool:
        rig = self.state.rig()
        if rig is None:
            self.banner.error("no calibration to verify: solve first")
            return False
        target = self.target.currentData()
        try:
            heights = parse_heights(self.heights.text()) if target == "step" else ()
        except ValueError as e:
            self.banner.error(str(e))
            return False
        w, h = self.state.projector_size
        ps = make_preset(self.preset.currentText(), w, h)
        if self.state.lut is not None and self.state.use_lut:
            ps = ps.with_lut(self.state.lut.to_dict())
        self._ps, self._target, self._heights = ps, target, heights
        bench = self.bridge.bench
        if bench is not None and twin_kind(self.bridge) is not None:
            name = "plane" if target == "plane" else "step-block"
            kw = {} if target == "plane" else {"steps": heights}
            self.banner.note(f"digital twin: placing a {TARGETS[target]} under the sensor ...")
            self.submit(place_scene, bench, name, micro=self.micro, done=lambda _s: self._run(),
                        **kw)
        else:
            self._run()
        return True

    def _run(self) -> None:
        if self.micro:      # back to the in-focus start of the sweep
            f0 = self.state.focus0
            self.command("stage", lambda d: self.bridge.move_stage(0.0, done=d),
                         lambda _r: self.command("focus",
                                                 lambda d: self.bridge.move_focus(f0, done=d),
                                                 lambda _r: self._scan()))
        else:
            self._scan()

    def _scan(self) -> None:
        seq = ScanSequence(patterns=self._ps, reconstruct=False, label="calibration check")
        if self.run.start(seq, self._scanned):
            self.banner.note("scanning the target ...")

    def _scanned(self, res) -> None:
        if not res.ok:
            return
        self.banner.note("reconstructing with the new calibration ...")
        bits = int(self.bridge.devices.camera.bit_depth)
        self.submit(verify_scan, self.state.rig(), self._ps, res.data.frames, self._target,
                    self._heights, bits, done=self._evaluated,
                    failed=lambda m: self.banner.error(f"verification failed: {m}"))

    def _evaluated(self, out: dict) -> None:
        self.state.verify = out
        m = out["_map"]
        lim = float(np.nanpercentile(np.abs(m), 99)) if np.isfinite(m).any() else 1.0
        if out["target"] == "plane":
            self.cbar.setLevels((-lim, lim))
            self.img.setImage(m, autoLevels=False)
            um = 1000.0
            txt = (f"<b>{TARGETS['plane']}</b>: RMS <b>{out['rms_mm'] * um:.1f} µm</b>, flatness "
                   f"{out['flatness_mm'] * um:.1f} µm over {out['points']} points "
                   f"({100 * out['coverage']:.0f} % of the image)")
            self.banner.ok(f"plane RMS {out['rms_mm'] * um:.1f} µm")
        else:
            hi = float(np.nanpercentile(m, 99.5))
            self.cbar.setLevels((min(0.0, -0.1 * hi), hi))
            self.img.setImage(m, autoLevels=False)
            rows = "".join(f"<tr><td>{s['name']}</td><td align='right'>{s['certified_mm']:g}</td>"
                           f"<td align='right'>{s['measured_mm']:.4f}</td><td align='right'>"
                           f"{s['error_mm'] * 1000:+.1f} µm</td></tr>" for s in out["steps"])
            txt = (f"<b>{TARGETS['step']}</b>: base RMS {out['base_rms_mm'] * 1000:.1f} µm, "
                   f"largest step error <b>{out['max_step_error_mm'] * 1000:.1f} µm</b>"
                   f"<table cellspacing='4'><tr><th>step</th><th>certified (mm)</th>"
                   f"<th>measured (mm)</th><th>error</th></tr>{rows}</table>")
            self.banner.ok(f"step heights within {out['max_step_error_mm'] * 1000:.1f} µm")
        self.map_title.setText(out["_map_label"])
        self.vb.autoRange()
        self.result_label.setText(txt)

    def nextId(self) -> int:   # noqa: N802
        return Page.SAVE
