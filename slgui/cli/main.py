"""``slgui`` command line: discovers ``slgui/cli/cmd_*.py`` modules.

Each command module defines ``register(subparsers)``; the handler returns an exit code.
Bad input (``ValueError``, missing/unreadable files) exits 2 with a one-line reason.
"""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from .. import __version__

__all__ = ["main", "build_parser"]


def _command_modules() -> list[str]:
    from . import __path__ as cli_path

    names = sorted(m.name for m in pkgutil.iter_modules(cli_path) if m.name.startswith("cmd_"))
    return [f"{__package__}.{n}" for n in names]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="slgui",
        description="Structured-light 3D metrology: patterns, decoding, calibration, scanning.",
    )
    p.add_argument("--version", action="version", version=f"slgui {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for mod in _command_modules():
        importlib.import_module(mod).register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        rc = args.func(args)
    except (ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError,
            PermissionError, FileExistsError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        print(f"slgui: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("slgui: interrupted", file=sys.stderr)
        return 130
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
