"""Projector control: white, black, grey level, any frame of a pattern set, a one-pixel line;
for HDMI projectors the frameless full-screen output window on a chosen screen."""
from __future__ import annotations

import logging

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtGui import QPixmap
from PySide6.QtWidgets import (QGroupBox, QHBoxLayout, QLabel, QPushButton, QVBoxLayout,
                               QWidget)

from ..core.patterns import PRESETS, FrameSpec, make_preset, render_frame, render_linear
from .fields import MARGIN, SPACING, combo, form, ispin
from .icons import icon

__all__ = ["ProjectorPanel", "line_image", "uniform_image"]

log = logging.getLogger("slgui.ui.projector")


def uniform_image(width: int, height: int, level: int, bit_depth: int = 8) -> np.ndarray:
    mx = (1 << bit_depth) - 1
    if not 0 <= level <= mx:
        raise ValueError(f"grey level {level} outside 0..{mx}")
    return np.full((height, width), level, np.uint8 if mx <= 255 else np.uint16)


def line_image(width: int, height: int, vertical: bool, position: int, bit_depth: int = 8) -> np.ndarray:
    """A one-pixel bright line (column ``position`` if vertical, else row) on black."""
    limit = width if vertical else height
    if not 0 <= position < limit:
        raise ValueError(f"line position {position} outside 0..{limit - 1} px")
    f = FrameSpec(name="line", kind="line", angle_deg=0.0 if vertical else 90.0,
                  position=float(position), level=1.0)
    mx = (1 << bit_depth) - 1
    return np.rint(render_linear(f, width, height) * mx).astype(np.uint8 if mx <= 255 else np.uint16)


class ProjectorPanel(QWidget):
    def __init__(self, bridge, parent=None):
        super().__init__(parent)
        self.bridge = bridge
        self.window = None                 # ProjectorWindow for HDMI projectors
        self._window_screen = None
        self._sets: dict = {}
        self.last_image: np.ndarray | None = None
        lay = QVBoxLayout(self)
        lay.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        lay.setSpacing(SPACING)

        box = QGroupBox("Uniform")
        ul = QHBoxLayout(box)
        self.white_btn = QPushButton(icon("white"), "White")
        self.white_btn.setToolTip("Project full white")
        self.white_btn.clicked.connect(lambda: self.show_level(self._max_level()))
        self.black_btn = QPushButton(icon("black"), "Black")
        self.black_btn.setToolTip("Blank the projector (black)")
        self.black_btn.clicked.connect(self.blank)
        self.level = ispin(128, 0, 255, "", "Grey command level (0 = black, 255 = white for 8-bit)")
        self.level_btn = QPushButton("Grey")
        self.level_btn.setToolTip("Project the grey level on the left")
        self.level_btn.clicked.connect(lambda: self.show_level(self.level.value()))
        for w in (self.white_btn, self.black_btn):
            ul.addWidget(w)
        ul.addStretch(1)
        ul.addWidget(self.level)
        ul.addWidget(self.level_btn)
        lay.addWidget(box)

        pbox = QGroupBox("Pattern")
        pf = form(pbox)
        self.preset = combo(list(PRESETS), "multifreq", tip="Pattern-set preset (built for the "
                                                            "projector's resolution)")
        self.preset.currentIndexChanged.connect(self._fill_frames)
        self.frame = combo([], tip="Frame of the set to project")
        self.pattern_btn = QPushButton(icon("pattern"), "Show")
        self.pattern_btn.setToolTip("Project the selected frame")
        self.pattern_btn.clicked.connect(self.show_selected_pattern)
        pf.addRow("Set", self.preset)
        r = QHBoxLayout()
        r.addWidget(self.frame, 1)
        r.addWidget(self.pattern_btn)
        pf.addRow("Frame", r)
        lay.addWidget(pbox)

        lbox = QGroupBox("One-pixel line")
        lf = form(lbox)
        self.line_dir = combo([("vertical (column)", True), ("horizontal (row)", False)],
                              tip="Orientation of the line (thesis 5.3.3 vibration test)")
        self.line_pos = ispin(0, 0, 100000, " px", "Line position in projector pixels")
        self.line_btn = QPushButton(icon("line"), "Show")
        self.line_btn.setToolTip("Project a one-pixel line")
        self.line_btn.clicked.connect(self.show_line)
        lf.addRow("Direction", self.line_dir)
        r2 = QHBoxLayout()
        r2.addWidget(self.line_pos, 1)
        r2.addWidget(self.line_btn)
        lf.addRow("Position", r2)
        lay.addWidget(lbox)

        obox = QGroupBox("Output window (HDMI projectors)")
        of = form(obox)
        self.screen_combo = combo([], tip="Screen the projector is connected to")
        self.window_btn = QPushButton(icon("fullscreen"), "Show on screen")
        self.window_btn.setCheckable(True)
        self.window_btn.setToolTip("Frameless full-screen output window on the chosen screen")
        self.window_btn.toggled.connect(self._toggle_window)
        r3 = QHBoxLayout()
        r3.addWidget(self.screen_combo, 1)
        r3.addWidget(self.window_btn)
        of.addRow("Screen", r3)
        self.geom_label = QLabel("")
        self.geom_label.setObjectName("hint")
        self.geom_label.setWordWrap(True)
        of.addRow(self.geom_label)
        self.output_box = obox
        lay.addWidget(obox)

        tbox = QGroupBox("Last projected")
        tl = QVBoxLayout(tbox)
        self.thumb = QLabel("—")
        self.thumb.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.thumb.setMinimumHeight(90)
        self.thumb.setToolTip("The command image last sent to the projector")
        tl.addWidget(self.thumb)
        self.error_label = QLabel()
        self.error_label.setObjectName("error")
        self.error_label.setWordWrap(True)
        self.error_label.hide()
        tl.addWidget(self.error_label)
        lay.addWidget(tbox)
        lay.addStretch(1)

        bridge.connectedChanged.connect(self._on_connected)
        bridge.busyChanged.connect(self._update_enabled)
        bridge.error.connect(self._on_error)
        self._fill_screens()
        self._update_enabled()

    # -- geometry of the connected projector ---------------------------------------------------
    def _projector(self):
        devs = self.bridge.devices
        return None if devs is None else devs.projector

    def _res(self) -> tuple[int, int]:
        pj = self._projector()
        if pj is None:
            raise ValueError("no projector connected")
        return pj.resolution

    def _depth(self) -> int:
        pj = self._projector()
        return 8 if pj is None else int(pj.bit_depth)

    def _max_level(self) -> int:
        return (1 << self._depth()) - 1

    def pattern_set(self, preset: str | None = None):
        """The preset built for the connected projector (cached)."""
        preset = preset or self.preset.currentData()
        w, h = self._res()
        key = (preset, w, h)
        if key not in self._sets:
            self._sets[key] = make_preset(preset, w, h)
        return self._sets[key]

    def _fill_frames(self, *_a) -> None:
        self.frame.clear()
        if self._projector() is None:
            return
        try:
            for n in self.pattern_set().names:
                self.frame.addItem(n, n)
        except ValueError as e:
            self._show_error(str(e))

    def _fill_screens(self) -> None:
        from .projector_window import screens

        self.screen_combo.clear()
        for s in screens():
            self.screen_combo.addItem(f"{s['index']}: {s['name']} {s['device_width']}×{s['device_height']}",
                                      s["index"])

    # -- commands ------------------------------------------------------------------------------
    def _send(self, img: np.ndarray, start) -> bool:
        self._show_error("")
        ok = start()
        if ok:
            self.last_image = img
            self._set_thumb(img)
        return ok

    def show_level(self, level: int) -> bool:
        try:
            w, h = self._res()
            img = uniform_image(w, h, int(level), self._depth())
        except ValueError as e:
            self._show_error(str(e))
            return False
        return self._send(img, lambda: self.bridge.show_image(img))

    def blank(self) -> bool:
        try:
            w, h = self._res()
        except ValueError as e:
            self._show_error(str(e))
            return False
        img = np.zeros((h, w), np.uint8)
        return self._send(img, self.bridge.blank)

    def show_selected_pattern(self) -> bool:
        name = self.frame.currentData()
        if not name:
            self._show_error("choose a frame of the pattern set")
            return False
        try:
            ps = self.pattern_set()
        except ValueError as e:
            self._show_error(str(e))
            return False
        return self.show_pattern(ps, name)

    def show_pattern(self, ps, name: str) -> bool:
        try:
            img = render_frame(ps, name)
        except (ValueError, KeyError) as e:
            self._show_error(f"pattern frame {name!r}: {e}")
            return False
        return self._send(img, lambda: self.bridge.show_pattern(ps, name))

    def show_line(self) -> bool:
        try:
            w, h = self._res()
            img = line_image(w, h, bool(self.line_dir.currentData()), self.line_pos.value(),
                             self._depth())
        except ValueError as e:
            self._show_error(str(e))
            return False
        return self._send(img, lambda: self.bridge.show_image(img))

    # -- output window -----------------------------------------------------------------------------
    def _is_hdmi(self) -> bool:
        from ..devices.presenter import PresenterProjector

        return isinstance(self._projector(), PresenterProjector)

    def _toggle_window(self, on: bool) -> None:
        if on:
            self.open_output_window()
        elif self.window is not None:
            self.window.hide()

    def open_output_window(self) -> bool:
        """Attach (if needed) and show the full-screen window on the chosen screen."""
        from .projector_window import ProjectorWindow

        pj = self._projector()
        if not self._is_hdmi():
            self._show_error("the output window is for HDMI projectors; this projector is "
                             "driven by its own driver")
            return False
        screen = self.screen_combo.currentData()
        try:
            if self.window is not None and self._window_screen != screen:
                self.close_output_window()
            if self.window is None:
                self.window = ProjectorWindow(screen=screen)
                self.window.attach(pj)
                self._window_screen = screen
            self.window.show_on_screen()
            dw, dh = self.window.device_size()
            match = self.window.geometry_matches(pj.resolution)
            self.geom_label.setText(f"screen {dw}×{dh} px, projector {pj.resolution[0]}×"
                                    f"{pj.resolution[1]} px" + ("" if match else
                                                               " — size mismatch: patterns are "
                                                               "drawn 1:1 from the top-left corner"))
        except ValueError as e:
            self._show_error(str(e))
            return False
        self.window_btn.blockSignals(True)
        self.window_btn.setChecked(True)
        self.window_btn.blockSignals(False)
        return True

    def close_output_window(self) -> None:
        if self.window is not None:
            pj = self._projector()
            if pj is not None and self._is_hdmi():
                pj.attach_presenter(None)
            self.window.close()
            self.window.deleteLater()
            self.window = None
        self.window_btn.blockSignals(True)
        self.window_btn.setChecked(False)
        self.window_btn.blockSignals(False)

    # -- state --------------------------------------------------------------------------------------
    def _on_connected(self, on: bool) -> None:
        if on:
            self._sets.clear()
            w, h = self._res()
            self.line_pos.setRange(0, max(w, h) - 1)
            self.line_pos.setValue(w // 2)
            self.level.setRange(0, self._max_level())
            self._fill_frames()
            if self._is_hdmi():
                pj = self._projector()
                i = self.screen_combo.findData(pj.screen if isinstance(pj.screen, int) else
                                               int(pj.screen) if str(pj.screen).isdigit() else -1)
                if i >= 0:
                    self.screen_combo.setCurrentIndex(i)
                self.open_output_window()
        else:
            self.close_output_window()
            self.frame.clear()
        self._update_enabled()

    def _on_error(self, source: str, message: str) -> None:
        if source == "projector":
            self._show_error(message)

    def _show_error(self, text: str) -> None:
        self.error_label.setText(text)
        self.error_label.setVisible(bool(text))

    def _set_thumb(self, img: np.ndarray) -> None:
        from .projector_window import to_qimage

        q = to_qimage(img)
        self.thumb.setPixmap(QPixmap.fromImage(q).scaled(
            220, 160, Qt.AspectRatioMode.KeepAspectRatio, Qt.TransformationMode.SmoothTransformation))

    def _update_enabled(self, *_a) -> None:
        ok = self.bridge.is_connected and not self.bridge.is_busy
        for w in (self.white_btn, self.black_btn, self.level, self.level_btn, self.preset,
                  self.frame, self.pattern_btn, self.line_dir, self.line_pos, self.line_btn):
            w.setEnabled(ok)
        hdmi = self.bridge.is_connected and self._is_hdmi()
        self.output_box.setEnabled(hdmi)
        self.output_box.setToolTip("" if hdmi else "Only HDMI (second display) projectors use "
                                                   "an output window")
