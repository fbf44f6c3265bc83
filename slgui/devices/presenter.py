"""HDMI projector as a second display: a Qt-free projector that forwards frames to a presenter.

The thesis drives its DLP projectors as a second screen (LightCrafter / Light Commander
via HDMI/DVI). This device holds no Qt: ``show(image)`` hands a :class:`PresentRequest` to
a *presenter* callable (the full-screen window in ``slgui.ui.projector_window`` bridges it
to the GUI thread) and waits, with a timeout, until the presenter calls
:meth:`PresenterProjector.confirm` with the request's sequence number — i.e. until the
frame was drawn and flushed — plus ``settle_s`` for the projector's own input latency.
Only then may the camera be triggered.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .base import DeviceInfo
from .capabilities import ProjectorCaps
from .errors import DeviceError, DeviceTimeout
from .projector import Projector

__all__ = ["PresenterProjector", "PresentRequest"]


@dataclass(frozen=True, eq=False)
class PresentRequest:
    """A frame to present (``image`` None = black) and its sequence number to confirm."""

    seq: int
    image: np.ndarray | None
    width: int
    height: int


class PresenterProjector(Projector):
    driver = "hdmi"

    def __init__(self, resolution: tuple[int, int] = (1024, 768), screen: int | str | None = None,
                 presenter: Callable[[PresentRequest], None] | None = None,
                 settle_s: float = 0.0, bit_depth: int = 8, name: str | None = None):
        super().__init__(name or "hdmi")
        w, h = (int(resolution[0]), int(resolution[1]))
        if w <= 0 or h <= 0:
            raise ValueError(f"projector resolution must be positive, got {resolution}")
        self._res = (w, h)
        self.screen = screen
        self.settle_s = float(settle_s)
        if not 1 <= int(bit_depth) <= 16:
            raise ValueError("bit_depth must be 1..16")
        self._depth = int(bit_depth)
        self._presenter = presenter
        self._cv = threading.Condition()
        self._seq = 0
        self._confirmed = 0
        self.presented_count = 0

    def capabilities(self) -> ProjectorCaps:
        return ProjectorCaps.SHOW_IMAGE | ProjectorCaps.PRESENT_CONFIRM | ProjectorCaps.PRELOAD

    @property
    def resolution(self) -> tuple[int, int]:
        return self._res

    @property
    def bit_depth(self) -> int:
        return self._depth

    def info(self) -> DeviceInfo:
        return DeviceInfo(role=self.role, driver=self.driver, name=self.name,
                          model="HDMI second display", extra={"screen": self.screen,
                                                              "resolution": list(self._res)})

    def attach_presenter(self, presenter: Callable[[PresentRequest], None] | None) -> None:
        """Connect (or with ``None`` disconnect) the presenter, e.g. a projector window."""
        with self._cv:
            self._presenter = presenter

    @property
    def has_presenter(self) -> bool:
        return self._presenter is not None

    def confirm(self, seq: int) -> None:
        """Called by the presenter (any thread) once frame ``seq`` is on screen."""
        with self._cv:
            if seq > self._confirmed:
                self._confirmed = seq
            self._cv.notify_all()

    # -- hooks -------------------------------------------------------------------------
    def _do_open(self) -> None:
        pass

    def _do_release(self) -> None:
        pass

    def _present(self, image: np.ndarray | None, timeout_s: float) -> None:
        presenter = self._presenter
        if presenter is None:
            raise DeviceError(f"projector {self.name!r}: no presenter window attached "
                              f"(start the GUI or attach slgui.ui.projector_window)")
        with self._cv:
            self._seq += 1
            seq = self._seq
        presenter(PresentRequest(seq, image, *self._res))
        deadline = time.monotonic() + timeout_s
        with self._cv:
            while self._confirmed < seq:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise DeviceTimeout(f"projector {self.name!r}: frame {seq} not confirmed "
                                        f"as presented within {timeout_s:g} s")
                self._cv.wait(left)
        self.presented_count += 1
        if self.settle_s > 0:
            time.sleep(self.settle_s)

    def _do_show(self, image: np.ndarray, timeout_s: float) -> None:
        self._present(image, timeout_s)

    def _do_blank(self, timeout_s: float) -> None:
        if self._presenter is None:     # nothing is shown without a window: already dark
            return
        self._present(None, timeout_s)
