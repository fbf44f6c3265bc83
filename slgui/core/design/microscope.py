"""Microscope optics of the micro rig: de-magnification, resolution, magnification.

Thesis chapter 5:

* eq. 27 -- projector de-magnification ``m_p``: the DMD (pixels x pitch) imaged onto the
  part; the limiting axis decides (0.5 x 0.5 mm part, 768 x 10.8 um DMD side -> 16.6 X),
  giving the smallest labelling pixel ``pitch / m_p`` (0.65 um).
* eq. 32 -- diffraction-limited smallest resolvable feature ("circle of confusion")
  ``CoC = lambda / (2 NA)`` (450 nm, NA 0.42 -> 0.536 um).
* eq. 33 -- camera magnification for Nyquist sampling of that feature,
  ``m_c = nyquist * du_c / CoC`` (5.5 um pixels, two pixels per CoC -> 20.5 X).
* eq. 34 -- reverse-lens de-magnification ``m = f_F / f_B`` (45 mm tilt-shift front lens:
  2 X needs f_B = 22.5 mm; a 28 mm lens gives 1.6 X, a 25 mm lens 1.8 X).

Lengths in millimetres (wavelengths too: 450 nm = 450e-6 mm).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Demagnification", "projector_demagnification", "circle_of_confusion",
           "camera_magnification", "reverse_lens_demagnification", "reverse_lens_back_focal"]


def _pos(name: str, v: float) -> float:
    v = float(v)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    return v


@dataclass(frozen=True)
class Demagnification:
    """Result of eq. 27."""

    factor: float                  # m_p, object size = DMD size / m_p
    limiting_axis: str             # "h" or "v": the DMD side that just covers the part
    labelling_pixel_mm: float      # projector pixel pitch on the part
    projected_mm: tuple[float, float]  # projected image size (h, v) on the part


def projector_demagnification(part_h_mm: float, part_v_mm: float, pixels_h: int,
                              pixels_v: int, pitch_mm: float) -> Demagnification:
    """Eq. 27: de-magnification so the projected DMD image just covers the part.

    Each axis asks for ``m = pixels * pitch / part``; the smaller factor keeps the whole
    part lit (the DLP 5500 at 10.8 um on a 0.5 x 0.5 mm part: 16.6 X from its 768 rows).
    """
    pitch = _pos("DMD pixel pitch", pitch_mm)
    if int(pixels_h) <= 0 or int(pixels_v) <= 0:
        raise ValueError(f"DMD resolution must be positive, got {pixels_h}x{pixels_v}")
    mh = int(pixels_h) * pitch / _pos("part width", part_h_mm)
    mv = int(pixels_v) * pitch / _pos("part height", part_v_mm)
    m, axis = (mh, "h") if mh <= mv else (mv, "v")
    return Demagnification(factor=m, limiting_axis=axis, labelling_pixel_mm=pitch / m,
                           projected_mm=(int(pixels_h) * pitch / m, int(pixels_v) * pitch / m))


def circle_of_confusion(wavelength_mm: float, numerical_aperture: float) -> float:
    """Eq. 32: diffraction-limited smallest resolvable feature ``lambda / (2 NA)`` (mm)."""
    na = _pos("numerical aperture", numerical_aperture)
    if na >= 1.5:
        raise ValueError(f"numerical aperture {na} is not physical for a dry or oil objective")
    return _pos("wavelength", wavelength_mm) / (2 * na)


def camera_magnification(pixel_mm: float, coc_mm: float, nyquist: float = 2.0) -> float:
    """Eq. 33: magnification that samples the CoC with ``nyquist`` camera pixels."""
    return _pos("Nyquist factor", nyquist) * _pos("camera pixel size", pixel_mm) / _pos(
        "circle of confusion", coc_mm)


def reverse_lens_demagnification(front_focal_mm: float, back_focal_mm: float) -> float:
    """Eq. 34: ``m = f_F / f_B`` of a front lens coupled to a reversed back lens."""
    return _pos("front focal length", front_focal_mm) / _pos("back focal length", back_focal_mm)


def reverse_lens_back_focal(front_focal_mm: float, demagnification: float) -> float:
    """Eq. 34 solved for the reversed lens: ``f_B = f_F / m``."""
    return _pos("front focal length", front_focal_mm) / _pos("de-magnification",
                                                              demagnification)
