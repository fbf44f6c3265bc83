"""The calibration wizard: macro and micro paths over one shared, Qt-free state.

Macro: start → rig check → intensity LUT → board poses → solve → verify → save.
Micro: start → stage and focus check → dot-grid z sweep → solve the microscope model →
verify → save. Page ids are :class:`~.pages.Page` (standard ``QWizard`` ids); the screenshot
script shows each page with ``wizard.setCurrentId(Page.X)`` after ``wizard.show()``
(pages without data show their empty state and a hint).

Back keeps everything (independent pages); *Cancel*, Esc and the window's close button ask
before discarding a solved calibration that was not saved, and stop running sequences.
``rigSaved(path)`` is emitted when the rig file is written.
"""
from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QMessageBox, QWizard

from .page_lut import LutPage
from .page_micro_check import MicroCheckPage
from .page_micro_solve import MicroSolvePage
from .page_micro_sweep import MicroSweepPage
from .page_poses import PosesPage
from .page_rig import RigCheckPage
from .page_save import SavePage
from .page_solve import SolvePage
from .page_start import StartPage
from .page_verify import VerifyPage
from .pages import Page
from .state import WizardState

__all__ = ["CalibrationWizard"]


class CalibrationWizard(QWizard):
    rigSaved = Signal(str)

    def __init__(self, bridge, parent=None):
        super().__init__(parent)
        self.setObjectName("CalibrationWizard")
        self.bridge = bridge
        self.state = WizardState()
        self.setWindowTitle("Calibration wizard")
        self.setWizardStyle(QWizard.WizardStyle.ModernStyle)
        self.setOption(QWizard.WizardOption.IndependentPages, True)
        self.setOption(QWizard.WizardOption.NoBackButtonOnStartPage, True)
        self.setOption(QWizard.WizardOption.NoCancelButtonOnLastPage, False)
        self.setButtonText(QWizard.WizardButton.FinishButton, "Finish")
        self.pages = {}
        makers = ((Page.START, StartPage), (Page.RIG, RigCheckPage), (Page.LUT, LutPage),
                  (Page.POSES, PosesPage), (Page.SOLVE, SolvePage),
                  (Page.VERIFY, lambda w: VerifyPage(w)), (Page.SAVE, SavePage),
                  (Page.MICRO_CHECK, MicroCheckPage), (Page.MICRO_SWEEP, MicroSweepPage),
                  (Page.MICRO_SOLVE, MicroSolvePage),
                  (Page.MICRO_VERIFY, lambda w: VerifyPage(w, micro=True)))
        for pid, make in makers:
            page = make(self)
            self.pages[pid] = page
            self.setPage(int(pid), page)
        self.setStartId(int(Page.START))
        self.pages[Page.SAVE].saved.connect(self.rigSaved)
        self._current = None
        self.currentIdChanged.connect(self._page_changed)
        for b, tip in ((QWizard.WizardButton.NextButton, "Next step (Alt+N)"),
                       (QWizard.WizardButton.BackButton, "Previous step; nothing is lost "
                        "(Alt+B)"),
                       (QWizard.WizardButton.CancelButton, "Close the wizard (Esc); asks "
                        "before discarding an unsaved calibration")):
            self.button(b).setToolTip(tip)
        self.resize(1180, 800)
        self.setMinimumSize(960, 640)

    # -- pages -------------------------------------------------------------------------------
    def page_for(self, pid: Page):
        return self.pages[Page(pid)]

    def _page_changed(self, pid: int) -> None:
        prev = self._current
        if prev is not None and hasattr(prev, "deactivate"):
            prev.deactivate()
        page = self.pages.get(Page(pid)) if pid >= 0 else None
        self._current = page
        if page is not None and hasattr(page, "activate"):
            page.activate()

    def page_busy_changed(self) -> None:
        """A page started or finished work (the Cancel button says what it will do)."""
        busy = any(p.busy for p in self.pages.values())
        self.button(QWizard.WizardButton.CancelButton).setText("Stop && close" if busy
                                                               else "Cancel")

    @property
    def busy(self) -> bool:
        return any(p.busy for p in self.pages.values())

    # -- closing -------------------------------------------------------------------------------
    def ask(self, title: str, text: str) -> bool:
        box = QMessageBox(QMessageBox.Icon.Question, title, text,
                          QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No, self)
        box.setDefaultButton(QMessageBox.StandardButton.No)
        box.setObjectName("wizardQuestion")
        return box.exec() == QMessageBox.StandardButton.Yes

    def reject(self) -> None:
        if self.busy and not self.ask("Calibration running",
                                      "A sequence or computation is still running. Stop it "
                                      "and close the wizard?"):
            return
        if self.state.unsaved and not self.ask(
                "Unsaved calibration", "The solved calibration has not been saved. Close the "
                "wizard and discard it?"):
            return
        for p in self.pages.values():
            p.leave()
        super().reject()

    def accept(self) -> None:
        if self.state.unsaved and not self.ask(
                "Unsaved calibration", "The solved calibration has not been saved. Finish "
                "anyway and discard it?"):
            return
        for p in self.pages.values():
            p.leave()
        super().accept()
