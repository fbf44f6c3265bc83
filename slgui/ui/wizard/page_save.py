"""Save: write the rig file (atomic), with the calibration figures in its metadata."""
from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QFileDialog, QGroupBox, QHBoxLayout, QLabel, QLineEdit, QVBoxLayout

from ...io.rigfile import save_rig
from ..diagnostics.common import SPACING, button, form, install_shortcuts
from .page_base import WizardPage

__all__ = ["SavePage", "default_rig_path"]


def default_rig_path() -> str:
    base = os.environ.get("SLGUI_CONFIG_DIR") or str(Path.home())
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M")
    return str(Path(base) / f"rig-{stamp}.json")


class SavePage(WizardPage):
    """``saved(path)`` after the rig file is written."""

    saved = Signal(str)

    def __init__(self, wiz):
        super().__init__(wiz, "Save the calibration",
                         "Write the rig file (camera, projector, extrinsics; the calibration "
                         "figures and any LUT in its metadata).")
        box = QGroupBox("Rig file")
        f = form(box)
        self.name = QLineEdit()
        self.name.setToolTip("Name stored in the rig file")
        self.name.setMinimumWidth(420)
        self.path = QLineEdit(default_rig_path())
        self.path.setToolTip("Where to write the rig file (JSON)")
        self.path.setMinimumWidth(420)
        self.browse = button("Browse…", "Choose the file", "Ctrl+B", self.choose)
        row = QHBoxLayout()
        row.addWidget(self.path, 1)
        row.addWidget(self.browse)
        f.addRow("Name", self.name)
        f.addRow("File", row)
        self.save_button = button("Save rig file", "Write the calibration", "Ctrl+S", self.save)
        self.save_button.setMinimumHeight(34)
        self.summary = QLabel()
        self.summary.setTextFormat(Qt.TextFormat.RichText)
        self.summary.setWordWrap(True)
        v = QVBoxLayout()
        v.setSpacing(SPACING)
        v.addWidget(box)
        v.addWidget(self.save_button, 0, Qt.AlignmentFlag.AlignLeft)
        v.addWidget(self.summary)
        v.addStretch(1)
        self.body.addLayout(v, 1)
        self.run.hide()
        install_shortcuts(self)

    def initializePage(self) -> None:   # noqa: N802
        prof = self.bridge.profile
        if not self.name.text():
            self.name.setText(f"{prof.name if prof else 'rig'} calibration")
        rig = self.state.rig()
        if rig is None:
            self.summary.setText("<b>Nothing to save</b>: no solved calibration.")
            self.banner.error("solve the calibration first (Back)")
        else:
            cal = rig.extra.get("calibration", {})
            mic = rig.extra.get("microscope", {})
            bits = [f"path <b>{self.state.path}</b>", f"baseline {rig.baseline_mm:.2f} mm"]
            if "stereo_rms_px" in cal:
                bits.append(f"stereo RMS {cal['stereo_rms_px']:.3f} px, {cal.get('n_poses')} poses")
            if mic:
                r = mic.get("rms_px", {})
                bits.append(f"microscope RMS camera {r.get('camera', float('nan')):.3f} px, "
                            f"projector {r.get('projector', float('nan')):.3f} px")
            ver = cal.get("verify")
            if ver:
                bits.append(f"verified on a {ver['target']}: RMS {ver['rms_mm'] * 1000:.1f} µm")
            if "intensity_lut" in rig.extra:
                bits.append(f"intensity LUT ({rig.extra['intensity_lut']['kind']})")
            self.summary.setText(" · ".join(bits))
        self.sync()

    def sync(self) -> None:
        self.save_button.setEnabled(self.state.rig() is not None and not self.busy)

    def choose(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save rig file", self.path.text(),
                                              "Rig files (*.json)")
        if path:
            self.path.setText(path)

    def save(self) -> bool:
        rig = self.state.rig()
        if rig is None:
            self.banner.error("no solved calibration to save")
            return False
        path = Path(self.path.text().strip()).expanduser()
        if not path.name:
            self.banner.error("give a file name")
            return False
        if path.suffix.lower() != ".json":
            path = path.with_suffix(".json")
        if not path.parent.is_dir():
            self.banner.error(f"folder does not exist: {path.parent}")
            return False
        try:
            save_rig(rig, path, name=self.name.text().strip() or None)
        except (OSError, ValueError) as e:
            self.banner.error(f"could not write the rig file: {e}")
            return False
        self.state.mark_saved(str(path))
        self.path.setText(str(path))
        self.banner.ok(f"rig file written: {path}")
        self.completeChanged.emit()
        self.saved.emit(str(path))
        return True

    def ready(self) -> bool:
        """Finish once the calibration is written (Cancel closes without one)."""
        return self.state.saved_path is not None and not self.state.unsaved

    def nextId(self) -> int:   # noqa: N802
        return -1
