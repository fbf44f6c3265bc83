"""CLI reference in Markdown, generated from the ``slgui`` argument parser."""
from __future__ import annotations

import argparse

from ..cli.main import build_parser

__all__ = ["cli_reference"]


def _subparsers(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action
    return None


def cli_reference() -> str:
    parser = build_parser()
    lines = ["# slgui command-line reference", "",
             "Generated from the argument parser (`python -m slgui.docs.build`); every command",
             "exits 0 on success and 2 on bad input with a one-line reason on stderr, and never",
             "leaves a partial output file.", ""]
    sub = _subparsers(parser)
    if sub is None:
        return "\n".join(lines)
    helps = {a.dest: a.help for a in sub._choices_actions}
    for name in sorted(sub.choices):
        p = sub.choices[name]
        lines += [f"## `slgui {name}`", ""]
        if helps.get(name):
            lines += [helps[name][0].upper() + helps[name][1:] + ".", ""]
        if p.description:
            lines += [p.description, ""]
        usage = p.format_usage().replace("usage: ", "").strip()
        lines += ["```", usage, "```", ""]
        rows = []
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            flags = ", ".join(f"`{o}`" for o in a.option_strings) or f"`{a.dest}`"
            h = (a.help or "").replace("|", "\\|")
            if a.choices and not isinstance(a, argparse._SubParsersAction):
                h += f" (choices: {', '.join(map(str, a.choices))})"
            if a.default not in (None, argparse.SUPPRESS, False) and "default" not in h:
                h += f" (default: {a.default})"
            if a.required:
                h += " **required**"
            rows.append(f"| {flags} | {h} |")
        if rows:
            lines += ["| option | meaning |", "|---|---|", *rows, ""]
    return "\n".join(lines).rstrip() + "\n"
