"""Decoded maps of the current measurement: absolute projector coordinates, the wrapped
phase of the finest fringe set, modulation, texture, depth, validity and every decode mask."""
from __future__ import annotations

import numpy as np
from PySide6.QtWidgets import QHBoxLayout, QLabel, QVBoxLayout, QWidget

from .fields import MARGIN, SPACING, combo
from .image_canvas import ImageCanvas

__all__ = ["MapsView", "scan_maps", "wrapped_phase"]


def wrapped_phase(coord: np.ndarray, period: float) -> np.ndarray:
    """Phase of the finest fringe set, wrapped to [-pi, pi), from an absolute coordinate."""
    return (np.mod(2 * np.pi * coord / period + np.pi, 2 * np.pi) - np.pi).astype(np.float32)


def scan_maps(scan) -> dict:
    """``{key: (label, array or zero-argument callable, units, colormap)}`` of a ScanResult
    (derived maps are computed when first shown)."""
    corr = scan.corr
    out = {}
    for ch, c in corr.coords.items():
        out[f"coord:{ch}"] = (f"{ch} — projector coordinate", c, "px", "viridis")
        if corr.period:
            out[f"phase:{ch}"] = (f"{ch} — wrapped phase, finest set",
                                  lambda c=c: wrapped_phase(c, corr.period), "rad", "twilight")
    out["modulation"] = ("modulation B", corr.modulation, "DN", "inferno")
    out["texture"] = ("texture (mean / white)", scan.texture, "DN", None)
    out["depth"] = ("depth z", lambda: scan.points[..., 2], "mm", "viridis")
    out["valid"] = ("valid points", scan.valid.astype(np.uint8), "", None)
    for name, m in (corr.masks or {}).items():
        out[f"mask:{name}"] = (f"mask — {name}", np.asarray(m).astype(np.uint8), "", None)
    return out


class MapsView(QWidget):
    def __init__(self, parent=None):
        super().__init__(parent)
        self._maps: dict = {}
        self._shown_key = None
        lay = QVBoxLayout(self)
        lay.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        lay.setSpacing(SPACING)
        bar = QHBoxLayout()
        bar.addWidget(QLabel("Map"))
        self.chooser = combo([], tip="Decoded map of the current scan")
        self.chooser.setMinimumWidth(260)
        self.chooser.currentIndexChanged.connect(self._show_current)
        bar.addWidget(self.chooser)
        bar.addStretch(1)
        self.summary = QLabel("No scan yet: run a scan (F5) or open a session (Ctrl+O)")
        self.summary.setObjectName("hint")
        bar.addWidget(self.summary)
        lay.addLayout(bar)
        self.canvas = ImageCanvas(self)
        lay.addWidget(self.canvas, 1)

    def set_measurement(self, m) -> None:
        key = self.chooser.currentData()
        self._maps = scan_maps(m.scan)
        self.chooser.blockSignals(True)
        self.chooser.clear()
        for k, (label, *_r) in self._maps.items():
            self.chooser.addItem(label, k)
        i = self.chooser.findData(key) if key else -1
        self.chooser.setCurrentIndex(i if i >= 0 else 0)
        self.chooser.blockSignals(False)
        self.summary.setText(f"{m.source} · {m.scan.count:,} valid of {m.scan.valid.size:,} pixels")
        self._shown_key = None
        if self.isVisible():
            self._show_current()

    def showEvent(self, ev) -> None:
        super().showEvent(ev)
        if self._maps and self._shown_key != self.chooser.currentData():
            self._show_current()

    def show_map(self, key: str) -> None:
        """Select map ``key`` and draw it now (even while the tab is hidden)."""
        i = self.chooser.findData(key)
        if i < 0:
            raise ValueError(f"no map {key!r} (have {', '.join(self._maps)})")
        self.chooser.blockSignals(True)
        self.chooser.setCurrentIndex(i)
        self.chooser.blockSignals(False)
        self._show_current()

    def _show_current(self, *_a) -> None:
        key = self.chooser.currentData()
        if key not in self._maps:
            return
        label, arr, units, cmap = self._maps[key]
        if callable(arr):
            arr = arr()
            self._maps[key] = (label, arr, units, cmap)
        self.canvas.units = units
        self.canvas.view.setColorMap(pg_cmap(cmap))
        self.canvas.set_image(np.asarray(arr, np.float32), fit_levels=True)
        self._shown_key = key


def pg_cmap(name: str | None):
    from .plotting import pg

    if name is None:
        return pg.ColorMap([0.0, 1.0], [(0, 0, 0), (255, 255, 255)])
    try:
        return pg.colormap.get(name)
    except (FileNotFoundError, KeyError, ValueError):
        return pg.colormap.get(name, source="matplotlib")
