"""Alignment of focus slices (thesis 5.5: camera noise and system vibration, Appendix A).

Between focus levels the image moves (vibration jitter of a few pixels, thesis figs 76/83;
hand-held stacks) and its scale changes (focus breathing). Each slice is registered to its
neighbour with OpenCV's ECC maximisation (``cv2.findTransformECC``, invariant to gain and
offset changes between slices), coarse-to-fine, and the pairwise warps are chained to a
reference slice (the middle one by default), so every pair compared is only one focus
step apart.

Motion models: ``translation``, ``scale`` (translation + isotropic scale: the thesis'
case; ECC has no such model, so an affine ECC estimate is projected onto it and the
translation re-estimated), ``euclidean``, ``affine``, ``homography``.

Warps follow ECC's convention: ``W_k`` maps reference pixel coordinates to slice-k pixel
coordinates, i.e. ``aligned_k(x) = I_k(W_k x)`` (``cv2.warpPerspective`` with
``WARP_INVERSE_MAP``).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .fuse import as_stack
from .measures import to_grey

__all__ = ["MOTIONS", "AlignedStack", "estimate_warp", "align_stack", "apply_warp",
           "match_photometry"]

MOTIONS = ("translation", "scale", "euclidean", "affine", "homography")
_ECC_MODE = {"translation": cv2.MOTION_TRANSLATION, "euclidean": cv2.MOTION_EUCLIDEAN,
             "affine": cv2.MOTION_AFFINE, "homography": cv2.MOTION_HOMOGRAPHY,
             "scale": cv2.MOTION_AFFINE}


@dataclass(frozen=True, eq=False)
class AlignedStack:
    """Aligned slices ``(K, H, W[, C])``, the 3x3 warps (reference -> slice), coverage masks."""

    images: np.ndarray
    warps: np.ndarray
    valid: np.ndarray
    reference: int
    motion: str

    @property
    def common_valid(self) -> np.ndarray:
        """Pixels covered by every slice."""
        return self.valid.all(axis=0)


def _prep(img: np.ndarray) -> np.ndarray:
    g = to_grey(img)
    lo, hi = float(g.min()), float(g.max())
    return ((g - lo) / (hi - lo if hi > lo else 1.0)).astype(np.float32)


def _pyramid(g: np.ndarray, min_size: int) -> list[np.ndarray]:
    levels = [g]
    while min(levels[-1].shape) // 2 >= min_size:
        levels.append(cv2.pyrDown(levels[-1]))
    return levels[::-1]


def _project_scale(M: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Nearest translation + isotropic scale warp to an affine one (about the image centre)."""
    A, t = M[:2, :2], M[:2, 2]
    s = 0.5 * (A[0, 0] + A[1, 1])
    c = np.array([(shape[1] - 1) / 2.0, (shape[0] - 1) / 2.0])
    t2 = A @ c + t - s * c
    out = np.eye(3)
    out[0, 0] = out[1, 1] = s
    out[:2, 2] = t2
    return out


def _ecc(tmpl, img, mode, W0, iterations, eps, gauss, mask=None):
    W = (W0[:2] if mode != cv2.MOTION_HOMOGRAPHY else W0).astype(np.float32)
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, iterations, eps)
    try:
        _, W = cv2.findTransformECC(tmpl, img, W, mode, crit, mask, gauss)
    except cv2.error as e:
        raise ValueError(f"slice alignment did not converge (ECC): {str(e).splitlines()[-1]}") from None
    out = np.eye(3)
    out[: W.shape[0]] = W
    return out


def estimate_warp(reference: np.ndarray, image: np.ndarray, motion: str = "scale",
                  max_size: int = 1024, min_size: int = 96, iterations: int = 100,
                  eps: float = 1e-6, init: np.ndarray | None = None) -> np.ndarray:
    """3x3 warp ``W`` with ``image(W x) ~ reference(x)``, coarse-to-fine ECC.

    ``max_size`` caps the resolution used (the warp is scaled back to full resolution).
    """
    if motion not in MOTIONS:
        raise ValueError(f"unknown motion {motion!r} (use one of {MOTIONS})")
    a, b = np.asarray(reference), np.asarray(image)
    if a.shape[:2] != b.shape[:2]:
        raise ValueError(f"cannot align images of different sizes {a.shape[:2]} and {b.shape[:2]}")
    ga, gb = _prep(a), _prep(b)
    f = 1.0
    while max(ga.shape) > max_size:
        ga, gb = cv2.pyrDown(ga), cv2.pyrDown(gb)
        f *= 2.0
    pa, pb = _pyramid(ga, min_size), _pyramid(gb, min_size)
    n = len(pa)
    # S maps full-resolution coordinates to level coordinates.
    W = np.eye(3) if init is None else np.asarray(init, np.float64)
    mode = _ECC_MODE[motion]
    for lvl, (ta, tb) in enumerate(zip(pa, pb)):
        scale = f * 2.0 ** (n - 1 - lvl)
        S = np.diag([1.0 / scale, 1.0 / scale, 1.0])
        Wl = S @ W @ np.linalg.inv(S)
        gauss = 5 if lvl < n - 1 else 3
        Wl = _ecc(ta, tb, mode, Wl, iterations, eps, gauss)
        if motion == "scale":
            Wl = _project_scale(Wl, ta.shape)
            warped = cv2.warpPerspective(tb, Wl, ta.shape[::-1], borderMode=cv2.BORDER_REFLECT,
                                         flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
            # only where the warped slice has real data (a border would bias the shift)
            inside = cv2.warpPerspective(np.ones(tb.shape, np.uint8), Wl, ta.shape[::-1],
                                         flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP)
            inside = cv2.erode(inside, np.ones((5, 5), np.uint8))
            Wt = _ecc(ta, warped, cv2.MOTION_TRANSLATION, np.eye(3), iterations, eps, gauss,
                      inside if inside.any() else None)
            Wl = Wl @ Wt
        W = np.linalg.inv(S) @ Wl @ S
    return W


def apply_warp(image: np.ndarray, W: np.ndarray, border: int = cv2.BORDER_REPLICATE) -> np.ndarray:
    """``out(x) = image(W x)`` (bilinear), same size as ``image``."""
    img = np.asarray(image)
    h, w = img.shape[:2]
    return cv2.warpPerspective(img, np.asarray(W, np.float64), (w, h),
                               flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=border)


def _coverage(W: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    ones = np.ones(shape, np.uint8)
    m = cv2.warpPerspective(ones, W, shape[::-1], flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP,
                            borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    return m.astype(bool)


def match_photometry(images: np.ndarray, valid: np.ndarray, reference: int,
                     fit_size: int = 96) -> np.ndarray:
    """Per slice and channel, fit ``gain * I + offset`` to the reference slice and apply it
    (auto-exposure / white-balance changes between slices).

    The fit uses strongly downsampled images (longest side ``fit_size``) over the area both
    slices cover, so the slices' different sharpness does not bias the gain.
    """
    st = np.asarray(images)
    K, H, W = st.shape[:3]
    chans = st.shape[3] if st.ndim == 4 else 1
    f = max(H, W) / float(fit_size)
    size = (max(4, int(round(W / f))), max(4, int(round(H / f))))

    def small(a):
        return cv2.resize(a.reshape(H, W, chans).astype(np.float32), size,
                          interpolation=cv2.INTER_AREA).reshape(size[1], size[0], chans)

    def small_mask(m):
        return cv2.resize(m.astype(np.float32), size, interpolation=cv2.INTER_AREA) > 0.999

    ref = small(st[reference])
    out = np.empty(st.shape, np.float32)
    for k in range(K):
        img = st[k].reshape(H, W, chans).astype(np.float32)
        m = small_mask(valid[k] & valid[reference])
        if k != reference and m.sum() >= 16:
            sm = small(st[k])
            for c in range(chans):
                a = sm[..., c][m].astype(np.float64)
                b = ref[..., c][m].astype(np.float64)
                va = a.var()
                if va > 1e-12:
                    g = np.cov(a, b, bias=True)[0, 1] / va
                    o = b.mean() - g * a.mean()
                    img[..., c] = img[..., c] * g + o
        out[k] = img.reshape(st.shape[1:])
    if st.dtype.kind in "ui":
        info = np.iinfo(st.dtype)
        return np.clip(np.rint(out), info.min, info.max).astype(st.dtype)
    return out.astype(st.dtype)


def align_stack(images, motion: str = "scale", reference: int | None = None,
                max_size: int = 1024, iterations: int = 100, eps: float = 1e-6,
                photometric: bool = False) -> AlignedStack:
    """Align every slice to ``reference`` (default: middle) by chaining neighbour warps.

    ``photometric``: also match each slice's gain and offset to the reference
    (:func:`match_photometry`).
    """
    st = as_stack(images)
    K = st.shape[0]
    ref = K // 2 if reference is None else int(reference)
    if not 0 <= ref < K:
        raise ValueError(f"reference slice {reference} out of range 0..{K - 1}")
    shape = st.shape[1:3]
    warps = np.zeros((K, 3, 3))
    warps[ref] = np.eye(3)
    for step in (1, -1):
        k = ref + step
        while 0 <= k < K:
            # pair warp: neighbour (closer to ref) coords -> slice k coords
            Wp = estimate_warp(st[k - step], st[k], motion, max_size=max_size,
                               iterations=iterations, eps=eps)
            warps[k] = Wp @ warps[k - step]
            k += step
    out = np.empty_like(st)
    valid = np.empty((K,) + shape, bool)
    for k in range(K):
        out[k] = apply_warp(st[k], warps[k])
        valid[k] = _coverage(warps[k], shape)
    if photometric:
        out = match_photometry(out, valid, ref)
    return AlignedStack(images=out, warps=warps, valid=valid, reference=ref, motion=motion)
