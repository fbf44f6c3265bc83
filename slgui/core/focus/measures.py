"""Per-pixel focus measures computed with box filters (thesis 5.4, Appendix A).

The thesis selects the *normalised grey-level local variance* (Liu et al. 2007 found it the
best measure for non-fluorescence microscopy) and also uses it to find the tilt of the
focus plane (thesis 5.3, Scheimpflug correction). Tenengrad and the (sum-)modified
Laplacian are provided for comparison. Every window sum is a normalised
``cv2.boxFilter`` (running sums), so the cost per pixel does not depend on the window.

All measures take a 2-D grey image (any numeric dtype; colour must be converted by the
caller, see :func:`to_grey`) and return a float32 map of the same shape, larger = sharper.
"""
from __future__ import annotations

import cv2
import numba as nb
import numpy as np

__all__ = ["MEASURES", "focus_measure", "normalized_variance", "tenengrad",
           "modified_laplacian", "to_grey", "check_window"]


def check_window(window: int) -> int:
    w = int(window)
    if w != window or w < 3 or w % 2 == 0:
        raise ValueError(f"focus window must be an odd integer >= 3, got {window!r}")
    return w


def to_grey(image: np.ndarray) -> np.ndarray:
    """Grey float32 image from a ``(H, W)`` or ``(H, W, 3|4)`` array (BT.601 weights, BGR order)."""
    a = np.asarray(image)
    if a.ndim == 2:
        return a.astype(np.float32, copy=False)
    if a.ndim == 3 and a.shape[2] in (3, 4):
        f = a[..., :3].astype(np.float32, copy=False)
        return cv2.cvtColor(np.ascontiguousarray(f), cv2.COLOR_BGR2GRAY)
    if a.ndim == 3 and a.shape[2] == 1:
        return a[..., 0].astype(np.float32, copy=False)
    raise ValueError(f"image must be (H, W) or (H, W, 3), got shape {a.shape}")


def _box(a: np.ndarray, w: int) -> np.ndarray:
    return cv2.boxFilter(a, cv2.CV_32F, (w, w), normalize=True, borderType=cv2.BORDER_REFLECT)


@nb.njit(parallel=True, cache=True)
def _ratio(var_m2, m, c, floor, out):  # pragma: no cover - numba
    """``max(m2 - m^2, 0) / max(m + c, floor)`` (``m``, ``m2``: box moments of I - c)."""
    H, W = m.shape
    for y in nb.prange(H):
        for x in range(W):
            mu = m[y, x]
            v = var_m2[y, x] - mu * mu
            if v < 0.0:
                v = 0.0
            d = mu + c
            out[y, x] = v / (d if d > floor else floor)


def normalized_variance(image: np.ndarray, window: int = 9, eps: float = 1e-3) -> np.ndarray:
    """Normalised grey-level local variance ``var_w(I) / mean_w(I)`` (Groen; Liu et al. 2007).

    Dividing by the local mean makes the measure independent of the illumination level,
    which changes between focus slices (and between pattern frames). The window moments
    come from ``cv2.boxFilter`` / ``cv2.sqrBoxFilter`` of the image minus its mean (no
    float32 cancellation for 16-bit data).
    """
    w = check_window(window)
    g = _as_grey2d(image)
    c = float(g.mean())
    gc = g - np.float32(c)
    m = _box(gc, w)
    m2 = cv2.sqrBoxFilter(gc, cv2.CV_32F, (w, w), normalize=True, borderType=cv2.BORDER_REFLECT)
    floor = max(float(np.abs(g).max()), 1.0) * eps
    out = np.empty(g.shape, np.float32)
    _ratio(m2, m, np.float32(c), np.float32(floor), out)
    return out


def tenengrad(image: np.ndarray, window: int = 9) -> np.ndarray:
    """Tenengrad: window mean of the squared Sobel gradient magnitude ``Gx^2 + Gy^2``."""
    w = check_window(window)
    g = _as_grey2d(image)
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3, borderType=cv2.BORDER_REFLECT)
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3, borderType=cv2.BORDER_REFLECT)
    return _box(gx * gx + gy * gy, w)


_ML_X = np.array([[-1.0, 2.0, -1.0]], dtype=np.float32)


def modified_laplacian(image: np.ndarray, window: int = 9) -> np.ndarray:
    """Sum-modified Laplacian (Nayar): window mean of ``|d2I/dx2| + |d2I/dy2|``."""
    w = check_window(window)
    g = _as_grey2d(image)
    lx = cv2.filter2D(g, cv2.CV_32F, _ML_X, borderType=cv2.BORDER_REFLECT)
    ly = cv2.filter2D(g, cv2.CV_32F, _ML_X.T, borderType=cv2.BORDER_REFLECT)
    return _box(np.abs(lx) + np.abs(ly), w)


MEASURES = {
    "nglv": normalized_variance,
    "tenengrad": tenengrad,
    "laplacian": modified_laplacian,
}


def focus_measure(image: np.ndarray, measure: str = "nglv", window: int = 9) -> np.ndarray:
    """Dispatch by name: ``nglv`` (default), ``tenengrad`` or ``laplacian``."""
    try:
        fn = MEASURES[measure]
    except KeyError:
        raise ValueError(f"unknown focus measure {measure!r} (use one of {sorted(MEASURES)})") from None
    return fn(image, window=window)


def _as_grey2d(image: np.ndarray) -> np.ndarray:
    g = to_grey(image)
    if g.size == 0:
        raise ValueError("focus measure of an empty image")
    return np.ascontiguousarray(g)
