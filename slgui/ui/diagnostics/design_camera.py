"""Camera selection calculator: eqs 28-31 for a list of candidate cameras, ranked.

The candidates are an editable table (full well, dark and readout noise in electrons,
ADC bits, quantum efficiency at the working wavelength); the result table lists the
smallest intensity unit (eq 28), electrons per projected grey level (eq 29) and the
hardware error without (eq 30) and with (eq 31) the quantum efficiency, best first.
"""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QAbstractItemView, QHBoxLayout, QHeaderView, QLabel,
                               QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from ...core.design import CameraSpec, rank_cameras
from .common import SPACING, Banner, button, form, ispin

__all__ = ["CameraSelectionView", "DEFAULT_CAMERAS"]

#: (name, full well e-, dark noise e-, readout noise e-, ADC bits, QE %); the Adimec
#: figures are its datasheet's (thesis Table 14; no dark-noise figure survives)
DEFAULT_CAMERAS = (("Adimec Quartz Q-4A180", 13500.0, 0.0, 13.0, 10, 40.0),)
_SPEC_COLS = ("camera", "full well (e⁻)", "dark noise (e⁻)", "read noise (e⁻)", "ADC (bits)",
              "QE (%)")
_OUT_COLS = ("rank", "camera", "e_Cmin (e⁻/DN), eq 28", "e⁻ per grey level, eq 29",
             "ε_max, eq 30", "ε_max(λ), eq 31")


def _num(text: str) -> QTableWidgetItem:
    it = QTableWidgetItem(text)
    it.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    return it


class CameraSelectionView(QWidget):
    def __init__(self, banner: Banner, parent: QWidget | None = None):
        super().__init__(parent)
        self.banner = banner
        self.ranked: list = []
        self.specs = QTableWidget(0, len(_SPEC_COLS))
        self.specs.setHorizontalHeaderLabels(_SPEC_COLS)
        self.specs.setToolTip("Edit the cells (double-click or F2); units in the headers")
        self.specs.verticalHeader().setVisible(False)
        self.specs.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.specs.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        for row in DEFAULT_CAMERAS:
            self._add_row(row)
        self.specs.itemChanged.connect(lambda _it: self.recompute())
        self.levels = ispin(256, 2, 65536, 1, "levels", "Projector grey levels P (8-bit: 256)")
        self.levels.valueChanged.connect(lambda _v: self.recompute())
        self.add_button = button("Add camera", "Add a candidate (a copy of the selected row)",
                                 "Ctrl+Shift+N", self.add_camera)
        self.remove_button = button("Remove", "Remove the selected candidate", "Ctrl+Shift+Del",
                                    self.remove_camera)
        self.out = QTableWidget(0, len(_OUT_COLS))
        self.out.setHorizontalHeaderLabels(_OUT_COLS)
        self.out.verticalHeader().setVisible(False)
        self.out.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.out.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        self.out.setToolTip("Smaller ε is better: 100 % means the camera noise equals one "
                            "projected grey level")
        top = QHBoxLayout()
        fl = form()
        fl.setContentsMargins(0, 0, 0, 0)
        fl.addRow("Projector levels", self.levels)
        top.addLayout(fl)
        top.addStretch(1)
        top.addWidget(self.add_button)
        top.addWidget(self.remove_button)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(SPACING)
        lay.addWidget(QLabel("<b>Candidates</b>"))
        lay.addLayout(top)
        lay.addWidget(self.specs, 1)
        lay.addWidget(QLabel("<b>Hardware error</b> (eqs 28-31), best first"))
        lay.addWidget(self.out, 1)
        self.recompute()

    def _add_row(self, row) -> None:
        r = self.specs.rowCount()
        self.specs.blockSignals(True)
        self.specs.insertRow(r)
        for c, v in enumerate(row):
            self.specs.setItem(r, c, QTableWidgetItem(str(v)) if c == 0 else _num(f"{v:g}"))
        self.specs.blockSignals(False)

    def add_camera(self) -> None:
        src = self.specs.currentRow()
        src = src if src >= 0 else self.specs.rowCount() - 1
        if src >= 0:
            row = [self.specs.item(src, c).text() for c in range(len(_SPEC_COLS))]
            row[0] = f"camera {self.specs.rowCount() + 1}"
            self._add_row([row[0]] + [float(v) for v in row[1:]])
        else:
            self._add_row(DEFAULT_CAMERAS[0])
        self.recompute()

    def remove_camera(self) -> None:
        r = self.specs.currentRow()
        if r >= 0:
            self.specs.removeRow(r)
            self.recompute()

    def cameras(self) -> list[CameraSpec]:
        out = []
        for r in range(self.specs.rowCount()):
            cells = [self.specs.item(r, c).text().strip() if self.specs.item(r, c) else ""
                     for c in range(len(_SPEC_COLS))]
            name = cells[0] or f"camera {r + 1}"
            try:
                fw, dark, read, bits, qe = (float(v) for v in cells[1:])
            except ValueError:
                raise ValueError(f"camera {name!r}: every number cell must hold a number") from None
            if bits != int(bits):
                raise ValueError(f"camera {name!r}: ADC bits must be a whole number")
            out.append(CameraSpec(name, fw, dark, read, int(bits), qe / 100.0))
        return out

    def recompute(self) -> None:
        try:
            self.ranked = rank_cameras(self.cameras(), self.levels.value())
        except ValueError as e:
            self.banner.error(f"camera selection: {e}")
            self.out.setRowCount(0)
            return
        self.out.setRowCount(len(self.ranked))
        for r, e in enumerate(self.ranked):
            vals = (str(r + 1), e.name, f"{e.e_cmin:.2f}", f"{e.e_cmax_per_level:.1f}",
                    f"{100 * e.eps_max:.1f} %", f"{100 * e.eps_max_lambda:.1f} %")
            for c, v in enumerate(vals):
                self.out.setItem(r, c, QTableWidgetItem(v) if c == 1 else _num(v))
        if self.banner.kind == "error" and self.banner.text().startswith("camera selection"):
            self.banner.clear()
