"""Live camera preview: the latest frame (never queued, never blocking), histogram/levels,
saturated pixels in colour, ROI statistics, zoom/pan, crosshair, measured frame rate,
exposure, snap."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QCheckBox, QHBoxLayout, QLabel, QPushButton, QSizePolicy,
                               QVBoxLayout, QWidget)

from .fields import MARGIN, SPACING, dspin, value_label
from .icons import icon
from .image_canvas import ImageCanvas
from .image_stats import saturation_level

__all__ = ["PreviewPanel"]


class PreviewPanel(QWidget):
    def __init__(self, bridge, parent=None):
        super().__init__(parent)
        self.bridge = bridge
        self.frames_shown = 0
        self._silent = False
        self._frame = None
        lay = QVBoxLayout(self)
        lay.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        lay.setSpacing(SPACING)

        bar = QHBoxLayout()
        bar.setSpacing(SPACING)
        self.live_btn = QPushButton(icon("preview"), "Live")
        self.live_btn.setCheckable(True)
        self.live_btn.setToolTip("Start/stop the live camera preview (F6)")
        self.live_btn.toggled.connect(self._toggle_live)
        self.snap_btn = QPushButton(icon("snap"), "Snap")
        self.snap_btn.setToolTip("Take one frame now (F7)")
        self.snap_btn.clicked.connect(self.snap)
        bar.addWidget(self.live_btn)
        bar.addWidget(self.snap_btn)
        bar.addSpacing(6)
        bar.addWidget(QLabel("Exposure"))
        self.exposure = dspin(4800.0, 10.0, 2_000_000.0, " us", 0, 100.0,
                              "Camera exposure time (applied to the preview and snaps; "
                              "scans use the scan panel's exposure)")
        self.exposure.setMinimumWidth(100)
        self.exposure.valueChanged.connect(self._exposure_changed)
        bar.addWidget(self.exposure)
        bar.addSpacing(6)
        self.sat_check = QCheckBox("Saturation")
        self.sat_check.setToolTip("Colour pixels at the sensor's full scale (magenta)")
        self.sat_check.setChecked(True)
        self.sat_check.toggled.connect(self._update_overlay)
        self.roi_check = QCheckBox("ROI")
        self.roi_check.setToolTip("Show the statistics rectangle (mean, std, min, max)")
        self.roi_check.setChecked(True)
        self.cross_check = QCheckBox("Crosshair")
        self.cross_check.setToolTip("Crosshair and pixel readout under the cursor")
        self.cross_check.setChecked(True)
        self.auto_check = QCheckBox("Auto levels")
        self.auto_check.setToolTip("Re-fit display levels to every frame (otherwise drag the "
                                   "histogram's level bars)")
        self.fps_label = value_label("0.0 fps", "Camera frames per second arriving at the "
                                                "preview (measured over the last second)")
        self.info_label = value_label("", "Last frame: id, size, bit depth, exposure")
        bar.addWidget(self.fps_label)
        lay.addLayout(bar)

        self.canvas = ImageCanvas(self)
        for k, c in enumerate((self.sat_check, self.roi_check, self.cross_check, self.auto_check)):
            self.canvas.bottom_bar.insertWidget(k, c)
        self.canvas.bottom_bar.insertSpacing(4, 10)
        self.info_label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.info_label.setMinimumWidth(40)
        self.info_label.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        bar.insertWidget(bar.count() - 1, self.info_label, 1)
        lay.addWidget(self.canvas, 1)
        self.roi_check.toggled.connect(self.canvas.set_roi_visible)
        self.cross_check.toggled.connect(self.canvas.set_crosshair)
        self.auto_check.toggled.connect(lambda on: setattr(self.canvas, "auto_levels", on))
        self.canvas.set_roi_visible(True)

        bridge.previewFrame.connect(self.on_frame)
        bridge.fpsChanged.connect(self._show_fps)
        bridge.connectedChanged.connect(self._on_connected)
        bridge.busyChanged.connect(self._update_enabled)
        bridge.error.connect(self._on_error)
        self._update_enabled()

    def _show_fps(self, fps: float) -> None:
        self.fps_label.setText(f"{fps:.1f} fps")

    # -- actions ---------------------------------------------------------------------------
    def _set_live_silently(self, on: bool) -> None:
        """Show the live state without sending a command (the engine already stopped)."""
        self._silent = True
        try:
            self.live_btn.setChecked(on)
        finally:
            self._silent = False

    def _toggle_live(self, on: bool) -> None:
        if self._silent:
            return
        ok = self.bridge.start_preview() if on else self.bridge.stop_preview()
        if not ok:
            self._set_live_silently(not on)

    def set_live(self, on: bool) -> None:
        self.live_btn.setChecked(on)

    def snap(self) -> bool:
        return self.bridge.snap()

    def _exposure_changed(self, v: float) -> None:
        if self.bridge.is_connected and not self.bridge.is_busy:
            self.bridge.set_exposure(v)

    # -- frames -------------------------------------------------------------------------------
    def on_frame(self, frame) -> None:
        """A new latest frame from the bridge's timer (skipped while hidden)."""
        self._frame = frame
        if not self.isVisible():
            return
        self._update_overlay(redraw=False)
        self.canvas.set_image(frame.image)
        self.frames_shown += 1
        h, w = frame.image.shape[:2]
        self.info_label.setText(f"#{frame.frame_id}  {w}×{h}  {frame.bit_depth}-bit  "
                                f"{frame.exposure_us:g} us")

    def showEvent(self, ev) -> None:
        super().showEvent(ev)
        if self._frame is not None and self.canvas.image is not self._frame.image:
            self.on_frame(self._frame)

    def _update_overlay(self, *_a, redraw: bool = True) -> None:
        f = self._frame
        if self.sat_check.isChecked() and f is not None:
            self.canvas.set_saturation_level(saturation_level(f.bit_depth), redraw)
        else:
            self.canvas.set_saturation_level(None, redraw)

    # -- state --------------------------------------------------------------------------------
    def _on_connected(self, on: bool) -> None:
        if on:
            prof = self.bridge.profile
            e = (prof.sync or {}).get("exposure_us") if prof is not None else None
            if e:
                self.exposure.blockSignals(True)
                self.exposure.setValue(float(e))
                self.exposure.blockSignals(False)
        else:
            self._set_live_silently(False)
        self._update_enabled()

    def _on_error(self, source: str, message: str) -> None:
        if source == "preview":          # the engine stopped the preview (camera trouble)
            self._set_live_silently(False)
            self.info_label.setText(message)

    def _update_enabled(self, *_a) -> None:
        ok = self.bridge.is_connected and not self.bridge.is_busy
        for w in (self.live_btn, self.snap_btn, self.exposure):
            w.setEnabled(ok)
