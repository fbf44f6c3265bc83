"""``slgui gui [--profile NAME]``: open the desktop application (Qt is imported only when the
command runs, so the CLI stays importable without a display)."""
from __future__ import annotations

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser("gui", help="open the desktop application",
                              description="Open the slgui desktop application on a rig profile "
                                          "(default: the rig used last, else the macro twin).")
    p.add_argument("--profile", metavar="NAME|PATH",
                   help="rig profile: macro-twin, micro-twin, ... or a .toml file")
    p.add_argument("--disconnected", action="store_true", help="open without connecting a rig")
    p.add_argument("--quit-after", type=float, metavar="S", default=None,
                   help="close the window after S seconds (smoke tests)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from slgui_app.main import main

    argv = []
    if args.profile:
        argv += ["--profile", args.profile]
    if args.disconnected:
        argv.append("--disconnected")
    if args.quit_after is not None:
        argv += ["--quit-after", str(args.quit_after)]
    return main(argv)
