"""The screenshot script renders every view, panel and wizard page to PNG files."""
from __future__ import annotations

import numpy as np
from PySide6.QtGui import QImage

from slgui.ui.screenshots import take_screenshots

from .conftest import small_profile


def _pixels(path) -> np.ndarray:
    img = QImage(str(path)).convertToFormat(QImage.Format.Format_RGB888)
    a = np.frombuffer(img.constBits(), np.uint8, img.sizeInBytes())
    return a.reshape(img.height(), img.bytesPerLine())[:, :img.width() * 3].reshape(
        img.height(), img.width(), 3)


def test_screenshots_cover_the_application(qapp, tmp_path):
    files = take_screenshots(tmp_path, profile=small_profile("macro"), size=(1500, 900),
                             log=lambda *_a: None)
    names = {p.stem for p in files}
    for n in ("main_window_live", "main_window_3d", "main_window_maps", "viewer_3d",
              "viewer_3d_error", "panel_rig", "panel_scan", "panel_projector", "panel_log",
              "docs_browser"):
        assert n in names, n
    assert (tmp_path / "index.txt").read_text().split() == [p.name for p in files]
    for p in files:
        a = _pixels(p)
        assert a.shape[0] > 50 and a.shape[1] > 100 and a.std() > 3, p.name   # not blank
    v = _pixels(tmp_path / "viewer_3d.png")
    # the OpenGL view itself was captured (colour-mapped points, not an empty grey box)
    sat = v.max(axis=2).astype(int) - v.min(axis=2)
    assert (sat > 60).mean() > 0.01
