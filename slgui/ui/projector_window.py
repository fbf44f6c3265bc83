"""Frameless full-screen projector window for HDMI-driven projectors (Qt side).

Pairs with the Qt-free :class:`slgui.devices.presenter.PresenterProjector`:

    win = ProjectorWindow(screen=1)           # the projector's screen (index or name)
    win.attach(projector)                     # projector.show() now presents here
    win.show_on_screen()

Pixel mapping is exact 1:1 in *device* pixels: the image is wrapped in a QImage whose
device-pixel ratio equals the screen's, so Qt's DPI scaling never resamples a pattern,
and it is drawn unscaled at the top-left corner (any uncovered area stays black).
:meth:`device_size` tells the device-pixel size of the screen so a mismatch with the
projector resolution is visible (``geometry_matches``).

Thread model: ``request`` may be called from any thread (the engine's worker); it emits a
queued signal, the GUI thread stores the frame and repaints, and after the paint has been
flushed to the window system a zero-delay timer calls ``confirm(seq)``. Qt cannot see the
projector's light output: add the projector's input latency as the device's ``settle_s``.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
from PySide6.QtCore import QObject, QRect, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QGuiApplication, QImage, QPainter
from PySide6.QtWidgets import QWidget

from ..devices.presenter import PresenterProjector, PresentRequest

__all__ = ["ProjectorWindow", "screens", "pick_screen", "to_qimage"]


def screens() -> list[dict]:
    """Connected screens: index, name, geometry (logical), device pixel ratio, device size."""
    out = []
    for i, s in enumerate(QGuiApplication.screens()):
        g = s.geometry()
        dpr = s.devicePixelRatio()
        out.append({"index": i, "name": s.name(), "x": g.x(), "y": g.y(),
                    "width": g.width(), "height": g.height(), "dpr": dpr,
                    "device_width": round(g.width() * dpr), "device_height": round(g.height() * dpr)})
    return out


def pick_screen(screen: int | str | None):
    """A QScreen by index or name; ``None`` = the last screen (usually the projector)."""
    all_screens = QGuiApplication.screens()
    if not all_screens:
        raise ValueError("no screens available")
    if screen is None:
        return all_screens[-1]
    if isinstance(screen, int) or (isinstance(screen, str) and screen.isdigit()):
        i = int(screen)
        if not 0 <= i < len(all_screens):
            raise ValueError(f"screen {i} does not exist ({len(all_screens)} screens)")
        return all_screens[i]
    for s in all_screens:
        if s.name() == screen:
            return s
    raise ValueError(f"no screen named {screen!r} (have {[s.name() for s in all_screens]})")


def to_qimage(image: np.ndarray) -> QImage:
    """Grey ``(H, W)`` uint8/uint16 -> Grayscale8 QImage (16-bit shifted to 8); owns its data."""
    a = np.asarray(image)
    if a.ndim != 2:
        raise ValueError(f"projector frames are (H, W) grey images, got shape {a.shape}")
    if a.dtype == np.uint16:
        a = (a >> 8).astype(np.uint8)
    elif a.dtype == np.bool_:
        a = a.astype(np.uint8) * 255
    elif a.dtype != np.uint8:
        raise ValueError(f"projector frames must be uint8/uint16, got {a.dtype}")
    a = np.ascontiguousarray(a)
    h, w = a.shape
    q = QImage(a.data, w, h, a.strides[0], QImage.Format.Format_Grayscale8)
    return q.copy()    # detach from the numpy buffer


class _Bridge(QObject):
    requested = Signal(object)


class ProjectorWindow(QWidget):
    """Shows one projector frame at a time, exactly 1:1 in device pixels."""

    def __init__(self, screen: int | str | None = None,
                 confirm: Callable[[int], None] | None = None, parent=None):
        super().__init__(parent, Qt.WindowType.FramelessWindowHint |
                         Qt.WindowType.WindowStaysOnTopHint | Qt.WindowType.Window)
        self.setWindowTitle("slgui projector")
        self.setCursor(Qt.CursorShape.BlankCursor)
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent, True)
        self.setAttribute(Qt.WidgetAttribute.WA_NoSystemBackground, True)
        self._screen_choice = screen
        self._image: QImage | None = None
        self._pending_seq = 0
        self.last_presented_seq = 0
        self.presented = 0
        self.confirm = confirm
        self._bridge = _Bridge()
        self._bridge.requested.connect(self._on_request, Qt.ConnectionType.QueuedConnection)

    # -- wiring --------------------------------------------------------------------------
    def attach(self, projector: PresenterProjector) -> None:
        """Make ``projector.show()`` present in this window and wait for its confirmation."""
        self.confirm = projector.confirm
        projector.attach_presenter(self.request)

    def request(self, req: PresentRequest) -> None:
        """Thread-safe: queue a frame for presentation (called by the projector device)."""
        self._bridge.requested.emit(req)

    # -- geometry ------------------------------------------------------------------------
    def target_screen(self):
        return pick_screen(self._screen_choice)

    def device_size(self) -> tuple[int, int]:
        """``(width, height)`` of the target screen in device pixels."""
        s = self.target_screen()
        g = s.geometry()
        dpr = s.devicePixelRatio()
        return round(g.width() * dpr), round(g.height() * dpr)

    def geometry_matches(self, resolution: tuple[int, int]) -> bool:
        return tuple(resolution) == self.device_size()

    def show_on_screen(self) -> None:
        """Frameless full screen on the chosen screen."""
        s = self.target_screen()
        self.setScreen(s)
        self.setGeometry(s.geometry())
        self.showFullScreen()

    # -- presentation ----------------------------------------------------------------------
    def _on_request(self, req: PresentRequest) -> None:
        if req.image is None:
            self._image = None
        else:
            q = to_qimage(req.image)
            q.setDevicePixelRatio(self.devicePixelRatioF())   # 1 image px = 1 device px
            self._image = q
        self._pending_seq = req.seq
        self.repaint()      # synchronous paint + flush to the window system

    def paintEvent(self, event) -> None:
        p = QPainter(self)
        p.fillRect(QRect(0, 0, self.width(), self.height()), QColor(0, 0, 0))
        if self._image is not None:
            p.drawImage(0, 0, self._image)
        p.end()
        if self._pending_seq > self.last_presented_seq:
            seq = self._pending_seq
            QTimer.singleShot(0, lambda s=seq: self._confirm(s))

    def _confirm(self, seq: int) -> None:
        if seq <= self.last_presented_seq:
            return
        self.last_presented_seq = seq
        self.presented += 1
        if self.confirm is not None:
            self.confirm(seq)
