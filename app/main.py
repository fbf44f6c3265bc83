"""Application entry: compose a rig profile into a running slgui window.

``main()`` parses the command line, builds the Qt application (theme, icons, settings in
the platform config folder), creates the :class:`slgui.ui.main_window.MainWindow` and
connects it to the rig: ``--profile NAME|PATH`` if given, else the rig used last, else the
macro digital twin. ``--quit-after S`` closes the window after S seconds (smoke tests).
"""
from __future__ import annotations

import argparse
import os
import sys

__all__ = ["main", "build_parser", "create_application"]


def build_parser() -> argparse.ArgumentParser:
    from slgui import __version__

    p = argparse.ArgumentParser(prog="slgui-app", description="slgui desktop application: "
                                "calibrate a structured-light rig, scan parts, export results.")
    p.add_argument("--version", action="version", version=f"slgui {__version__}")
    p.add_argument("--profile", metavar="NAME|PATH",
                   help="rig profile to connect (bundled name such as macro-twin or micro-twin, "
                        "or a .toml file); default: the rig used last, else macro-twin")
    p.add_argument("--disconnected", action="store_true",
                   help="open without connecting a rig")
    p.add_argument("--config-dir", metavar="DIR",
                   help="settings folder (default: the platform config folder)")
    p.add_argument("--quit-after", type=float, metavar="S", default=None,
                   help="close the window after S seconds (smoke tests)")
    return p


def create_application(argv: list[str] | None = None):
    """The QApplication with slgui's names, icon and theme (reused if one exists)."""
    from PySide6.QtWidgets import QApplication

    from slgui import __version__
    from slgui.ui.icons import icon
    from slgui.ui.theme import apply_theme

    app = QApplication.instance()
    if app is None:
        app = QApplication(list(argv or sys.argv[:1]))
    app.setApplicationName("slgui")
    app.setOrganizationName("slgui")
    app.setApplicationVersion(__version__)
    app.setApplicationDisplayName("slgui")
    app.setWindowIcon(icon("slgui"))
    apply_theme(app)
    return app


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.config_dir:
        os.environ["SLGUI_CONFIG_DIR"] = args.config_dir
    if args.profile:
        from slgui.io.profiles import load_profile

        try:
            load_profile(args.profile)
        except (ValueError, FileNotFoundError) as e:
            print(f"slgui: error: {str(e).splitlines()[0]}", file=sys.stderr)
            return 2
    app = create_application()
    from PySide6.QtCore import QTimer

    from slgui.ui.main_window import MainWindow

    win = MainWindow(profile=args.profile, connect=not args.disconnected)
    win.install_exception_hook()
    win.show()
    if args.quit_after is not None:
        QTimer.singleShot(int(max(0.0, args.quit_after) * 1000), win.close)
    return int(app.exec())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
