"""System design panel: the thesis' design formulas as interactive calculators.

Tabs: *Triangulation* (eqs 8-16: Table 1 inputs -> Table 2 outputs, compared with the
values the thesis text keeps), *Microscope* (eqs 27, 32-34), *Camera selection* (eqs
28-31). Needs no rig: ``DesignPanel(parent=None)``.
"""
from __future__ import annotations

from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import QTabWidget, QVBoxLayout, QWidget

from .common import MARGIN, SPACING, Banner, install_shortcuts
from .design_camera import CameraSelectionView
from .design_layout import TriangulationView
from .design_micro import MicroscopeView

__all__ = ["DesignPanel"]


class DesignPanel(QWidget):
    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("DesignPanel")
        self.setWindowTitle("System design")
        self.banner = Banner()
        self.triangulation = TriangulationView(self.banner)
        self.microscope = MicroscopeView(self.banner)
        self.cameras = CameraSelectionView(self.banner)
        self.tabs = QTabWidget()
        for w, name, tip in ((self.triangulation, "Triangulation (eqs 8-16)",
                              "Layout, working distances, depth and field of view (Alt+1)"),
                             (self.microscope, "Microscope (eqs 27, 32-34)",
                              "De-magnification, resolution, magnification (Alt+2)"),
                             (self.cameras, "Camera selection (eqs 28-31)",
                              "Hardware error of candidate cameras (Alt+3)")):
            self.tabs.addTab(w, name)
            self.tabs.setTabToolTip(self.tabs.count() - 1, tip)
        for i in range(3):
            sc = QShortcut(QKeySequence(f"Alt+{i + 1}"), self)
            sc.activated.connect(lambda i=i: self.tabs.setCurrentIndex(i))
        lay = QVBoxLayout(self)
        lay.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        lay.setSpacing(SPACING)
        lay.addWidget(self.tabs, 1)
        lay.addWidget(self.banner)
        install_shortcuts(self)
