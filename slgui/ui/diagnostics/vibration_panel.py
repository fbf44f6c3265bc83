"""Vibration panel: one-pixel line test through the engine and accelerometer analysis.

Thesis 5.3.3: the line test shows the vibration the camera sees (±2 px horizontally, ±3 px
vertically before damping, Fig 76; ±1 px after, Fig 83); the accelerometer recording
finds its sources (ground 20-40 Hz, projector fans) and eq. 35 turns each peak into a
displacement and, over the 0.65 µm labelling pixel, a projector-pixel error (thesis:
0.26 µm, 39 % labelling error). On the digital twin, *Twin jitter* injects vibration.
"""
from __future__ import annotations

from PySide6.QtWidgets import QTabWidget, QVBoxLayout, QWidget

from .accel_view import AccelView
from .common import MARGIN, SPACING, Banner, install_shortcuts
from .line_trials_view import LineTrialsView

__all__ = ["VibrationPanel"]


class VibrationPanel(QWidget):
    """``VibrationPanel(bridge)``: tabs *Line test* and *Accelerometer* (Alt+1 / Alt+2)."""

    def __init__(self, bridge, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("VibrationPanel")
        self.setWindowTitle("Vibration")
        self.bridge = bridge
        self.banner = Banner()
        self.trials = LineTrialsView(bridge, self.banner)
        self.accel = AccelView(self.banner)
        self.tabs = QTabWidget()
        self.tabs.addTab(self.trials, "Line test (Figs 76/83)")
        self.tabs.addTab(self.accel, "Accelerometer (eq. 35)")
        self.tabs.setTabToolTip(0, "Project a one-pixel line N times and plot where the camera "
                                "sees it (Alt+1)")
        self.tabs.setTabToolTip(1, "Spectrum of an accelerometer recording, displacement and "
                                "projector-pixel error of its peaks (Alt+2)")
        from PySide6.QtGui import QKeySequence, QShortcut

        for i in range(2):
            sc = QShortcut(QKeySequence(f"Alt+{i + 1}"), self)
            sc.activated.connect(lambda i=i: self.tabs.setCurrentIndex(i))
        lay = QVBoxLayout(self)
        lay.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        lay.setSpacing(SPACING)
        lay.addWidget(self.tabs, 1)
        lay.addWidget(self.banner)
        install_shortcuts(self)
