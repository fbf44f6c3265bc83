"""pyqtgraph configured for slgui: images are row-major ``(H, W)`` arrays (the project's
convention), antialiased plots. Import ``pg`` from here, never configure it elsewhere."""
from __future__ import annotations

import pyqtgraph as pg

pg.setConfigOptions(imageAxisOrder="row-major", antialias=True)

__all__ = ["pg", "plot_widget"]


def plot_widget(x_label: str, x_unit: str, y_label: str, y_unit: str, parent=None) -> pg.PlotWidget:
    """A white plot with labelled axes and units and a grid (reports look the same)."""
    w = pg.PlotWidget(parent=parent, background="w")
    pi = w.getPlotItem()
    for ax in ("left", "bottom"):
        pi.getAxis(ax).setPen(pg.mkPen("#2f3e4e"))
        pi.getAxis(ax).setTextPen(pg.mkPen("#2f3e4e"))
        pi.getAxis(ax).enableAutoSIPrefix(False)     # "mm" must never become "kmm"
    pi.setLabel("bottom", x_label, units=x_unit)
    pi.setLabel("left", y_label, units=y_unit)
    pi.showGrid(x=True, y=True, alpha=0.25)
    return w
