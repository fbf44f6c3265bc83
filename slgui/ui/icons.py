"""Icons of the application: the SVGs in ``resources/icons`` (found via slgui.io.resources)."""
from __future__ import annotations

import functools
import logging

from PySide6.QtGui import QIcon

from ..io.resources import resources_root

__all__ = ["icon", "icon_path"]

log = logging.getLogger("slgui.ui.icons")


def icon_path(name: str):
    return resources_root() / "icons" / f"{name}.svg"


@functools.lru_cache(maxsize=None)
def icon(name: str) -> QIcon:
    """``QIcon`` of ``resources/icons/<name>.svg`` (an empty icon, logged, if it is missing)."""
    try:
        p = icon_path(name)
    except FileNotFoundError as e:
        log.warning("icons unavailable: %s", e)
        return QIcon()
    if not p.is_file():
        log.warning("icon %r not found at %s", name, p)
        return QIcon()
    return QIcon(str(p))
