"""Preview numbers (Qt-free): ROI statistics, saturation overlay, auto levels."""
import numpy as np
import pytest

from slgui.ui.image_stats import auto_levels, roi_stats, saturation_level, saturation_mask


def test_roi_stats_and_clipping():
    img = np.arange(100, dtype=np.uint16).reshape(10, 10)
    s = roi_stats(img, 2, 3, 4, 2, sat_level=44)
    patch = img[3:5, 2:6].astype(float)
    assert (s.mean, s.min, s.max) == (patch.mean(), patch.min(), patch.max())
    assert s.std == pytest.approx(patch.std()) and s.saturated == 2
    clipped = roi_stats(img, 8, 8, 10, 10, sat_level=99)
    assert (clipped.width, clipped.height, clipped.saturated) == (2, 2, 1)
    assert "mean" in clipped.text()
    with pytest.raises(ValueError, match="outside"):
        roi_stats(img, 20, 20, 5, 5, sat_level=1)


def test_saturation_mask_marks_only_saturated_pixels():
    img = np.zeros((4, 5), np.uint8)
    img[1, 2] = 255
    lvl = saturation_level(8)
    assert lvl == 255
    m = saturation_mask(img, lvl)
    assert m.dtype == np.uint8 and m.shape == (4, 5)
    assert m[1, 2] == 1 and m.sum() == 1
    assert saturation_level(12, 0.98) == pytest.approx(0.98 * 4095)
    with pytest.raises(ValueError):
        saturation_level(0)


def test_auto_levels():
    img = np.linspace(0, 4095, 2048 * 2048).reshape(2048, 2048)
    lo, hi = auto_levels(img)
    assert 0 <= lo < 50 and 4040 < hi <= 4095
    assert auto_levels(np.full((5, 5), 7.0)) == (7.0, 8.0)
