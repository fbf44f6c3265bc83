"""The slgui main window: rig, scan and projector docks, the live / maps / 3D tabs, the
diagnostics docks and calibration wizard (when installed), menus, toolbar, shortcuts,
status bar, and the layout and last rig remembered between runs."""
from __future__ import annotations

import json
import logging
from pathlib import Path

from PySide6.QtCore import QByteArray, Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import (QDockWidget, QFileDialog, QFrame, QLabel, QMainWindow,
                               QMessageBox, QProgressBar, QScrollArea, QTabWidget, QWidget)

from .. import __version__
from ..engine.state import RunState
from .bridge import EngineBridge
from .docs_browser import DocsBrowser, doc_pages, page_title
from .file_ops import FileOps
from .icons import icon
from .log_view import LogView
from .maps_view import MapsView
from .optional_panels import DIAGNOSTICS, WIZARD, make_panel
from .preview_panel import PreviewPanel
from .projector_panel import ProjectorPanel
from .rig_panel import RigPanel
from .scan_panel import ScanPanel
from .settings import (app_settings, last_dir, last_profile, recent_profiles, set_last_dir,
                       set_last_profile)

__all__ = ["MainWindow"]

log = logging.getLogger("slgui.ui.main")
TAB_LIVE, TAB_MAPS, TAB_3D = 0, 1, 2


def _scrolled(w: QWidget, keep_width: bool = True) -> QScrollArea:
    """``w`` in a frameless scroll area, so a short screen scrolls instead of clipping;
    ``keep_width``: never narrower than the widget's natural width (vertical scroll only)."""
    sa = QScrollArea()
    sa.setWidget(w)
    sa.setWidgetResizable(True)
    sa.setFrameShape(QFrame.Shape.NoFrame)
    if keep_width:
        sa.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        sa.setMinimumWidth(w.minimumSizeHint().width() + sa.verticalScrollBar().sizeHint().width())
    return sa


class MainWindow(QMainWindow):
    """``profile``: rig to connect at start — a bundled name, a .toml path or a RigProfile
    (default: the last rig, else ``macro-twin``);
    ``connect=False`` opens disconnected. ``bridge`` may be supplied (tests)."""

    def __init__(self, bridge: EngineBridge | None = None, profile=None, connect: bool = True,
                 settings=None, viewer: bool = True):
        super().__init__()
        self.setObjectName("slguiMainWindow")
        self.settings = settings if settings is not None else app_settings()
        self.bridge = bridge if bridge is not None else EngineBridge(parent=self)
        self._own_bridge = bridge is None
        self.measurement = None
        self.optional: dict = {}
        self.optional_errors: dict = {}
        self.wizard = None
        self.docs = None
        self.message_box = None
        self.setWindowIcon(icon("slgui"))
        self.resize(1500, 920)
        self.setDockOptions(QMainWindow.DockOption.AllowTabbedDocks |
                            QMainWindow.DockOption.AnimatedDocks)

        # -- central tabs ---------------------------------------------------------------------
        self.tabs = QTabWidget()
        self.tabs.setDocumentMode(True)
        self.preview = PreviewPanel(self.bridge)
        self.maps = MapsView()
        self.tabs.addTab(self.preview, icon("preview"), "Live")
        self.tabs.addTab(self.maps, icon("pattern"), "Maps")
        self.viewer = None
        if viewer:
            from .viewer3d import PointCloudViewer

            self.viewer = PointCloudViewer(bridge=self.bridge)
            self.viewer.errorOccurred.connect(lambda m: self.report_error("3D view", m))
            self.viewer.measured.connect(lambda t: self.statusBar().showMessage(t.splitlines()[0], 8000))
            self.tabs.addTab(self.viewer, icon("reset-view"), "3D")
        self.setCentralWidget(self.tabs)

        # -- docks ------------------------------------------------------------------------------
        self.rig_panel = RigPanel(self.bridge, recent=recent_profiles(self.settings))
        self.scan_panel = ScanPanel(self.bridge)
        self.projector_panel = ProjectorPanel(self.bridge)
        self.log_view = LogView()
        self.rig_dock = self._dock("Rig", "rigDock", self.rig_panel, Qt.DockWidgetArea.LeftDockWidgetArea)
        self.scan_dock = self._dock("Scan", "scanDock", self.scan_panel, Qt.DockWidgetArea.RightDockWidgetArea)
        self.projector_dock = self._dock("Projector", "projectorDock", self.projector_panel,
                                         Qt.DockWidgetArea.RightDockWidgetArea)
        self.tabifyDockWidget(self.scan_dock, self.projector_dock)
        self.scan_dock.raise_()
        self.log_dock = self._dock("Messages", "logDock", self.log_view,
                                   Qt.DockWidgetArea.BottomDockWidgetArea, scroll=False)
        self.resizeDocks([self.rig_dock, self.scan_dock], [340, 380], Qt.Orientation.Horizontal)
        self.resizeDocks([self.log_dock], [110], Qt.Orientation.Vertical)
        self._load_optional_panels()

        # -- file operations ----------------------------------------------------------------------
        self.files = FileOps(self.bridge, self)
        self.files.finished.connect(self._file_done)
        self.files.failed.connect(lambda what, msg: self.report_error(what, msg, dialog=True))
        self.files.measurementLoaded.connect(self.set_measurement)
        self.files.busyChanged.connect(self._update_actions)

        self._build_actions()
        self._build_status_bar()

        # -- wiring ---------------------------------------------------------------------------------
        b = self.bridge
        b.error.connect(self._bridge_error)
        b.logMessage.connect(self._engine_log)
        b.stateChanged.connect(self._on_state)
        b.busyChanged.connect(self._update_actions)
        b.connectedChanged.connect(self._on_connected)
        b.progress.connect(self._on_progress)
        b.fpsChanged.connect(self._show_fps)
        self.scan_panel.measurementReady.connect(self.set_measurement)
        self.scan_panel.scanFailed.connect(lambda m: self.statusBar().showMessage(m, 8000))
        self.rig_panel.profileConnected.connect(self._remember_profile)

        self._restore_settings()
        self._update_title()
        self._update_actions()
        from ..io.profiles import RigProfile

        if isinstance(profile, RigProfile):
            if connect:
                self.rig_panel.connect_profile(profile)
            return
        ident = profile or last_profile(self.settings)
        self.rig_panel.select_profile(str(ident))
        if connect:
            if not self.rig_panel.connect_selected():
                # a remembered rig that no longer loads: fall back to the twin
                if profile is None and str(ident) != "macro-twin":
                    self.rig_panel.select_profile("macro-twin")
                    self.rig_panel.connect_selected()

    # ============================================================== construction ====
    def _dock(self, title: str, name: str, widget: QWidget, area, scroll: bool = True) -> QDockWidget:
        d = QDockWidget(title, self)
        d.setObjectName(name)
        d.setWidget(_scrolled(widget) if scroll else widget)
        d.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable |
                      QDockWidget.DockWidgetFeature.DockWidgetFloatable |
                      QDockWidget.DockWidgetFeature.DockWidgetClosable)
        self.addDockWidget(area, d)
        return d

    def _load_optional_panels(self) -> None:
        """Diagnostics panels (when installed) become tabs of the central area: they are
        large plot panels that need the room."""
        for spec in DIAGNOSTICS:
            w, err = make_panel(spec, self.bridge)
            if err:
                self.optional_errors[spec.key] = err
                self.log_view.add(logging.ERROR, "diagnostics", err)
            if w is None:
                continue
            i = self.tabs.addTab(_scrolled(w, keep_width=False), icon("diagnostics"), spec.title)
            self.tabs.setTabToolTip(i, spec.tip)
            self.optional[spec.key] = w
            if hasattr(w, "lutApplied"):          # intensity calibration -> scan patterns
                w.lutApplied.connect(self._apply_lut)

    def show_panel(self, key: str) -> None:
        """Bring a diagnostics panel's tab to the front."""
        w = self.optional.get(key)
        if w is None:
            raise ValueError(f"panel {key!r} is not installed (have {', '.join(self.optional)})")
        for i in range(self.tabs.count()):
            sa = self.tabs.widget(i)
            if getattr(sa, "widget", lambda: None)() is w:
                self.tabs.setCurrentIndex(i)
                return

    def _act(self, text: str, slot, shortcut=None, icon_name: str | None = None, tip: str = "",
             checkable: bool = False) -> QAction:
        a = QAction(text, self)
        if icon_name:
            a.setIcon(icon(icon_name))
        if shortcut:
            a.setShortcut(QKeySequence(shortcut))
            a.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        a.setToolTip(f"{tip or text.replace('…', '')}" + (f" ({QKeySequence(shortcut).toString()})"
                                                        if shortcut else ""))
        a.setStatusTip(tip or text)
        a.setCheckable(checkable)
        if checkable:
            a.toggled.connect(slot)
        else:
            a.triggered.connect(lambda _c=False: slot())
        self.addAction(a)
        return a

    def _build_actions(self) -> None:
        A = self._act
        self.a_open = A("&Open session…", self.open_session_dialog, QKeySequence.StandardKey.Open,
                        "open", "Open a saved scan session and re-process it")
        self.a_save = A("&Save session…", self.save_session_dialog, QKeySequence.StandardKey.Save,
                        "save", "Save the scan's raw frames, settings and calibration")
        self.a_export = A("&Export point cloud / mesh…", self.export_dialog, "Ctrl+E", "export",
                          "Export the point cloud (PLY) or mesh (STL)")
        self.a_report = A("Export &report…", self.report_dialog, "Ctrl+R", "report",
                          "Measurement report (HTML or PDF)")
        self.a_reprocess = A("Re-&process", self.reprocess, "Ctrl+Shift+R", "reprocess",
                             "Decode the scan's frames again with the scan panel's processing settings")
        self.a_reprocess_rig = A("Re-process with calibration…", self.reprocess_with_rig_dialog,
                                 None, None, "Decode the scan's frames with another rig file")
        self.a_quit = A("&Quit", self.close, QKeySequence.StandardKey.Quit, None, "Quit slgui")
        self.a_connect = A("&Connect", self.rig_panel.connect_selected, "Ctrl+Shift+C", "connect",
                           "Connect the selected rig")
        self.a_disconnect = A("&Disconnect", self.rig_panel.disconnect, "Ctrl+Shift+D",
                              "disconnect", "Disconnect the rig")
        self.a_live = A("&Live preview", self.preview.set_live, "F6", "preview",
                        "Start/stop the live camera preview", checkable=True)
        self.preview.live_btn.toggled.connect(self._sync_live_action)
        self.a_snap = A("S&nap", self.preview.snap, "F7", "snap", "Take one camera frame")
        self.a_scan = A("&Scan", self.scan_panel.start, "F5", "scan", "Run a scan")
        self.a_cancel = A("&Cancel", self.scan_panel.cancel, "Esc", "cancel", "Cancel the running scan")
        self.a_wizard = A("Calibration &wizard…", self.open_wizard, "Ctrl+K", "wizard", WIZARD.tip)
        self.a_docs = A("&Documentation", self.open_docs, QKeySequence.StandardKey.HelpContents,
                        "help", "Open the user documentation")
        self.a_about = A("&About slgui", self.about, None, None, "Version and credits")
        tabs = []
        for i, (name, key) in enumerate((("Live", "Ctrl+1"), ("Maps", "Ctrl+2"), ("3D", "Ctrl+3"))):
            if i < self.tabs.count():
                tabs.append(A(f"{name} view", lambda i=i: self.tabs.setCurrentIndex(i), key, None,
                              f"Show the {name} tab"))
        self.a_reset_layout = A("Reset layout", self.reset_layout, None, None,
                                "Dock the panels back to their default places")

        mb = self.menuBar()
        m = mb.addMenu("&File")
        for a in (self.a_open, self.a_save, None, self.a_export, self.a_report, None,
                  self.a_reprocess, self.a_reprocess_rig, None, self.a_quit):
            m.addSeparator() if a is None else m.addAction(a)
        m = mb.addMenu("&Rig")
        m.addAction(self.a_connect)
        m.addAction(self.a_disconnect)
        m = mb.addMenu("&Acquire")
        for a in (self.a_live, self.a_snap, None, self.a_scan, self.a_cancel):
            m.addSeparator() if a is None else m.addAction(a)
        m = mb.addMenu("&View")
        for a in tabs:
            m.addAction(a)
        m.addSeparator()
        for d in (self.rig_dock, self.scan_dock, self.projector_dock, self.log_dock):
            m.addAction(d.toggleViewAction())
        m.addSeparator()
        m.addAction(self.a_reset_layout)
        m = mb.addMenu("&Tools")
        m.addAction(self.a_wizard)
        if self.optional:
            m.addSeparator()
            for spec in DIAGNOSTICS:
                if spec.key in self.optional:
                    a = QAction(icon("diagnostics"), spec.title, self)
                    a.setToolTip(spec.tip)
                    a.triggered.connect(lambda _c=False, k=spec.key: self.show_panel(k))
                    m.addAction(a)
        m = mb.addMenu("&Help")
        self.doc_actions = []
        for p in doc_pages():
            a = QAction(page_title(p), self)
            a.triggered.connect(lambda _c=False, p=p: self.open_docs(p))
            self.doc_actions.append(a)
        m.addAction(self.a_docs)
        if len(self.doc_actions) > 1:
            sub = m.addMenu("Pages")
            for a in self.doc_actions:
                sub.addAction(a)
        m.addSeparator()
        m.addAction(self.a_about)

        tb = self.addToolBar("Main")
        tb.setObjectName("mainToolBar")
        tb.setMovable(False)
        tb.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextBesideIcon)
        for a in (self.a_connect, None, self.a_live, self.a_snap, self.a_scan, self.a_cancel, None,
                  self.a_open, self.a_save, self.a_export, self.a_report, None, self.a_wizard):
            tb.addSeparator() if a is None else tb.addAction(a)

    def _build_status_bar(self) -> None:
        sb = self.statusBar()
        self.state_label = QLabel("Disconnected")
        self.state_label.setToolTip("Engine state")
        self.progress = QProgressBar()
        self.progress.setMaximumWidth(180)
        self.progress.setMaximumHeight(16)
        self.progress.setVisible(False)
        self.points_label = QLabel("")
        self.points_label.setToolTip("Points of the current measurement")
        self.fps_label = QLabel("0.0 fps")
        self.fps_label.setToolTip("Camera frames per second arriving at the preview")
        for w in (self.points_label, self.progress, self.fps_label, self.state_label):
            sb.addPermanentWidget(w)

    # ============================================================== settings ====
    def _restore_settings(self) -> None:
        s = self.settings
        g = s.value("window/geometry")
        if isinstance(g, QByteArray) and not g.isEmpty():
            self.restoreGeometry(g)
        st = s.value("window/state")
        if isinstance(st, QByteArray) and not st.isEmpty():
            self.restoreState(st)
        raw = s.value("scan/settings", "")
        if raw:
            try:
                self.scan_panel.restore(json.loads(str(raw)))
            except (ValueError, TypeError) as e:
                log.info("ignoring saved scan settings: %s", e)
        tab = s.value("window/tab", 0)
        try:
            self.tabs.setCurrentIndex(int(tab))
        except (TypeError, ValueError):
            pass

    def save_settings(self) -> None:
        s = self.settings
        s.setValue("window/geometry", self.saveGeometry())
        s.setValue("window/state", self.saveState())
        s.setValue("window/tab", self.tabs.currentIndex())
        s.setValue("scan/settings", json.dumps(self.scan_panel.settings()))
        s.sync()

    def _remember_profile(self, ident: str) -> None:
        set_last_profile(self.settings, ident)
        self.settings.sync()
        self._update_title()

    def reset_layout(self) -> None:
        for d in (self.rig_dock, self.scan_dock, self.projector_dock, self.log_dock):
            d.setFloating(False)
            d.show()
        self.addDockWidget(Qt.DockWidgetArea.LeftDockWidgetArea, self.rig_dock)
        self.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.scan_dock)
        self.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.log_dock)
        self.tabifyDockWidget(self.scan_dock, self.projector_dock)
        self.scan_dock.raise_()

    # ============================================================== measurement ====
    def set_measurement(self, m) -> None:
        self.measurement = m
        self.files.measurement = m
        self.maps.set_measurement(m)
        if m.scan.count == 0:
            # the maps still show why (modulation, masks); nothing to draw in 3D
            if self.viewer is not None:
                self.viewer.clear()
            self.tabs.setCurrentIndex(TAB_MAPS)
            self.report_error("scan", "the scan has no valid points: check the exposure, the "
                                      "aim and the processing thresholds (see the Maps tab)")
        elif self.viewer is not None:
            self.viewer.set_measurement(m)
            self.tabs.setCurrentIndex(TAB_3D)
        else:
            self.tabs.setCurrentIndex(TAB_MAPS)
        self.points_label.setText(f"{m.scan.count:,} points")
        self.log_view.add(logging.INFO, "scan", f"{m.source}: {m.scan.count:,} points, "
                                                f"{100 * m.scan.coverage:.1f} % coverage")
        self._update_title()
        self._update_actions()

    # ============================================================== file dialogs ====
    def _save_path(self, what: str, title: str, filters: str, default: str) -> str | None:
        start = str(Path(last_dir(self.settings, what)) / default)
        path, flt = QFileDialog.getSaveFileName(self, title, start, filters)
        if not path:
            return None
        p = Path(path)
        if not p.suffix and "(*." in flt:
            p = p.with_suffix(flt.split("(*")[1].split(")")[0].split()[0])
        set_last_dir(self.settings, what, p)
        return str(p)

    def export_dialog(self) -> None:
        p = self._save_path("export", "Export point cloud or mesh",
                            "PLY point cloud (*.ply);;STL mesh (*.stl)", "scan.ply")
        if p:
            self.files.export_cloud(p)

    def report_dialog(self) -> None:
        start = str(Path(last_dir(self.settings, "report")) / "report.html")
        path, flt = QFileDialog.getSaveFileName(
            self, "Export measurement report", start,
            "HTML and PDF (*.html);;HTML report (*.html);;PDF report (*.pdf)")
        if not path:
            return
        p = Path(path)
        both = flt.startswith("HTML and PDF")
        if not p.suffix:
            p = p.with_suffix(".pdf" if flt.startswith("PDF") else ".html")
        set_last_dir(self.settings, "report", p)
        self.export_report(p, both=both)

    def export_report(self, path, both: bool = False) -> bool:
        snap = None
        section = picks = None
        if self.viewer is not None and self.viewer.data is not None:
            try:
                snap = self.viewer.snapshot()
            except Exception as e:        # a GL hiccup must not lose the report
                self.report_error("report", f"3D snapshot failed ({e}); report without it")
            section = self.viewer.section.profile
            picks = [self.viewer.data.point_at(r, c) for r, c in self.viewer.picks]
        return self.files.export_report(path, snapshot=snap, section=section, picks=picks,
                                        both=both)

    def save_session_dialog(self) -> None:
        p = self._save_path("session", "Save scan session (a new folder)", "Session folder (*)",
                            "session")
        if p:
            self.files.save_session(p)

    def open_session_dialog(self) -> None:
        d = QFileDialog.getExistingDirectory(self, "Open scan session",
                                             last_dir(self.settings, "session"))
        if d:
            set_last_dir(self.settings, "session", Path(d).parent)
            self.files.open_session(d, self.scan_panel.process_options())

    def reprocess(self) -> None:
        self.files.reprocess(self.scan_panel.process_options())

    def reprocess_with_rig_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Calibration for re-processing",
                                              last_dir(self.settings, "rig"), "Rig files (*.json)")
        if path:
            self.reprocess_with_rig(path)

    def reprocess_with_rig(self, path) -> bool:
        from ..io.rigfile import load_rig

        try:
            rig = load_rig(path)
        except ValueError as e:
            self.report_error("reprocess", str(e), dialog=True)
            return False
        set_last_dir(self.settings, "rig", path)
        return self.files.reprocess(self.scan_panel.process_options(), rig=rig)

    def _file_done(self, what: str, res) -> None:
        if what == "export":
            path, counts = res
            msg = f"exported {counts['points']:,} points" + \
                  (f", {counts['triangles']:,} triangles" if counts.get("triangles") else "") + f" to {path}"
        elif what == "report":
            msg = "report written to " + ", ".join(str(p) for p in res)
        elif what == "session":
            msg = f"session written to {res}"
        elif what == "open":
            msg = f"opened {res.source}"
        else:
            msg = f"{what} done"
        self.statusBar().showMessage(msg, 10000)
        self.log_view.add(logging.INFO, what, msg)

    # ============================================================== tools / help ====
    def open_wizard(self) -> bool:
        if self.wizard is not None:
            self.wizard.show()
            self.wizard.raise_()
            return True
        w, err = make_panel(WIZARD, self.bridge, parent=self)
        if w is None:
            self.report_error("wizard", err or "the calibration wizard is not installed in this build",
                              dialog=True)
            return False
        self.wizard = w
        if hasattr(w, "rigSaved"):                # a new calibration goes straight into use
            w.rigSaved.connect(self.use_rig_file)
        w.setWindowModality(Qt.WindowModality.NonModal)
        w.show()
        return True

    def _apply_lut(self, lut) -> None:
        self.scan_panel.set_lut(lut)
        self.log_view.add(logging.INFO, "scan", f"intensity LUT applied to the patterns: "
                                                 f"{self.scan_panel.lut_label.text()}")

    def use_rig_file(self, path) -> bool:
        """Make the calibration in ``path`` the connected rig's (after the wizard saves it)."""
        from ..io.rigfile import load_rig

        try:
            rig = load_rig(path)
        except ValueError as e:
            self.report_error("calibration", str(e))
            return False
        return self.bridge.set_rig(rig, done=lambda _r: self.log_view.add(
            logging.INFO, "calibration", f"calibration {path} is now in use"))

    def open_docs(self, page: Path | None = None) -> DocsBrowser:
        if self.docs is None:
            self.docs = DocsBrowser(self, page)
        elif page is not None:
            self.docs.open_page(page)
        self.docs.show()
        self.docs.raise_()
        return self.docs

    def about(self) -> None:
        box = QMessageBox(QMessageBox.Icon.Information, "About slgui",
                          f"<b>slgui {__version__}</b><br>Structured-light 3D metrology "
                          f"workstation.<br>Implements W.-H. Chang, <i>Design, Development, and "
                          f"Calibration of a 3D Sensory System for Surface Profiling of 3D "
                          f"Micro-Scale Parts</i>, MASc thesis, University of Toronto, 2014.",
                          QMessageBox.StandardButton.Ok, self)
        box.setIconPixmap(icon("slgui").pixmap(64, 64))
        self.message_box = box
        box.open()

    # ============================================================== errors / state ====
    def report_error(self, where: str, message: str, dialog: bool = False) -> None:
        """Log it, show it in the status bar, and (file operations) in a non-blocking box."""
        self.log_view.add(logging.ERROR, where, message)
        self.statusBar().showMessage(f"{where}: {message}", 12000)
        if dialog:
            box = QMessageBox(QMessageBox.Icon.Warning, f"slgui — {where}", message,
                              QMessageBox.StandardButton.Ok, self)
            self.message_box = box
            box.open()

    def install_exception_hook(self) -> None:
        """Unexpected exceptions (a bug in a slot) are logged and shown in the Messages
        panel and status bar; the application keeps running."""
        import sys
        import traceback

        previous = sys.excepthook

        def hook(kind, value, tb):
            if issubclass(kind, KeyboardInterrupt):
                return previous(kind, value, tb)
            log.error("unhandled exception:\n%s", "".join(traceback.format_exception(kind, value, tb)))
            try:
                self.report_error("internal error", f"{kind.__name__}: {value} (details in the log)")
            except RuntimeError:          # the window is already gone
                previous(kind, value, tb)
        sys.excepthook = hook

    def _bridge_error(self, source: str, message: str) -> None:
        self.log_view.add(logging.ERROR, source, message)
        self.statusBar().showMessage(f"{source}: {message}", 12000)

    def _on_state(self, state, reason, message) -> None:
        names = {RunState.IDLE: "Idle", RunState.FINISHED: "Idle", RunState.RUNNING: "Running",
                 RunState.PAUSED: "Paused", RunState.CANCELING: "Canceling",
                 RunState.CONNECTING: "Connecting", RunState.DISCONNECTED: "Disconnected",
                 RunState.CLOSED: "Closed"}
        self.state_label.setText(names.get(state, str(state)))
        busy = state in (RunState.RUNNING, RunState.PAUSED, RunState.CANCELING)
        self.progress.setVisible(busy)
        if state is RunState.FINISHED and reason is not None:
            self.log_view.add(logging.INFO if reason.value == "completed" else logging.WARNING,
                              "run", f"{reason.value}" + (f": {message}" if message else ""))
        self._update_actions()

    def _on_progress(self, done: int, total: int, label: str) -> None:
        self.progress.setMaximum(max(total, 1))
        self.progress.setValue(done)

    def _on_connected(self, on: bool) -> None:
        if on:
            p = self.bridge.profile
            self.log_view.add(logging.INFO, "rig", f"connected {p.name if p else ''}")
        else:
            self.log_view.add(logging.INFO, "rig", "disconnected")
        self._update_title()
        self._update_actions()

    def _sync_live_action(self, on: bool) -> None:
        self.a_live.blockSignals(True)
        self.a_live.setChecked(on)
        self.a_live.blockSignals(False)

    def _update_title(self) -> None:
        parts = [f"slgui {__version__}"]
        p = self.bridge.profile if self.bridge.is_connected else None
        parts.append(p.name if p is not None else "no rig")
        if self.measurement is not None:
            parts.append(self.measurement.source)
        self.setWindowTitle(" — ".join(parts))

    def _engine_log(self, level: int, message: str) -> None:
        self.log_view.add(level, "engine", message)

    def _show_fps(self, fps: float) -> None:
        self.fps_label.setText(f"{fps:.1f} fps")

    def _update_actions(self, *_a) -> None:
        b = self.bridge
        idle = b.is_connected and not b.is_busy
        has_m = self.measurement is not None
        files_busy = self.files.busy if hasattr(self, "files") else False
        self.a_connect.setEnabled(not b.is_busy)
        self.a_disconnect.setEnabled(b.is_connected and not b.is_busy)
        for a in (self.a_live, self.a_snap, self.a_scan):
            a.setEnabled(idle)
        self.a_cancel.setEnabled(b.is_busy)
        has_pts = has_m and self.measurement.scan.count > 0
        for a in (self.a_save, self.a_reprocess, self.a_reprocess_rig):
            a.setEnabled(has_m and not files_busy)
        for a in (self.a_export, self.a_report):
            a.setEnabled(has_pts and not files_busy)
        self.a_open.setEnabled(not files_busy)

    # ============================================================== close ====
    def closeEvent(self, ev) -> None:
        if self.wizard is not None and self.wizard.isVisible() and not self.wizard.close():
            ev.ignore()                  # the wizard asked and the user kept it open
            return
        if self.bridge.is_busy:
            self.bridge.cancel()
        self.save_settings()
        if self.docs is not None:
            self.docs.close()
        self.projector_panel.close_output_window()
        if self.viewer is not None:
            self.viewer.close_viewer()
        if self._own_bridge:
            self.bridge.shutdown()
        super().closeEvent(ev)
