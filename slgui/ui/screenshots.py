"""Render PNG screenshots of the application on the macro twin (docs, CI artifacts, review).

    xvfb-run -a -s "-screen 0 1920x1080x24" python -m slgui.ui.screenshots --out DIR

Writes the main window (live, maps and 3D tabs), every dock panel, the 3D viewer with a
section, the documentation browser, the diagnostics panels and each calibration-wizard page
when those modules are installed, and ``index.txt`` listing them. Settings go to a temporary
folder, never to the user's. Windows with OpenGL content are captured from the screen
(``QScreen.grabWindow``) so the 3D view is included; plain widgets with ``QWidget.grab``.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["main", "take_screenshots"]


def _wait(app, seconds: float, until=None) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        app.processEvents()
        if until is not None and until():
            return True
        time.sleep(0.01)
    return until is None or bool(until())


def _screen_grab(widget):
    from PySide6.QtGui import QGuiApplication

    widget.repaint()
    screen = widget.screen() or QGuiApplication.primaryScreen()
    top = widget.mapToGlobal(widget.rect().topLeft())
    return screen.grabWindow(0, top.x(), top.y(), widget.width(), widget.height())


def take_screenshots(out: Path, profile="macro-twin", scene: str = "step-block",
                     size=(1880, 1020), log=print) -> list[Path]:
    """Render the screenshots into ``out``; ``profile``: name, .toml path or RigProfile."""
    from PySide6.QtWidgets import QApplication

    from .theme import apply_theme

    out.mkdir(parents=True, exist_ok=True)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("slgui")
    apply_theme(app)
    from .main_window import MainWindow

    written: list[Path] = []

    def save(pix, name: str, what: str) -> None:
        p = out / f"{name}.png"
        if pix.isNull() or not pix.save(str(p)):
            log(f"  could not save {name}")
            return
        written.append(p)
        log(f"  {p.name}: {what}")

    from .settings import app_settings

    win = MainWindow(profile=profile, settings=app_settings())
    win.resize(*size)
    win.show()
    b = win.bridge
    if not _wait(app, 60, lambda: b.is_connected):
        raise RuntimeError(f"could not connect {profile}: {win.log_view.text()[-400:]}")
    b.set_twin_scene(scene)
    i = win.rig_panel.scene_combo.findData(scene)
    if i >= 0:
        win.rig_panel.scene_combo.setCurrentIndex(i)
    win.projector_panel.show_level(255)
    _wait(app, 1.0)
    win.tabs.setCurrentIndex(0)
    win.preview.set_live(True)
    _wait(app, 20, lambda: win.preview.frames_shown >= 8)
    _wait(app, 0.5)
    save(_screen_grab(win), "main_window_live", "main window, live preview of the twin")
    win.preview.set_live(False)
    _wait(app, 1.0, lambda: not b.status().previewing)

    if not win.scan_panel.start():
        raise RuntimeError(f"scan refused: {win.scan_panel.error_label.text()}")
    _wait(app, 180, lambda: win.measurement is not None)
    if win.measurement is None:
        raise RuntimeError(f"scan failed: {win.log_view.text()[-400:]}")
    _wait(app, 1.0)
    v = win.viewer
    if v is not None:
        d = v.data
        h, w = d.shape
        import numpy as np

        rows = np.nonzero(d.valid[h // 2])[0]
        v.mode_combo.setCurrentIndex(v.mode_combo.findData("section"))
        if rows.size > 10:
            v.pick_pixel(h // 2, int(rows[2]))
            v.pick_pixel(h // 2, int(rows[-3]))
        _wait(app, 1.0)
        win.tabs.setCurrentIndex(2)
        _wait(app, 1.0)
        save(_screen_grab(win), "main_window_3d", "main window, 3D viewer with a section")
        save(_screen_grab(v), "viewer_3d", "3D viewer: height colours, picks, section profile")
        v.set_reference("plane")
        _wait(app, 1.0)
        save(_screen_grab(v), "viewer_3d_error", "3D viewer: error against the best-fit plane")
    win.tabs.setCurrentIndex(1)
    win.maps.show_map("modulation")
    _wait(app, 0.8)
    save(_screen_grab(win), "main_window_maps", "main window, decoded modulation map")

    for dock in (win.rig_dock, win.scan_dock, win.projector_dock, win.log_dock):
        dock.show()
        dock.raise_()
        _wait(app, 0.5)
        name = "panel_" + dock.objectName().replace("Dock", "").lower()
        save(dock.widget().grab(), name, f"{dock.windowTitle()} panel")
    for key, panel in win.optional.items():
        win.show_panel(key)
        _wait(app, 1.0)
        save(_screen_grab(win), f"main_window_{key}", f"main window, {key} diagnostics tab")
        save(panel.grab(), f"panel_{key}", f"{key} diagnostics panel")

    docs = win.open_docs()
    _wait(app, 0.8)
    save(docs.grab(), "docs_browser", "Help: documentation browser")
    docs.close()

    if win.open_wizard():
        wz = win.wizard
        _wait(app, 1.0)
        seen = set()
        for k in range(40):
            cid = wz.currentId()
            if cid in seen:
                break
            seen.add(cid)
            save(wz.grab(), f"wizard_page_{k + 1:02d}", f"calibration wizard page {cid}: "
                                                        f"{wz.currentPage().title() if wz.currentPage() else ''}")
            wz.next()
            _wait(app, 1.0)
            if wz.currentId() == cid:
                break
        for pid in wz.pageIds():
            if pid not in seen:
                page = wz.page(pid)
                page.resize(wz.size())
                save(page.grab(), f"wizard_page_id{pid}", f"calibration wizard page {pid} "
                                                          f"(not reached: {page.title()})")
        # a page may still be running a check: stop it, so closing never has to ask
        if not _wait(app, 30, lambda: not getattr(wz, "busy", False)):
            b.cancel()
            _wait(app, 30, lambda: not getattr(wz, "busy", False) and not b.is_busy)
        wz.close()
    win.close()
    _wait(app, 0.5)
    (out / "index.txt").write_text("\n".join(p.name for p in written) + "\n", encoding="utf-8")
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m slgui.ui.screenshots",
                                 description="Render PNG screenshots of the slgui application")
    ap.add_argument("--out", required=True, type=Path, help="output folder")
    ap.add_argument("--profile", default="macro-twin", help="rig profile (default macro-twin)")
    ap.add_argument("--scene", default="step-block", help="twin scene to scan")
    args = ap.parse_args(argv)
    os.environ.setdefault("QT_QPA_PLATFORM", "xcb" if os.environ.get("DISPLAY") else "offscreen")
    with tempfile.TemporaryDirectory(prefix="slgui-shots-") as cfg:
        os.environ["SLGUI_CONFIG_DIR"] = cfg
        try:
            files = take_screenshots(args.out, args.profile, args.scene)
        except (RuntimeError, ValueError) as e:
            print(f"screenshots: error: {e}", file=sys.stderr)
            return 2
    print(f"{len(files)} screenshots in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
