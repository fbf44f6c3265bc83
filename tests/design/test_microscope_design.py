"""Thesis eqs. 27, 32, 33, 34 (microscope optics) and 28-31 (camera selection)."""
import pytest

from slgui.core.design import (CameraSpec, camera_error, camera_magnification,
                               circle_of_confusion, projector_demagnification, rank_cameras,
                               reverse_lens_back_focal, reverse_lens_demagnification)


def test_projector_demagnification_eq27():
    d = projector_demagnification(0.5, 0.5, 1024, 768, 0.0108)
    assert d.factor == pytest.approx(16.6, abs=0.05)          # thesis: 16.6 X
    assert d.limiting_axis == "v"
    assert d.labelling_pixel_mm * 1e3 == pytest.approx(0.65, abs=0.005)  # 0.65 um
    assert min(d.projected_mm) == pytest.approx(0.5)
    assert max(d.projected_mm) >= 0.5


def test_circle_of_confusion_and_camera_magnification_eqs32_33():
    coc = circle_of_confusion(450e-6, 0.42)
    assert coc * 1e3 == pytest.approx(0.536, abs=0.0005)       # thesis: 0.536 um
    assert camera_magnification(0.0055, coc) == pytest.approx(20.5, abs=0.05)  # 20.5 X
    assert circle_of_confusion(750e-6, 0.42) > coc             # longer wavelength, coarser
    with pytest.raises(ValueError, match="numerical aperture"):
        circle_of_confusion(450e-6, 0.0)


def test_reverse_lens_eq34():
    assert reverse_lens_back_focal(45.0, 2.0) == pytest.approx(22.5)   # thesis: 22.5 mm
    assert reverse_lens_demagnification(45.0, 28.0) == pytest.approx(1.6, abs=0.01)
    assert reverse_lens_demagnification(45.0, 25.0) == pytest.approx(1.8)
    with pytest.raises(ValueError, match="back focal"):
        reverse_lens_demagnification(45.0, -1)


def test_camera_selection_eqs28_31():
    # Adimec Q-4A180 datasheet figures (Table 14): 13.5 ke- full well, 13 e- read noise,
    # 10-bit ADC, 40 % QE; no dark noise figure survives in the text.
    adimec = CameraSpec("Adimec Q-4A180", 13500, 0.0, 13.0, 10, 0.40)
    e = camera_error(adimec, 256)
    assert e.e_cmin == pytest.approx(13487 / 1024)
    assert e.e_cmax_per_level == pytest.approx(13487 / 256)
    assert e.eps_max == pytest.approx(13 / (13487 / 256))
    assert e.eps_max_lambda == pytest.approx(e.eps_max / 0.40)
    noisy = CameraSpec("noisy", 10000, 20.0, 30.0, 12, 0.40)
    ranked = rank_cameras([noisy, adimec])
    assert [r.name for r in ranked] == ["Adimec Q-4A180", "noisy"]
    with pytest.raises(ValueError, match="full well"):
        CameraSpec("bad", 10, 5, 6, 8, 0.5)
    with pytest.raises(ValueError, match="no cameras"):
        rank_cameras([])
