"""Rig check: devices and capabilities, then a white frame through camera and projector.

The check projects full white, takes one frame, blanks the projector and reports the
image level at the centre and the share of saturated pixels -- the exposure must leave
head-room for the patterns (thesis 3.2.1: avoid camera saturation).
"""
from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QAbstractItemView, QHBoxLayout, QHeaderView, QLabel, QTableWidget,
                               QTableWidgetItem, QVBoxLayout)

from ..diagnostics.common import SPACING, button, install_shortcuts
from .page_base import WizardPage, image_view, show_image
from .pages import Page

__all__ = ["RigCheckPage", "frame_stats"]


def frame_stats(image, max_level: float) -> dict:
    """Mean of the central quarter, overall max and saturated share of a frame."""
    a = np.asarray(image, np.float64)
    h, w = a.shape
    c = a[h // 4: 3 * h // 4, w // 4: 3 * w // 4]
    return {"centre_mean": float(c.mean()), "max": float(a.max()),
            "saturated": float((a >= max_level - 0.5).mean()),
            "relative": float(c.mean() / max_level)}


class RigCheckPage(WizardPage):
    def __init__(self, wiz):
        super().__init__(wiz, "Rig check",
                         "The devices of the connected rig, and one white frame through "
                         "projector and camera to check aim and exposure.")
        self.table = QTableWidget(0, 3)
        self.table.setHorizontalHeaderLabels(["device", "model", "capabilities"])
        self.table.verticalHeader().setVisible(False)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.table.horizontalHeader().setStretchLastSection(True)
        self.view, self.vb, self.img = image_view("White frame as the camera sees it")
        self.stats = QLabel("Not checked yet.")
        self.stats.setTextFormat(Qt.TextFormat.RichText)
        self.stats.setWordWrap(True)
        self.check_button = button("Check camera and projector", "Project white, take a frame, "
                                   "blank", "F8", self.check)
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        left.addWidget(self.table, 1)
        left.addWidget(self.check_button)
        left.addWidget(self.stats)
        row = QHBoxLayout()
        row.setSpacing(SPACING)
        row.addLayout(left, 1)
        row.addWidget(self.view, 1)
        self.body.addLayout(row, 1)
        self.result: dict | None = None
        self.run.hide()                       # commands, not sequences: the banner reports
        install_shortcuts(self)

    def initializePage(self) -> None:   # noqa: N802
        devs = self.bridge.devices
        caps = self.bridge.capabilities()
        rows = [] if devs is None else devs.devices()
        self.table.setRowCount(len(rows))
        for r, d in enumerate(rows):
            info = d.info()
            flags = caps.get(d.role)
            names = ", ".join(m.name.lower().replace("_", " ") for m in flags) if flags else ""
            for c, v in enumerate((d.role, f"{info.model or info.driver}", names)):
                self.table.setItem(r, c, QTableWidgetItem(v))
        self.table.resizeColumnsToContents()
        self.sync()

    def sync(self) -> None:
        self.check_button.setEnabled(self.bridge.is_connected and not self.busy)

    def check(self) -> bool:
        devs = self.bridge.devices
        if devs is None:
            self.banner.error("no rig connected")
            return False
        w, h = devs.projector.resolution
        mx = (1 << int(devs.projector.bit_depth)) - 1
        white = np.full((h, w), mx, np.uint8 if mx <= 255 else np.uint16)
        self.banner.note("projecting white ...")
        return self.command("projector", lambda d: self.bridge.show_image(white, done=d),
                            self._shown)

    def _shown(self, _r) -> None:
        self.command("camera", lambda d: self.bridge.snap(done=d), self._snapped)

    def _snapped(self, frame) -> None:
        self.bridge.blank()
        devs = self.bridge.devices
        st = frame_stats(frame.image, float(devs.camera.max_level))
        show_image(self.img, frame.image, (0, float(devs.camera.max_level)))
        self.result = st
        txt = (f"centre level <b>{st['centre_mean']:.1f}</b> ({100 * st['relative']:.0f} % of "
               f"full scale), max {st['max']:.0f}, saturated <b>{100 * st['saturated']:.2f} %</b>")
        self.stats.setText(txt)
        if st["saturated"] > 0.01:
            self.banner.warn("more than 1 % of the pixels saturate under white: lower the "
                             "exposure or close the aperture")
        elif st["relative"] < 0.15:
            self.banner.warn("the white frame is dark: raise the exposure or check the aim")
        else:
            self.banner.ok("camera and projector respond; exposure leaves head-room")
        self._changed()

    def ready(self) -> bool:
        return self.result is not None

    def nextId(self) -> int:   # noqa: N802
        return Page.LUT
