"""Table of the session's poses: enable/disable (drop a view), figures, warnings."""
from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import QAbstractItemView, QHeaderView, QTableWidget, QTableWidgetItem

from .coverage_view import pose_color

__all__ = ["PoseTable"]

_COLS = ("use", "pose", "camera pts", "projector pts", "camera area", "projector area",
         "camera RMS (px)", "projector RMS (px)", "notes")


def _fmt(v, nd: int = 3) -> str:
    return "—" if v is None or not np.isfinite(v) else f"{v:.{nd}f}"


class PoseTable(QTableWidget):
    """``enabledChanged(name, bool)`` when the user ticks a pose on or off."""

    enabledChanged = Signal(str, bool)

    def __init__(self, with_errors: bool = False, parent=None):
        super().__init__(0, len(_COLS), parent)
        self.with_errors = with_errors
        self.setHorizontalHeaderLabels(_COLS)
        self.verticalHeader().setVisible(False)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        hh = self.horizontalHeader()
        hh.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        hh.setStretchLastSection(True)
        for c in (6, 7):
            self.setColumnHidden(c, not with_errors)
        self.setToolTip("Untick a pose to leave it out of the solve (drop a bad view)")
        self.itemChanged.connect(self._item_changed)
        self._names: list[str] = []

    def selected_name(self) -> str | None:
        r = self.currentRow()
        return self._names[r] if 0 <= r < len(self._names) else None

    def update_from(self, session) -> None:
        self.blockSignals(True)
        self.setRowCount(len(session.poses))
        self._names = [p.name for p in session.poses]
        for r, p in enumerate(session.poses):
            use = QTableWidgetItem()
            use.setFlags(Qt.ItemFlag.ItemIsUserCheckable | Qt.ItemFlag.ItemIsEnabled
                         | Qt.ItemFlag.ItemIsSelectable)
            use.setCheckState(Qt.CheckState.Checked if p.enabled else Qt.CheckState.Unchecked)
            self.setItem(r, 0, use)
            name = QTableWidgetItem(p.name)
            name.setForeground(QBrush(QColor(pose_color(r))))
            self.setItem(r, 1, name)
            notes = list(p.warnings)
            if p.outlier:
                notes.insert(0, "outlier: this view's error is far above the others")
            vals = (str(p.n_camera), str(p.n_projector),
                    f"{100 * p.camera_hull_fraction:.0f} %",
                    f"{100 * p.projector_hull_fraction:.0f} %" if p.projector is not None else "—",
                    _fmt(p.camera_rms), _fmt(p.projector_rms), "; ".join(notes))
            for c, v in enumerate(vals, start=2):
                it = QTableWidgetItem(v)
                if c < 8:
                    it.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                if c == 8 and notes:
                    it.setToolTip("\n".join(notes))
                if p.outlier and c in (6, 7, 8):
                    it.setBackground(QBrush(QColor("#fbe3e0")))
                self.setItem(r, c, it)
        self.blockSignals(False)

    def _item_changed(self, it: QTableWidgetItem) -> None:
        if it.column() != 0 or it.row() >= len(self._names):
            return
        self.enabledChanged.emit(self._names[it.row()], it.checkState() == Qt.CheckState.Checked)
