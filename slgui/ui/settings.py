"""GUI settings: one versioned INI file in the platform config folder (QSettings).

``$SLGUI_CONFIG_DIR`` overrides the folder (tests point it at a temp dir); otherwise it is
``platformdirs.user_config_dir("slgui")`` (``~/.config/slgui`` on Linux, ``%APPDATA%`` on
Windows). The file remembers the last rig profile, the window geometry and dock layout,
the scan panel's settings and the last folders used. A file written by a different settings
version keeps the last rig but drops the layout (docks may have changed).
"""
from __future__ import annotations

import os
from pathlib import Path

from PySide6.QtCore import QSettings

__all__ = ["config_dir", "app_settings", "SETTINGS_VERSION", "last_profile", "set_last_profile",
           "recent_profiles", "last_dir", "set_last_dir"]

SETTINGS_VERSION = 1
_LAYOUT_KEYS = ("window/geometry", "window/state")


def config_dir() -> Path:
    env = os.environ.get("SLGUI_CONFIG_DIR")
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_config_dir("slgui", appauthor=False))


def app_settings() -> QSettings:
    """The application's settings object (created, and migrated, on first use)."""
    d = config_dir()
    d.mkdir(parents=True, exist_ok=True)
    s = QSettings(str(d / "gui.ini"), QSettings.Format.IniFormat)
    ver = s.value("settings_version", None)
    try:
        ver = int(ver) if ver is not None else None
    except (TypeError, ValueError):
        ver = None
    if ver != SETTINGS_VERSION:
        for k in _LAYOUT_KEYS:
            s.remove(k)
        s.setValue("settings_version", SETTINGS_VERSION)
    return s


def last_profile(s: QSettings, default: str = "macro-twin") -> str:
    v = s.value("rig/last_profile", default)
    return str(v) if v else default


def set_last_profile(s: QSettings, name_or_path: str) -> None:
    s.setValue("rig/last_profile", str(name_or_path))
    recent = [str(name_or_path)] + [r for r in recent_profiles(s) if r != str(name_or_path)]
    s.setValue("rig/recent", recent[:8])


def recent_profiles(s: QSettings) -> list[str]:
    v = s.value("rig/recent", [])
    if isinstance(v, str):
        return [v] if v else []
    return [str(x) for x in (v or []) if x]


def last_dir(s: QSettings, what: str = "export") -> str:
    v = s.value(f"paths/{what}", "")
    return str(v) if v and Path(str(v)).is_dir() else str(Path.home())


def set_last_dir(s: QSettings, what: str, path) -> None:
    p = Path(path)
    s.setValue(f"paths/{what}", str(p if p.is_dir() else p.parent))
