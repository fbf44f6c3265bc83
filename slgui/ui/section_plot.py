"""Section profile plot: height (or depth / error) along a line between two picks."""
from __future__ import annotations

import numpy as np
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from .plotting import pg, plot_widget

__all__ = ["SectionPlot"]

_QUANTITY = {"height": "height above base plane", "depth": "depth z", "error": "error"}


class SectionPlot(QWidget):
    def __init__(self, parent=None):
        super().__init__(parent)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        self.plot = plot_widget("distance along section", "mm", "height", "mm")
        self.plot.setMinimumHeight(150)
        self.curve = self.plot.plot([], [], pen=pg.mkPen("#1f5f99", width=2), connect="finite")
        lay.addWidget(self.plot, 1)
        self.caption = QLabel("Section: right-click two points in Section mode")
        self.caption.setObjectName("hint")
        lay.addWidget(self.caption)
        self.profile = None

    def set_profile(self, prof) -> None:
        self.profile = prof
        self.plot.getPlotItem().setLabel("left", _QUANTITY.get(prof.quantity, prof.quantity),
                                         units="mm")
        self.curve.setData(np.nan_to_num(prof.distance, nan=0.0), prof.height, connect="finite")
        ok = np.isfinite(prof.height)
        if ok.any():
            self.caption.setText(f"Section {prof.length:.3f} mm long, {int(ok.sum())} points · "
                                 f"{prof.quantity} {np.nanmin(prof.height):.4f} .. "
                                 f"{np.nanmax(prof.height):.4f} mm "
                                 f"(range {np.nanmax(prof.height) - np.nanmin(prof.height):.4f} mm)")
        self.plot.getPlotItem().enableAutoRange()

    def clear(self) -> None:
        self.profile = None
        self.curve.setData([], [])
        self.caption.setText("Section: right-click two points in Section mode")
