"""Base of the wizard pages: shared state, bridge, banner, background jobs, run control.

A page is *busy* while its sequence or background job runs: Next/Back wait (``isComplete``
is False) and the wizard's Cancel asks. Pages keep their content when the user goes back
(the wizard sets ``IndependentPages``), so nothing measured is lost.
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QVBoxLayout, QWizardPage

from ..diagnostics.common import MARGIN, SPACING, Banner, Jobs, RunControl

__all__ = ["WizardPage", "image_view"]


def image_view(title: str = ""):
    """A pyqtgraph view for camera images: aspect locked, y down, no axes clutter.
    Returns ``(GraphicsLayoutWidget, ViewBox, ImageItem)``."""
    w = pg.GraphicsLayoutWidget()
    w.setBackground("#1e1e1e")
    vb = w.addViewBox(lockAspect=True, invertY=True, enableMenu=False)
    if title:
        vb.setToolTip(title)
    img = pg.ImageItem(axisOrder="row-major")
    vb.addItem(img)
    w.setMinimumSize(260, 200)
    return w, vb, img


def show_image(item, image, levels=None) -> None:
    a = np.asarray(image)
    if levels is None:
        hi = 255.0 if a.dtype == np.uint8 else float(np.nanmax(a)) if a.size else 1.0
        levels = (0.0, max(hi, 1e-9))
    item.setImage(a, levels=levels, autoLevels=False)


class WizardPage(QWizardPage):
    def __init__(self, wiz, title: str, subtitle: str = ""):
        super().__init__()
        self.wiz = wiz
        self.bridge = wiz.bridge
        self.setTitle(title)
        if subtitle:
            self.setSubTitle(subtitle)
        self.banner = Banner()
        self.jobs = Jobs(self, f"slgui-wizard-{type(self).__name__}")
        self.run = RunControl(self.bridge, self.banner)
        self.run.runningChanged.connect(lambda _r: self._changed())
        self._busy_jobs = 0
        self.body = QVBoxLayout()
        self.body.setSpacing(SPACING)
        outer = QVBoxLayout(self)
        outer.setContentsMargins(MARGIN, MARGIN // 2, MARGIN, MARGIN // 2)
        outer.setSpacing(SPACING)
        outer.addLayout(self.body, 1)
        outer.addWidget(self.run)
        outer.addWidget(self.banner)
        self._pending: list[str] = []
        self.bridge.error.connect(self._bridge_error)

    @property
    def state(self):
        return self.wiz.state

    @property
    def busy(self) -> bool:
        return self.run.running or self._busy_jobs > 0

    def submit(self, fn, *args, done=None, failed=None, **kw) -> None:
        """Background job; the page is busy until it ends (``failed`` defaults to the banner)."""
        self._busy_jobs += 1
        self._changed()

        def ok(res):
            self._busy_jobs -= 1
            self._changed()
            if done is not None:
                done(res)

        def bad(msg):
            self._busy_jobs -= 1
            self._changed()
            (failed or self.banner.error)(msg)

        self.jobs.submit(fn, *args, done=ok, failed=bad, **kw)

    def command(self, source: str, start, done=None) -> bool:
        """Run a bridge command ``start(done) -> bool`` (e.g. ``lambda d:
        self.bridge.move_stage(z, done=d)``); the page is busy until it ends. A refusal or
        device failure of ``source`` ("stage", "focus", "camera", "projector") goes to the
        banner."""
        self._pending.append(source)
        self._busy_jobs += 1
        self._changed()

        def ok(result):
            if source in self._pending:
                self._pending.remove(source)
                self._busy_jobs -= 1
                self._changed()
                if done is not None:
                    done(result)

        if not start(ok):
            if source in self._pending:       # refused without an error signal
                self._pending.remove(source)
                self._busy_jobs -= 1
                self._changed()
            return False
        return True

    def _bridge_error(self, source: str, msg: str) -> None:
        if source in self._pending:
            self._pending.remove(source)
            self._busy_jobs -= 1
            self._changed()
            self.banner.error(f"{source}: {msg}")

    def _changed(self) -> None:
        self.sync()
        self.completeChanged.emit()
        self.wiz.page_busy_changed()

    def sync(self) -> None:
        """Enable/disable the page's controls (override)."""

    def ready(self) -> bool:
        """May the user go on (besides not being busy)? Override."""
        return True

    def isComplete(self) -> bool:   # noqa: N802 - Qt API
        return not self.busy and self.ready()

    def cleanupPage(self) -> None:  # noqa: N802 - keep what was measured on Back
        pass

    def leave(self) -> None:
        """The wizard is closing: stop anything this page started (override)."""
        if self.run.running:
            self.run.cancel()
