"""Locate bundled resources (rig profiles, firmware, presets, docs, icons) in every layout.

Search order:

1. ``$SLGUI_RESOURCES`` (explicit override, e.g. a site-wide profile folder);
2. a PyInstaller bundle: ``sys._MEIPASS/slgui_resources`` (or ``sys._MEIPASS/resources``);
3. a source checkout: ``<repo>/resources`` next to the ``slgui`` package;
4. an installed wheel: the ``slgui_resources`` package (setup.py installs ``resources/``
   under that name).
"""
from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

__all__ = ["resources_root", "resource_path", "profile_path", "list_profiles"]


def _candidates() -> list[Path]:
    out: list[Path] = []
    env = os.environ.get("SLGUI_RESOURCES")
    if env:
        out.append(Path(env))
    meipass = getattr(sys, "_MEIPASS", None)
    if meipass:
        out += [Path(meipass) / "slgui_resources", Path(meipass) / "resources"]
    out.append(Path(__file__).resolve().parents[2] / "resources")
    try:
        spec = importlib.util.find_spec("slgui_resources")
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.submodule_search_locations:
        out += [Path(p) for p in spec.submodule_search_locations]
    return out


def resources_root() -> Path:
    """The first existing resources folder of the search order (module doc)."""
    tried = _candidates()
    for p in tried:
        if p.is_dir() and (p / "profiles").is_dir():
            return p
    raise FileNotFoundError("slgui resources not found (looked in: "
                            + ", ".join(str(p) for p in tried) + "); set SLGUI_RESOURCES")


def resource_path(*parts: str) -> Path:
    """``resources_root() / parts``; raises FileNotFoundError naming the missing path."""
    p = resources_root().joinpath(*parts)
    if not p.exists():
        raise FileNotFoundError(f"resource not found: {'/'.join(parts)} (in {resources_root()})")
    return p


def list_profiles() -> list[str]:
    """Names of the bundled rig profiles (``resources/profiles/*.toml``)."""
    return sorted(p.stem for p in (resources_root() / "profiles").glob("*.toml"))


def profile_path(name_or_path: str | os.PathLike) -> Path:
    """A bundled profile by name (``macro-twin``) or an explicit ``.toml`` path."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.parent != Path("."):
        if not p.is_file():
            raise FileNotFoundError(f"rig profile not found: {p}")
        return p
    cand = resources_root() / "profiles" / f"{name_or_path}.toml"
    if not cand.is_file():
        raise ValueError(f"unknown rig profile {str(name_or_path)!r} "
                         f"(bundled: {', '.join(list_profiles())})")
    return cand
