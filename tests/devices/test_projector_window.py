"""The HDMI projector window (Qt) with its Qt-free projector device: 1:1 pixels on the
chosen screen, confirmation after presentation, called from a worker thread."""
import os
import threading

if not os.environ.get("DISPLAY") and not os.environ.get("QT_QPA_PLATFORM"):
    os.environ["QT_QPA_PLATFORM"] = "offscreen"

import numpy as np
import pytest

from slgui.devices.presenter import PresenterProjector

pytestmark = pytest.mark.gui


@pytest.fixture
def window(qtbot):
    from slgui.ui.projector_window import ProjectorWindow

    win = ProjectorWindow(screen=0)
    qtbot.addWidget(win)
    win.show_on_screen()
    qtbot.waitExposed(win)
    return win


def _grab(win) -> np.ndarray:
    from PySide6.QtGui import QImage

    img = win.grab().toImage().convertToFormat(QImage.Format.Format_Grayscale8)
    w, h = img.width(), img.height()
    buf = np.frombuffer(img.constBits(), np.uint8, count=img.bytesPerLine() * h)
    return buf.reshape(h, img.bytesPerLine())[:, :w].copy()


def test_screens_and_device_size(window):
    from slgui.ui.projector_window import pick_screen, screens

    s = screens()
    assert s and s[0]["device_width"] > 0
    assert window.device_size() == (s[0]["device_width"], s[0]["device_height"])
    with pytest.raises(ValueError, match="does not exist"):
        pick_screen(99)
    with pytest.raises(ValueError, match="no screen named"):
        pick_screen("no-such-screen")


def test_show_from_a_worker_thread_is_confirmed_and_pixel_exact(window, qtbot):
    w, h = window.device_size()
    pj = PresenterProjector((w, h)).open()
    window.attach(pj)
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (h, w), dtype=np.uint8)
    img[::2, ::2] = 255                                   # 1-pixel structure: any resampling shows
    done, errors = threading.Event(), []

    def worker():
        try:
            pj.show(img, timeout_s=5.0)                   # blocks until the window confirms
        except Exception as e:                            # pragma: no cover - reported below
            errors.append(e)
        done.set()

    threading.Thread(target=worker, daemon=True).start()
    qtbot.waitUntil(done.is_set, timeout=10000)
    assert not errors, errors
    assert window.last_presented_seq == 1 and pj.presented_count == 1
    shot = _grab(window)
    assert shot.shape == (h, w)
    assert np.array_equal(shot, img)                       # exact 1:1 mapping, no DPI scaling

    done.clear()
    threading.Thread(target=lambda: (pj.blank(timeout_s=5.0), done.set()), daemon=True).start()
    qtbot.waitUntil(done.is_set, timeout=10000)
    assert not _grab(window).any()
    pj.close()


def test_smaller_image_is_drawn_unscaled_top_left(window, qtbot):
    from slgui.devices.presenter import PresentRequest

    w, h = window.device_size()
    img = np.full((10, 20), 200, np.uint8)
    confirmed = []
    window.confirm = confirmed.append
    window.request(PresentRequest(1, img, 20, 10))
    qtbot.waitUntil(lambda: confirmed == [1], timeout=5000)
    shot = _grab(window)
    assert (shot[:10, :20] == 200).all() and not shot[10:, :].any() and not shot[:, 20:].any()


def test_to_qimage_dtypes():
    from slgui.ui.projector_window import to_qimage

    assert to_qimage(np.zeros((3, 4), np.uint16)).width() == 4
    with pytest.raises(ValueError, match="grey images"):
        to_qimage(np.zeros((3, 4, 3), np.uint8))
    with pytest.raises(ValueError, match="uint8/uint16"):
        to_qimage(np.zeros((3, 4), np.float32))


_DPI_SCRIPT = r"""
import sys, numpy as np
from PySide6.QtWidgets import QApplication
from PySide6.QtGui import QImage
from slgui.ui.projector_window import ProjectorWindow
from slgui.devices.presenter import PresentRequest
app = QApplication(sys.argv)
win = ProjectorWindow(screen=0)
win.show_on_screen()
for _ in range(20):
    app.processEvents()
w, h = win.device_size()
img = np.random.default_rng(0).integers(0, 256, (h, w), dtype=np.uint8)
got = []
win.confirm = got.append
win.request(PresentRequest(1, img, w, h))
for _ in range(200):
    app.processEvents()
    if got:
        break
shot = win.grab().toImage().convertToFormat(QImage.Format.Format_Grayscale8)
a = np.frombuffer(shot.constBits(), np.uint8, count=shot.bytesPerLine() * shot.height())
a = a.reshape(shot.height(), shot.bytesPerLine())[:, :shot.width()]
ok = bool(got) and a.shape == img.shape and np.array_equal(a, img) and w > win.width()
print("OK" if ok else f"FAIL dpr={win.devicePixelRatioF()} dev={w}x{h} shot={a.shape} got={got}")
"""


@pytest.mark.parametrize("scale", ["2", "1.5"])
def test_one_to_one_device_pixels_under_dpi_scaling(scale):
    """With Qt scaling the screen (QT_SCALE_FACTOR), patterns still map 1:1 to device pixels."""
    import subprocess
    import sys

    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen", "QT_SCALE_FACTOR": scale}
    r = subprocess.run([sys.executable, "-c", _DPI_SCRIPT], env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.stdout.strip().endswith("OK"), r.stdout + r.stderr
