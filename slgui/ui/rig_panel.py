"""Rig panel: choose a rig profile, connect/disconnect, per-device status and capabilities,
twin scene, stage and focus moves — and the errors of all of these, shown right here."""
from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (QFileDialog, QGroupBox, QHeaderView, QHBoxLayout, QLabel, QPushButton,
                               QSizePolicy, QTreeWidget, QTreeWidgetItem, QVBoxLayout, QWidget)

from ..devices.capabilities import AxisCaps, CameraCaps, ProjectorCaps, TriggerCaps
from ..engine.state import RunState
from ..io.profiles import load_profile
from ..io.resources import list_profiles
from . import theme
from .fields import MARGIN, SPACING, combo, dspin, form
from .icons import icon

__all__ = ["RigPanel", "CAPS_BY_ROLE", "ROLE_TITLES"]

CAPS_BY_ROLE = {"camera": CameraCaps, "projector": ProjectorCaps, "trigger": TriggerCaps,
                "stage": AxisCaps, "focus": AxisCaps}
ROLE_TITLES = {"camera": "Camera", "projector": "Projector", "trigger": "Trigger",
               "stage": "Z stage", "focus": "Focus drive"}
_ERROR_SOURCES = ("connect", "disconnect", "camera", "projector", "stage", "focus", "twin", "preview")


def profile_ident(profile) -> str:
    """How a RigProfile is remembered: its bundled name, else its file path."""
    from ..io.resources import resources_root

    if profile.path is None:
        return profile.name
    try:
        if profile.path.resolve().parent == (resources_root() / "profiles").resolve():
            return profile.path.stem
    except FileNotFoundError:
        pass
    return str(profile.path)


def _profile_description(ident: str) -> str:
    try:
        return load_profile(ident).description
    except (ValueError, FileNotFoundError) as e:
        return f"cannot load: {e}"


class RigPanel(QWidget):
    """``bridge``: :class:`slgui.ui.bridge.EngineBridge`."""

    profileConnected = Signal(str)        # the profile id (bundled name or .toml path)

    def __init__(self, bridge, parent=None, recent: list[str] | None = None):
        super().__init__(parent)
        self.bridge = bridge
        self._pending_id: str | None = None
        self._pending = None
        self.connected_id: str | None = None
        lay = QVBoxLayout(self)
        lay.setContentsMargins(MARGIN, MARGIN, MARGIN, MARGIN)
        lay.setSpacing(SPACING)

        # -- profile ------------------------------------------------------------------
        box = QGroupBox("Rig profile")
        bl = QVBoxLayout(box)
        self.profile_combo = combo([], tip="Rig profile: the macro or micro digital twin, "
                                           "or a saved profile of a real rig (.toml)")
        self.profile_combo.setSizeAdjustPolicy(self.profile_combo.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.profile_combo.setMinimumContentsLength(14)
        for name in list_profiles():
            self.profile_combo.addItem(name, name)
            self.profile_combo.setItemData(self.profile_combo.count() - 1,
                                           _profile_description(name), Qt.ItemDataRole.ToolTipRole)
        for p in recent or []:
            if p.endswith(".toml") and Path(p).is_file():
                self.add_profile(p, select=False)
        row = QHBoxLayout()
        row.addWidget(self.profile_combo, 1)
        self.browse_btn = QPushButton(icon("open"), "")
        self.browse_btn.setToolTip("Open a rig profile file (.toml)")
        self.browse_btn.clicked.connect(self._browse)
        row.addWidget(self.browse_btn)
        bl.addLayout(row)
        self.desc_label = QLabel("")
        self.desc_label.setObjectName("hint")
        self.desc_label.setWordWrap(True)
        bl.addWidget(self.desc_label)
        self.profile_combo.currentIndexChanged.connect(self._describe)
        self._describe()
        row2 = QHBoxLayout()
        self.connect_btn = QPushButton(icon("connect"), "Connect")
        self.connect_btn.setObjectName("primary")
        self.connect_btn.setToolTip("Open the devices of the selected rig profile")
        self.connect_btn.clicked.connect(self.connect_selected)
        self.disconnect_btn = QPushButton(icon("disconnect"), "Disconnect")
        self.disconnect_btn.setToolTip("Close every device of the rig")
        self.disconnect_btn.clicked.connect(self.disconnect)
        row2.addWidget(self.connect_btn)
        row2.addWidget(self.disconnect_btn)
        row2.addStretch(1)
        self.state_label = QLabel()
        self.state_label.setObjectName("heading")
        row2.addWidget(self.state_label)
        bl.addLayout(row2)
        lay.addWidget(box)

        # -- devices -------------------------------------------------------------------
        dbox = QGroupBox("Devices")
        dl = QVBoxLayout(dbox)
        self.tree = QTreeWidget()
        self.tree.setColumnCount(3)
        self.tree.setHeaderLabels(["Device", "Driver / model", "Status"])
        self.tree.setRootIsDecorated(True)
        self.tree.setAlternatingRowColors(True)
        self.tree.setUniformRowHeights(True)
        self.tree.setToolTip("Devices of the connected rig; expand a device to see which "
                             "capabilities its driver supports (unsupported ones are greyed out)")
        self.tree.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        hdr = self.tree.header()
        hdr.setStretchLastSection(False)
        hdr.setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        hdr.setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        hdr.setSectionResizeMode(2, QHeaderView.ResizeMode.ResizeToContents)
        dl.addWidget(self.tree)
        self.error_label = QLabel()
        self.error_label.setObjectName("error")
        self.error_label.setWordWrap(True)
        self.error_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.error_label.hide()
        dl.addWidget(self.error_label)
        lay.addWidget(dbox, 1)

        # -- twin scene and motion -------------------------------------------------------
        from ..sim.scenes import NAMES

        self.twin_box = QGroupBox("Digital twin")
        tf = form(self.twin_box)
        self.scene_combo = combo([(n.replace("-", " "), n) for n in NAMES], "plane",
                                 tip="Part or target the twin camera sees (ground truth)")
        self.scene_combo.activated.connect(self._scene_chosen)
        tf.addRow("Scene", self.scene_combo)
        lay.addWidget(self.twin_box)

        self.motion_box = QGroupBox("Motion")
        mf = form(self.motion_box)
        self.stage_spin = dspin(0.0, -10.0, 10.0, " mm", 4, 0.1, "Z stage target position")
        self.stage_btn = QPushButton("Move")
        self.stage_btn.setToolTip("Move the z stage to the target position")
        self.stage_btn.clicked.connect(lambda: self.bridge.move_stage(self.stage_spin.value()))
        r = QHBoxLayout()
        r.addWidget(self.stage_spin, 1)
        r.addWidget(self.stage_btn)
        mf.addRow("Stage z", r)
        self.focus_spin = dspin(0.0, -1.0, 1.0, " mm", 4, 0.01, "Focus drive target position")
        self.focus_btn = QPushButton("Move")
        self.focus_btn.setToolTip("Move the focus drive to the target position")
        self.focus_btn.clicked.connect(lambda: self.bridge.move_focus(self.focus_spin.value()))
        r2 = QHBoxLayout()
        r2.addWidget(self.focus_spin, 1)
        r2.addWidget(self.focus_btn)
        mf.addRow("Focus", r2)
        lay.addWidget(self.motion_box)

        bridge.connectedChanged.connect(self._on_connected)
        bridge.stateChanged.connect(self._on_state)
        bridge.busyChanged.connect(self._update_enabled)
        bridge.error.connect(self._on_error)
        self._on_state(bridge.state, None, "")
        self._fill_tree()
        self._update_enabled()

    # -- profiles ------------------------------------------------------------------------
    def _describe(self, *_a) -> None:
        ident = self.profile_combo.currentData()
        self.desc_label.setText(_profile_description(ident) if ident else "")

    def add_profile(self, path: str, select: bool = True) -> None:
        i = self.profile_combo.findData(path)
        if i < 0:
            self.profile_combo.addItem(icon("open"), Path(path).stem, path)
            i = self.profile_combo.count() - 1
            self.profile_combo.setItemData(i, path, Qt.ItemDataRole.ToolTipRole)
        if select:
            self.profile_combo.setCurrentIndex(i)

    def select_profile(self, ident: str) -> None:
        """Select a bundled profile by name or a profile file by path (added if new)."""
        i = self.profile_combo.findData(ident)
        if i >= 0:
            self.profile_combo.setCurrentIndex(i)
        elif str(ident).endswith(".toml"):
            self.add_profile(str(ident))

    def selected_profile(self) -> str:
        return str(self.profile_combo.currentData())

    def _browse(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open rig profile", str(Path.home()),
                                              "Rig profiles (*.toml)")
        if path:
            self.add_profile(path)

    # -- actions -----------------------------------------------------------------------------
    def connect_selected(self) -> bool:
        return self.connect_profile(self.selected_profile())

    def connect_profile(self, profile) -> bool:
        """Connect a profile id (bundled name / .toml path) or a RigProfile object; an
        already connected different rig is disconnected first."""
        from ..devices.registry import check_profile
        from ..io.profiles import RigProfile

        self._show_error("")
        if not isinstance(profile, RigProfile):
            try:                                  # a bad profile never costs the current rig
                profile_obj = load_profile(profile)
                check_profile(profile_obj)
            except (ValueError, FileNotFoundError) as e:
                self._show_error(f"connect: {e}")
                return False
        ident = profile_ident(profile) if isinstance(profile, RigProfile) else str(profile)
        self._pending = profile
        self._pending_id = ident
        if self.bridge.is_connected:
            if ident == self.connected_id and not isinstance(profile, RigProfile):
                return True
            return self.bridge.disconnect_rig(done=lambda _r: self._connect_pending())
        return self.bridge.connect_profile(profile)

    def _connect_pending(self) -> None:
        if self._pending is not None:
            self.bridge.connect_profile(self._pending)

    def disconnect(self) -> bool:
        self._pending_id = None
        self._pending = None
        return self.bridge.disconnect_rig()

    def _scene_chosen(self, _i: int) -> None:
        name = self.scene_combo.currentData()
        if self.bridge.set_twin_scene(name):
            self._show_error("")

    # -- bridge events ---------------------------------------------------------------------------
    def _on_connected(self, on: bool) -> None:
        if on:
            self.connected_id = self._pending_id or self.selected_profile()
            self._pending_id = None
            self._pending = None
            self._show_error("")
            prof = self.bridge.profile
            if prof is not None and prof.twin and prof.twin.get("scene"):
                i = self.scene_combo.findData(prof.twin["scene"])
                if i >= 0:
                    self.scene_combo.setCurrentIndex(i)
            self._set_motion_limits()
            self.profileConnected.emit(self.connected_id)
        else:
            self.connected_id = None
        self._fill_tree()
        self._update_enabled()

    def _on_state(self, state, reason, message) -> None:
        text = {RunState.DISCONNECTED: "Disconnected", RunState.CONNECTING: "Connecting…",
                RunState.IDLE: "Connected", RunState.FINISHED: "Connected",
                RunState.RUNNING: "Running", RunState.PAUSED: "Paused",
                RunState.CANCELING: "Canceling…", RunState.CLOSED: "Closed"}.get(state, str(state))
        kind = "ok" if state in (RunState.IDLE, RunState.FINISHED, RunState.RUNNING) else \
            "warn" if state in (RunState.CONNECTING, RunState.PAUSED, RunState.CANCELING) else "muted"
        self.state_label.setText(f"● {text}")
        self.state_label.setStyleSheet(f"color: {theme.status_color(kind)};")
        self._update_enabled()

    def _on_error(self, source: str, message: str) -> None:
        if source == "run":
            # a run failed (shown by the panel that ran it); mark the device it names
            low = message.lower()
            for role in CAPS_BY_ROLE:
                if f"{role} '" in low or f"{role} \"" in low:
                    self._mark_device(role, message)
            return
        if source not in _ERROR_SOURCES:
            return
        self._show_error(f"{source}: {message}")
        role = source if source in CAPS_BY_ROLE else "camera" if source == "preview" else None
        if role is not None:
            self._mark_device(role, message)

    def _mark_device(self, role: str, message: str) -> None:
        for i in range(self.tree.topLevelItemCount()):
            it = self.tree.topLevelItem(i)
            if it.data(0, Qt.ItemDataRole.UserRole) == role:
                it.setText(2, "error")
                it.setForeground(2, QBrush(QColor(theme.ERROR)))
                it.setToolTip(2, message)

    def _show_error(self, text: str) -> None:
        self.error_label.setText(text)
        self.error_label.setVisible(bool(text))

    # -- view ------------------------------------------------------------------------------
    def _fill_tree(self) -> None:
        self.tree.clear()
        devs = self.bridge.devices
        if devs is None:
            it = QTreeWidgetItem(["No rig connected", "", ""])
            it.setForeground(0, QBrush(QColor(theme.MUTED)))
            self.tree.addTopLevelItem(it)
            return
        for role in ("camera", "projector", "trigger", "stage", "focus"):
            d = getattr(devs, role, None)
            if d is None:
                it = QTreeWidgetItem([ROLE_TITLES[role], "not fitted", "—"])
                for c in range(3):
                    it.setForeground(c, QBrush(QColor("#9aa5b1")))
                it.setData(0, Qt.ItemDataRole.UserRole, role)
                self.tree.addTopLevelItem(it)
                continue
            info = d.info()
            model = info.model or info.driver
            if info.serial:
                model += f" · s/n {info.serial}"
            it = QTreeWidgetItem([ROLE_TITLES[role], model, "open" if d.is_open else "closed"])
            it.setIcon(0, icon({"camera": "camera", "projector": "projector", "trigger": "trigger"}
                               .get(role, "stage")))
            it.setForeground(2, QBrush(QColor(theme.OK if d.is_open else theme.MUTED)))
            it.setData(0, Qt.ItemDataRole.UserRole, role)
            it.setToolTip(1, f"{info.name}: driver {info.driver!r}" +
                          (f", firmware {info.firmware}" if info.firmware else ""))
            caps = d.capabilities()
            for flag in CAPS_BY_ROLE[role]:
                if flag.value == 0:
                    continue
                has = flag in caps
                c = QTreeWidgetItem([flag.name.replace("_", " ").lower(), "", "yes" if has else "no"])
                if not has:
                    c.setDisabled(True)
                    c.setToolTip(0, "not supported by this driver")
                it.addChild(c)
            self.tree.addTopLevelItem(it)

    def _set_motion_limits(self) -> None:
        devs = self.bridge.devices
        for dev, spin in ((getattr(devs, "stage", None), self.stage_spin),
                          (getattr(devs, "focus", None), self.focus_spin)):
            if dev is not None:
                lo, hi = dev.limits
                spin.setRange(lo, hi)

    def _update_enabled(self, *_a) -> None:
        b = self.bridge
        connected, busy = b.is_connected, b.is_busy
        self.connect_btn.setEnabled(not busy)
        self.disconnect_btn.setEnabled(connected and not busy)
        self.profile_combo.setEnabled(not busy)
        self.browse_btn.setEnabled(not busy)
        self.twin_box.setEnabled(connected and b.bench is not None and not busy)
        devs = b.devices
        has_stage = connected and getattr(devs, "stage", None) is not None
        has_focus = connected and getattr(devs, "focus", None) is not None
        for w in (self.stage_spin, self.stage_btn):
            w.setEnabled(has_stage and not busy)
        for w in (self.focus_spin, self.focus_btn):
            w.setEnabled(has_focus and not busy)
        self.motion_box.setToolTip("" if has_stage or has_focus else
                                   "this rig has no stage or focus drive")
