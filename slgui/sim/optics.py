"""Defocus, diffraction and depth of field of the twin's lenses (thesis 5.2.3, eq. 32).

Each device (camera, projector) has a :class:`FocusModel`: an object-side numerical
aperture, a wavelength, and a focal plane given in the device frame (distance along the
optical axis plus a normal, so a Scheimpflug-tilted plane is just a tilted normal). The
blur of a point at signed distance ``delta`` (along its ray) from the focal plane is a
Gaussian whose object-space sigma combines

* diffraction: the Airy core approximated by ``sigma = 0.42 * CoC`` with the thesis'
  smallest resolvable feature ``CoC = lambda / (2 NA)`` (eq. 32), i.e. ``0.21 lambda/NA``;
* geometric defocus: the blur disc of diameter ``2 |delta| tan(asin NA)``, whose Gaussian
  equivalent has ``sigma = diameter / 4`` (uniform disc of radius r: sigma = r / 2);

in quadrature, then converts it to pixels with the pixel footprint ``Z / f_px``.

Depth-dependent blur of an image is rendered by :func:`variable_blur`: the image is
blurred at a few sigma levels spaced by a fixed ratio and every pixel interpolates
between the two levels bracketing its own sigma (a "gather" approximation of a spatially
varying PSF, exact where the depth is locally constant).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

__all__ = ["diffraction_coc", "airy_sigma", "blur_sigma_object", "depth_of_field",
           "FocusModel", "gaussian_blur", "blur_levels", "variable_blur"]

AIRY_TO_GAUSS = 0.42     # Gaussian sigma of the Airy core, in units of lambda / (2 NA)


def diffraction_coc(wavelength_mm: float, na: float) -> float:
    """Smallest resolvable feature / circle of confusion ``lambda / (2 NA)`` (eq. 32)."""
    if not na > 0:
        raise ValueError(f"numerical aperture must be > 0, got {na}")
    return wavelength_mm / (2.0 * na)


def airy_sigma(wavelength_mm: float, na: float) -> float:
    """Gaussian sigma (mm, object space) of the diffraction-limited spot (from eq. 32)."""
    return AIRY_TO_GAUSS * diffraction_coc(wavelength_mm, na)


def blur_sigma_object(delta_mm, na: float, wavelength_mm: float) -> np.ndarray:
    """Object-space Gaussian sigma (mm) at defocus ``delta`` (mm): diffraction (eq. 32)
    and geometric blur disc ``2 |delta| tan(asin NA)`` in quadrature."""
    geo = 2.0 * np.abs(delta_mm) * math.tan(math.asin(min(na, 0.999999))) / 4.0
    return np.sqrt(airy_sigma(wavelength_mm, na) ** 2 + geo * geo)


def depth_of_field(wavelength_mm: float, na: float, pixel_mm_object: float) -> float:
    """Total depth of field ``lambda / NA^2 + e / NA`` (wave + geometric term, with the
    pixel footprint ``e`` in object space); for reporting the twin's numbers."""
    return wavelength_mm / na ** 2 + pixel_mm_object / na


@dataclass(frozen=True)
class FocusModel:
    """Focus of one device. ``distance``: where the focal plane meets the optical axis (mm,
    device frame); ``normal``: the focal plane normal in the device frame (``(0, 0, 1)`` =
    perpendicular to the axis; tilted = Scheimpflug). ``enabled=False`` keeps everything
    in focus (no defocus blur; diffraction blur too is off then)."""

    na: float
    distance: float
    wavelength: float = 550e-6
    normal: tuple = (0.0, 0.0, 1.0)
    enabled: bool = True

    def __post_init__(self):
        if not 0 < self.na < 1:
            raise ValueError(f"numerical aperture must be within (0, 1), got {self.na}")
        if not self.distance > 0:
            raise ValueError(f"focus distance must be > 0 mm, got {self.distance}")
        if not self.wavelength > 0:
            raise ValueError("wavelength must be > 0")
        n = np.asarray(self.normal, float)
        if n.shape != (3,) or not np.linalg.norm(n) > 0 or n[2] <= 0:
            raise ValueError("focal plane normal must be a 3-vector facing the device (+z)")
        object.__setattr__(self, "normal", tuple(n / np.linalg.norm(n)))

    @classmethod
    def tilted(cls, na, distance, tilt_deg=(0.0, 0.0), **kw) -> "FocusModel":
        """Focal plane tilted by ``(about x, about y)`` degrees from perpendicular."""
        ax, ay = (math.radians(a) for a in tilt_deg)
        n = np.array([math.sin(ay) * math.cos(ax), -math.sin(ax), math.cos(ax) * math.cos(ay)])
        return cls(na=na, distance=distance, normal=tuple(n), **kw)

    def with_(self, **kw) -> "FocusModel":
        return replace(self, **kw)

    @property
    def dof_mm(self) -> float:
        return self.wavelength / self.na ** 2

    def defocus_terms(self, X_dev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(delta0, k)`` per point: signed distance along the ray to the nominal focal
        plane, and its change per mm of focus offset (``delta = delta0 - offset * k``)."""
        n = np.asarray(self.normal)
        rn = np.sqrt(np.einsum("ij,ij->i", X_dev, X_dev))
        with np.errstate(divide="ignore", invalid="ignore"):
            cos_ray = (X_dev @ n) / rn          # n . unit ray
            delta0 = (X_dev @ n - self.distance * n[2]) / cos_ray
            k = n[2] / cos_ray
        return delta0, k

    def sigma_px(self, delta: np.ndarray, px_scale: np.ndarray) -> np.ndarray:
        """Blur sigma in pixels; ``px_scale`` = pixels per mm at the point (f_px / Z)."""
        if not self.enabled:
            return np.zeros(np.shape(delta), np.float32)
        return (blur_sigma_object(delta, self.na, self.wavelength) * px_scale).astype(np.float32)


# -- blurs ------------------------------------------------------------------------------
def gaussian_blur(img: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur of a float32 image; large sigmas go through a pyramid (downsample,
    blur, upsample) so the cost does not grow with sigma."""
    if sigma <= 0.05:
        return img
    if sigma <= 6.0:
        return cv2.GaussianBlur(img, (0, 0), sigma, borderType=cv2.BORDER_REPLICATE)
    k = int(math.floor(math.log2(sigma / 3.0)))
    f = 2 ** k
    h, w = img.shape
    hs, ws = max(1, h // f), max(1, w // f)
    small = cv2.resize(img, (ws, hs), interpolation=cv2.INTER_AREA)
    # the box-downsample already blurs by ~f/sqrt(12) (in full-res pixels)
    s_small = math.sqrt(max(sigma ** 2 - (f * f) / 12.0, 0.0)) / f
    small = cv2.GaussianBlur(small, (0, 0), max(s_small, 0.3), borderType=cv2.BORDER_REPLICATE)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)


def blur_levels(sig_min: float, sig_max: float, ratio: float = 1.3, floor: float = 0.3) -> np.ndarray:
    """Sigma levels covering ``[sig_min, sig_max]``: 0 (sharp), then geometric steps."""
    lo = max(float(sig_min), 0.0)
    hi = max(float(sig_max), lo)
    if hi - lo < 0.05:
        return np.array([0.5 * (lo + hi)])
    levels = [lo]
    s = max(lo, floor)
    if s > lo:
        levels.append(s)
    while s < hi:
        s = s * ratio
        levels.append(s)
    return np.unique(np.asarray(levels, float))


def level_index(sigma: np.ndarray, levels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower bracketing level index (int16) and interpolation fraction (float32)."""
    if len(levels) == 1:
        return (np.zeros(np.shape(sigma), np.int16), np.zeros(np.shape(sigma), np.float32))
    i = np.clip(np.searchsorted(levels, sigma, side="right") - 1, 0, len(levels) - 2)
    lo, hi = levels[i], levels[i + 1]
    f = np.clip((sigma - lo) / (hi - lo), 0.0, 1.0)
    return i.astype(np.int16), f.astype(np.float32)


def variable_blur(img: np.ndarray, sigma_map: np.ndarray, ratio: float = 1.3) -> np.ndarray:
    """Blur ``img`` with a per-pixel Gaussian sigma (pixels) by interpolating between
    uniformly blurred levels."""
    img = np.ascontiguousarray(img, np.float32)
    finite = sigma_map[np.isfinite(sigma_map)]
    if finite.size == 0:
        return img
    levels = blur_levels(float(finite.min()), float(finite.max()), ratio)
    if len(levels) == 1:
        return gaussian_blur(img, float(levels[0]))
    idx, frac = level_index(np.nan_to_num(sigma_map, nan=float(levels[0])), levels)
    out = np.zeros_like(img)
    cache: dict[int, np.ndarray] = {}

    def level(k):
        if k not in cache:
            cache[k] = gaussian_blur(img, float(levels[k]))
        return cache[k]

    for k in range(len(levels) - 1):
        m0 = idx == k
        if not m0.any():
            continue
        f = frac[m0]
        out[m0] = (1 - f) * level(k)[m0] + f * level(k + 1)[m0]
        cache.pop(k - 1, None)
    return out
