"""Calibration wizard of the desktop app: ``CalibrationWizard(bridge, parent=None)``.

Page ids for the screenshot script and tests: :class:`Page` (``wizard.setCurrentId(Page.X)``
after ``show()``; ``MACRO_PAGES`` / ``MICRO_PAGES`` list each path in order).
"""
from .pages import MACRO_PAGES, MICRO_PAGES, Page
from .wizard import CalibrationWizard

__all__ = ["CalibrationWizard", "Page", "MACRO_PAGES", "MICRO_PAGES"]
