"""Diagnostics panels of the desktop app (Qt): intensity LUT, vibration, system design.

Constructors used by the main window (and the screenshot script)::

    IntensityPanel(bridge, parent=None)    # thesis 3.2.1-3.2.2, Figs 22-28
    VibrationPanel(bridge, parent=None)    # thesis 5.3.3, Figs 76/83, eq. 35
    DesignPanel(parent=None)               # thesis eqs 8-16, 27-34, Tables 1-2

Each panel is a plain ``QWidget`` (dock it or show it on its own); the window title and
object name are set. Keyboard shortcuts are scoped to the panel and avoid the main
window's: F8 runs the panel's measurement, Ctrl+Alt+S / Ctrl+Alt+O save / open its files,
Alt+1..3 switch its tabs (Esc, the main window's, cancels any run).
``IntensityPanel.lutApplied`` carries the :class:`~slgui.core.patterns.IntensityLUT` the user applied.
"""
from .design_panel import DesignPanel
from .intensity_panel import IntensityPanel
from .vibration_panel import VibrationPanel

__all__ = ["IntensityPanel", "VibrationPanel", "DesignPanel"]
