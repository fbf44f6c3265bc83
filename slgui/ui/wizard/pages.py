"""Page ids of the calibration wizard (``QWizard`` ids; the screenshot script visits
each with ``wizard.setStartId(id)`` / ``wizard.restart()`` or by ``Next``)."""
from __future__ import annotations

import enum

__all__ = ["Page", "MACRO_PAGES", "MICRO_PAGES"]


class Page(enum.IntEnum):
    START = 0
    RIG = 1
    LUT = 2
    POSES = 3
    SOLVE = 4
    VERIFY = 5
    SAVE = 6
    MICRO_CHECK = 7
    MICRO_SWEEP = 8
    MICRO_SOLVE = 9
    MICRO_VERIFY = 10


MACRO_PAGES = (Page.START, Page.RIG, Page.LUT, Page.POSES, Page.SOLVE, Page.VERIFY, Page.SAVE)
MICRO_PAGES = (Page.START, Page.MICRO_CHECK, Page.MICRO_SWEEP, Page.MICRO_SOLVE,
               Page.MICRO_VERIFY, Page.SAVE)
