"""Write the generated documentation pages into ``resources/docs`` (or ``--out DIR``).

    python -m slgui.docs.build [--out DIR] [--check]

``--check`` exits 1 if the committed pages differ from what the code generates.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..io.atomic import atomic_write_text
from .cli_reference import cli_reference
from .methods import methods_page

PAGES = {"cli.md": cli_reference, "methods.md": methods_page}
DOCS = Path(__file__).resolve().parents[2] / "resources" / "docs"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="generate resources/docs/cli.md and methods.md")
    ap.add_argument("--out", type=Path, default=DOCS)
    ap.add_argument("--check", action="store_true", help="only compare, exit 1 when stale")
    args = ap.parse_args(argv)
    stale = []
    for name, make in PAGES.items():
        text = make()
        path = args.out / name
        if args.check:
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                stale.append(name)
        else:
            args.out.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, text)
            print(f"wrote {path}")
    if stale:
        print(f"stale generated docs: {', '.join(stale)} (run python -m slgui.docs.build)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
