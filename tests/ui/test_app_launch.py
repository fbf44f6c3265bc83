"""Launch: window title with the version, connection on the twin, menus and shortcuts,
settings (last rig, layout) remembered between runs, Help opens the docs, app entry."""
from __future__ import annotations

import subprocess
import sys

from PySide6.QtGui import QKeySequence

import slgui
from slgui.ui.main_window import MainWindow

from .conftest import close_window, open_window, small_profile, temp_settings


def test_title_version_and_connection(window):
    assert f"slgui {slgui.__version__}" in window.windowTitle()
    assert "macro-twin" in window.windowTitle()
    assert window.rig_panel.state_label.text().endswith("Connected")
    assert window.a_scan.isEnabled() and not window.a_cancel.isEnabled()
    assert not window.a_export.isEnabled()          # nothing measured yet


def test_shortcuts(window):
    keys = {a.text().replace("&", ""): a.shortcut().toString() for a in window.actions()}
    assert keys["Scan"] == "F5" and keys["Cancel"] == "Esc"
    assert keys["Open session…"] == QKeySequence(QKeySequence.StandardKey.Open).toString() == "Ctrl+O"
    assert keys["Save session…"] == "Ctrl+S"
    assert keys["Export point cloud / mesh…"] == "Ctrl+E"
    assert keys["Export report…"] == "Ctrl+R"
    assert keys["Live preview"] == "F6" and keys["Calibration wizard…"] == "Ctrl+K"
    for a in window.actions():                       # every action explains itself
        if a.text():
            assert a.toolTip(), a.text()


def test_settings_remember_rig_and_layout(qtbot, tmp_path):
    prof = small_profile("micro")
    win = open_window(qtbot, tmp_path, profile=prof)
    win.log_dock.hide()
    win.tabs.setCurrentIndex(1)
    win.scan_panel.averages.setValue(3)
    close_window(win)                               # closing saves the settings
    s = temp_settings(tmp_path)
    assert s.value("rig/last_profile") == "micro-twin"
    again = MainWindow(settings=temp_settings(tmp_path), connect=False)
    again.show()
    try:
        assert again.tabs.currentIndex() == 1
        assert not again.log_dock.isVisible()
        assert again.scan_panel.averages.value() == 3
        assert again.rig_panel.selected_profile() == "micro-twin"
    finally:
        close_window(again)


def test_remembered_rig_is_connected_at_start(qtbot, tmp_path):
    s = temp_settings(tmp_path)
    s.setValue("rig/last_profile", "micro-twin")
    s.sync()
    win = MainWindow(settings=temp_settings(tmp_path))       # no profile given: the last rig
    win.show()
    try:
        qtbot.waitUntil(lambda: win.bridge.is_connected, timeout=60000)
        assert win.bridge.profile.name == "micro-twin"
        assert "micro-twin" in win.windowTitle()
    finally:
        close_window(win)


def test_help_menu_opens_the_docs(window, qtbot):
    docs = window.open_docs()
    qtbot.waitUntil(docs.isVisible, timeout=3000)
    assert docs.pages and docs.current in docs.pages
    names = {p.name for p in docs.pages}
    assert "architecture.md" in names
    arch = next(p for p in docs.pages if p.name == "architecture.md")
    window.open_docs(arch)
    assert "Layers" in docs.view.toPlainText()
    help_menu = next(m for m in window.menuBar().actions() if m.text() == "&Help").menu()
    assert window.a_docs in help_menu.actions()


def test_app_entry_runs_and_quits(tmp_path):
    """``python -m slgui_app`` opens on the twin and closes cleanly (installer smoke test)."""
    r = subprocess.run([sys.executable, "-m", "slgui_app", "--profile", "macro-twin",
                        "--config-dir", str(tmp_path), "--quit-after", "3"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (tmp_path / "gui.ini").is_file()
    assert "macro-twin" in (tmp_path / "gui.ini").read_text()


def test_bad_profile_on_the_command_line_exits_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "slgui", "gui", "--profile", "no-such-rig"],
                       capture_output=True, text=True, timeout=60,
                       env={**__import__("os").environ, "SLGUI_CONFIG_DIR": str(tmp_path)})
    assert r.returncode == 2 and "no-such-rig" in r.stderr


def test_slgui_gui_command_passes_its_options(monkeypatch):
    import slgui_app.main as app_main
    from slgui.cli.main import build_parser

    seen = []
    monkeypatch.setattr(app_main, "main", lambda argv=None: seen.append(argv) or 0)
    args = build_parser().parse_args(["gui", "--profile", "micro-twin", "--quit-after", "2"])
    assert args.func(args) == 0
    assert seen == [["--profile", "micro-twin", "--quit-after", "2.0"]]


def test_unexpected_exceptions_are_shown_not_fatal(window, monkeypatch):
    import sys

    monkeypatch.setattr(sys, "excepthook", sys.excepthook)     # restored afterwards
    window.install_exception_hook()
    try:
        raise KeyError("boom")
    except KeyError:
        sys.excepthook(*sys.exc_info())
    assert "internal error: KeyError" in window.statusBar().currentMessage()
    assert "boom" in window.log_view.text()
