"""Board poses: live detection, capture under the pattern set, coverage, guidance.

*Capture pose* (Ctrl+Return) runs a one-pose :class:`CalibrationCapture` through the
engine (the run's own "place the board" pause is answered at once: the click is the user's
confirmation) and adds it to the session: board corners in the white frame, projector
coordinates from the decoded phase maps. On a digital-twin rig the twin first moves its
board to the next pose (:class:`~.twin_board.TwinBoard`). The live view shows the camera
with the board corners found in every preview frame.
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QCheckBox, QComboBox, QGridLayout, QGroupBox, QHBoxLayout,
                               QLabel, QVBoxLayout, QWidget)

from ...core.calibration import BoardSpec, detect_board
from ...engine.sequences import CalibrationCapture
from ..diagnostics.common import SPACING, Jobs, button, dspin, form, install_shortcuts, ispin
from .coverage_view import CoverageView
from .guidance import MIN_POSES, advice
from .page_base import WizardPage, image_view, show_image
from .pages import Page
from .pose_table import PoseTable
from .twin_board import TwinBoard, twin_kind

__all__ = ["PosesPage"]


class PosesPage(WizardPage):
    def __init__(self, wiz):
        super().__init__(wiz, "Board poses",
                         "Place the board, capture it under the patterns, repeat: tilt it in "
                         "different directions and reach every corner of both images.")
        self.twin_board: TwinBoard | None = None
        self.live_jobs = Jobs(self, "slgui-live-detect")
        self._live_busy = False
        self._capturing = False
        self.last_error: str | None = None

        board = QGroupBox("Board")
        f = form(board)
        self.kind = QComboBox()
        self.kind.addItems(["checker", "circles"])
        self.kind.setToolTip("Chessboard (inner corners) or asymmetric circle grid")
        self.cols = ispin(9, 2, 99, 1, "", "Inner corners (circles) per row")
        self.rows = ispin(6, 2, 99, 1, "", "Inner corners (circles) per column")
        self.pitch = dspin(8.0, 0.01, 1000.0, 0.5, "mm", 3, "Square size / circle pitch")
        for lab, w in (("Type", self.kind), ("Columns", self.cols), ("Rows", self.rows),
                       ("Square / pitch", self.pitch)):
            f.addRow(lab, w)
        self.new_button = button("New session", "Start over with this board (drops the poses)",
                                 "Ctrl+N", self.new_session)
        f.addRow(self.new_button)

        self.capture_button = button("Capture pose", "Capture the board under the calibration "
                                     "patterns", "Ctrl+Return", self.capture)
        self.capture_button.setMinimumHeight(34)
        self.remove_button = button("Remove pose", "Delete the selected pose", "Ctrl+Delete",
                                    self.remove_selected)
        self.live = QCheckBox("Live detection")
        self.live.setToolTip("Camera preview under white light with the board corners found "
                             "in every frame")
        self.live.toggled.connect(self._live_toggled)
        self.count = QLabel()
        self.count.setTextFormat(Qt.TextFormat.RichText)
        self.guide = QLabel()
        self.guide.setWordWrap(True)
        self.guide.setTextFormat(Qt.TextFormat.RichText)
        self.guide.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        left = QVBoxLayout()
        left.setSpacing(SPACING)
        left.addWidget(board)
        left.addWidget(self.capture_button)
        row = QHBoxLayout()
        row.addWidget(self.live)
        row.addStretch(1)
        row.addWidget(self.remove_button)
        left.addLayout(row)
        left.addWidget(self.count)
        left.addWidget(self.guide, 1)
        lw = QWidget()
        lw.setLayout(left)
        lw.setMaximumWidth(330)

        self.view, self.vb, self.img = image_view("Camera: live preview or the last capture, "
                                                  "with the board corners found")
        self.corners = pg.ScatterPlotItem(size=7, pen=pg.mkPen("#00e08a", width=1.5),
                                          brush=pg.mkBrush(0, 0, 0, 0), symbol="o")
        self.vb.addItem(self.corners)
        self.view_label = pg.TextItem("", color="#ffcc00", anchor=(0, 0))
        self.vb.addItem(self.view_label)
        self.coverage = CoverageView()
        self.table = PoseTable()
        self.table.enabledChanged.connect(self._toggle_pose)
        grid = QGridLayout()
        grid.setSpacing(SPACING)
        grid.addWidget(self.view, 0, 0)
        grid.addWidget(self.coverage.camera.widget, 0, 1)
        grid.addWidget(self.table, 1, 0)
        grid.addWidget(self.coverage.projector.widget, 1, 1)
        grid.setColumnStretch(0, 1)
        grid.setColumnStretch(1, 1)
        g = QHBoxLayout()
        g.setSpacing(SPACING)
        g.addWidget(lw)
        g.addLayout(grid, 1)
        self.body.addLayout(g, 1)
        self.bridge.awaitingUser.connect(self._awaiting)
        self.bridge.previewFrame.connect(self._preview)
        install_shortcuts(self)

    # -- lifecycle ----------------------------------------------------------------------------
    def initializePage(self) -> None:   # noqa: N802
        s = self.state
        b = s.board
        for w, v in ((self.cols, b.cols), (self.rows, b.rows), (self.pitch, b.pitch)):
            w.setValue(v)
        self.kind.setCurrentText(b.kind)
        try:
            desired = s.pattern_set()
            if s.session is None or (not s.session.poses and s.session.pattern_set != desired):
                s.new_session()
            elif s.session.pattern_set.lut != desired.lut:
                self.banner.warn("the intensity LUT changed after these poses were captured; "
                                 "New session uses it for the patterns")
        except ValueError as e:
            self.banner.error(str(e))
        kind = twin_kind(self.bridge)
        if kind is not None and (self.twin_board is None or self.twin_board.board != s.board):
            self.twin_board = TwinBoard(self.bridge.bench, s.board)
        self.refresh()

    def activate(self) -> None:
        if self.live.isChecked():
            self._live_on()

    def deactivate(self) -> None:
        if self.live.isChecked():
            self._live_off()

    def leave(self) -> None:
        super().leave()
        self.deactivate()

    def _board_from_fields(self) -> BoardSpec:
        return BoardSpec(self.kind.currentText(), self.cols.value(), self.rows.value(),
                         self.pitch.value())

    def new_session(self, confirm: bool = True) -> bool:
        try:
            board = self._board_from_fields()
        except ValueError as e:
            self.banner.error(str(e))
            return False
        s = self.state
        if confirm and s.session is not None and s.session.poses:
            if not self.wiz.ask("New calibration session",
                                f"Drop the {len(s.session.poses)} captured poses and start "
                                f"over with {board}?"):
                return False
        try:
            s.new_session(board)
        except ValueError as e:
            self.banner.error(str(e))
            return False
        if twin_kind(self.bridge) is not None:
            try:
                self.twin_board = TwinBoard(self.bridge.bench, board)
            except ValueError as e:
                self.banner.error(str(e))
        self.corners.setData([], [])
        self.banner.ok(f"new session with the {board} board")
        self.refresh()
        return True

    # -- capture ------------------------------------------------------------------------------
    def capture(self) -> bool:
        s = self.state
        if s.session is None:
            self.banner.error("no session: connect a rig and set the board")
            return False
        try:
            if self._board_from_fields() != s.board:
                if not self.new_session():
                    return False
        except ValueError as e:
            self.banner.error(str(e))
            return False
        self.last_error = None
        if self.twin_board is not None:
            self.banner.note("digital twin: moving the board to its next pose ...")
            self.submit(self.twin_board.place, done=lambda _k: self._start_capture())
        else:
            self._start_capture()
        return True

    def _start_capture(self) -> None:
        ps = self.state.session.pattern_set
        n = len(self.state.session.poses) + 1
        seq = CalibrationCapture(patterns=ps, poses=1, label=f"board pose {n}",
                                 prompt=f"Calibration wizard: capturing board pose {n}")
        self._capturing = True
        if not self.run.start(seq, self._captured):
            self._capturing = False
            return
        self.banner.note(f"capturing pose {n}: {len(ps.frames)} patterns ...")

    def _awaiting(self, _msg: str) -> None:
        # the capture's "place the board" pause: the user already did, by clicking Capture
        if self._capturing and self.run.running:
            self.bridge.resume()

    def _captured(self, res) -> None:
        self._capturing = False
        if self.live.isChecked() and self.isVisible():
            self._show_white()
        if not res.ok:
            return
        frames = res.data.poses[0]
        s = self.state
        name = f"pose_{len(s.session.poses) + 1 + self._removed:02d}"
        self.submit(s.session.add_pose, frames, name, done=self._added, failed=self._not_added)
        self._last_white = frames.get("white")

    _removed = 0
    _last_white = None

    def _added(self, rec) -> None:
        if self._last_white is not None and not self.live.isChecked():
            show_image(self.img, self._last_white)
        self.corners.setData(rec.camera_points[:, 0], rec.camera_points[:, 1])
        self.view_label.setText(f"{rec.name}: {rec.n_camera} corners")
        self.state.result = None
        msg = f"{rec.name}: {rec.n_camera} corners, {rec.n_projector} with projector coordinates"
        (self.banner.warn if rec.warnings else self.banner.ok)(
            msg + ("; " + "; ".join(rec.warnings) if rec.warnings else ""))
        self.refresh()

    def _not_added(self, msg: str) -> None:
        self.last_error = msg
        self.banner.warn(f"{msg} — move the board (fully in view, not too steep) and capture "
                         "again")

    # -- editing -----------------------------------------------------------------------------
    def _toggle_pose(self, name: str, on: bool) -> None:
        self.state.session.set_enabled(name, on)
        self.state.result = None
        self.refresh()

    def remove_selected(self) -> None:
        name = self.table.selected_name()
        if name is None:
            self.banner.note("select a pose in the table first")
            return
        self.state.session.remove(name)
        self._removed += 1
        self.state.result = None
        self.banner.note(f"{name} removed")
        self.refresh()

    def refresh(self) -> None:
        s = self.state.session
        if s is None:
            return
        self.table.update_from(s)
        self.coverage.update_from(s)
        n = sum(1 for p in s.active if p.n_camera >= 6)
        self.count.setText(f"<b>{n}</b> usable pose{'s' if n != 1 else ''} of "
                           f"{len(s.poses)} captured (min {MIN_POSES})")
        tips = advice(s)
        self.guide.setText("<b>Next pose</b><ul style='margin-left:-20px'>" +
                           "".join(f"<li>{t}</li>" for t in tips) + "</ul>")
        self.completeChanged.emit()

    def sync(self) -> None:
        idle = not self.busy and self.bridge.is_connected
        self.capture_button.setEnabled(idle)
        self.new_button.setEnabled(idle)
        self.remove_button.setEnabled(idle)

    def ready(self) -> bool:
        s = self.state.session
        return s is not None and sum(1 for p in s.active if p.n_camera >= 6) >= MIN_POSES

    def validatePage(self) -> bool:   # noqa: N802
        self.deactivate()
        return True

    def nextId(self) -> int:   # noqa: N802
        return Page.SOLVE

    # -- live detection -------------------------------------------------------------------------
    def _show_white(self) -> None:
        devs = self.bridge.devices
        if devs is None:
            return
        w, h = devs.projector.resolution
        mx = (1 << int(devs.projector.bit_depth)) - 1
        self.bridge.show_image(np.full((h, w), mx, np.uint8 if mx <= 255 else np.uint16))

    def _live_on(self) -> None:
        if self.bridge.is_connected and not self.bridge.is_busy:
            self._show_white()
            self.bridge.start_preview()

    def _live_off(self) -> None:
        if self.bridge.is_connected:
            self.bridge.stop_preview()
            if not self.bridge.is_busy:
                self.bridge.blank()

    def _live_toggled(self, on: bool) -> None:
        if not self.isVisible():
            return
        (self._live_on if on else self._live_off)()

    def _preview(self, frame) -> None:
        if not (self.live.isChecked() and self.isVisible()) or self._capturing:
            return
        show_image(self.img, frame.image)
        if self._live_busy or self.state.session is None:
            return
        self._live_busy = True
        board = self.state.session.board
        self.live_jobs.submit(detect_board, frame.image, board, done=self._live_found,
                              failed=self._live_missing)

    def _live_found(self, det) -> None:
        self._live_busy = False
        self.corners.setData(det.points[:, 0], det.points[:, 1])
        self.view_label.setText(f"live: {det.n} corners")

    def _live_missing(self, _msg: str) -> None:
        self._live_busy = False
        self.corners.setData([], [])
        self.view_label.setText("live: board not found")
