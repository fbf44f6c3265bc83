"""Noise-robust selective focus fusion (thesis 5.4-5.5 and Appendix A).

A focus stack is K images of the same view at successive focus levels (thesis: 28). Per
pixel the slice with the highest focus measure (normalised grey-level local variance by
default, see :mod:`.measures`) is selected; the selection is made robust to camera noise
and vibration by

1. measuring over a box window (noise averages out inside the window),
2. grading every pixel's *reliability* ``1 - F_min / F_max`` (a pixel whose focus measure
   hardly changes through the stack - textureless or saturated - carries no focus
   information), rejecting *halo* pixels (peak measure far below that of a sharp feature
   close by: they only see its defocus blur), and filling both from confident
   neighbours (reliability-weighted push-pull interpolation),
3. a median filter on the index map that removes isolated wrong selections,

and the fused image blends, per pixel, the two slices either side of the fractional
(sub-slice, Gaussian-peak-interpolated) selection index, so the result has no seams.

For measurement, all pattern frames of one focus level must be fused with the *same*
selection (:func:`fuse_frames`): selecting per frame mixes slices with different fringe
modulation and vibration shift between the phase-shifted frames and corrupts the phase.

The stack is streamed: only a few ``(H, W)`` maps are kept besides the input, and the
per-slice update and the blend are numba kernels.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import cv2
import numba as nb
import numpy as np

from .measures import check_window, focus_measure

__all__ = ["FocusSelection", "select_focus", "fuse_stack", "fuse_frames", "as_stack",
           "push_pull_fill", "noise_reliability"]


# --------------------------------------------------------------------------- validation
def as_stack(images, what: str = "focus stack") -> np.ndarray:
    """Validate ``images`` (sequence of equally-shaped images, or a (K, H, W[, C]) array)
    and return them as one contiguous array ``(K, H, W[, C])``."""
    if isinstance(images, np.ndarray):
        if images.ndim not in (3, 4):
            raise ValueError(f"{what} must be (K, H, W) or (K, H, W, C), got shape {images.shape}")
        arr = images
    else:
        imgs = [np.asarray(a) for a in images]
        if not imgs:
            raise ValueError(f"{what} is empty")
        shapes = {a.shape for a in imgs}
        if len(shapes) > 1:
            raise ValueError(f"{what}: images have mixed sizes {sorted(shapes)}")
        dtypes = {a.dtype for a in imgs}
        if len(dtypes) > 1:
            raise ValueError(f"{what}: images have mixed dtypes {sorted(map(str, dtypes))}")
        arr = np.stack(imgs)
    if arr.shape[0] < 2:
        raise ValueError(f"{what} needs at least 2 slices, got {arr.shape[0]}")
    if arr.ndim == 4 and arr.shape[3] not in (1, 3, 4):
        raise ValueError(f"{what}: images must be grey or 3/4-channel, got {arr.shape[3]} channels")
    if arr.shape[1] < 3 or arr.shape[2] < 3:
        raise ValueError(f"{what}: images too small ({arr.shape[2]}x{arr.shape[1]})")
    if arr.dtype.kind not in "uif":
        raise ValueError(f"{what}: unsupported dtype {arr.dtype}")
    if arr.dtype.kind == "f" and not np.isfinite(arr).all():
        raise ValueError(f"{what}: images contain NaN or infinite values")
    return np.ascontiguousarray(arr)


# --------------------------------------------------------------------------- kernels
@nb.njit(parallel=True, cache=True)
def _update(k, F, prev, best, idx, left, right, fmin):  # pragma: no cover - numba
    H, W = F.shape
    for y in nb.prange(H):
        for x in range(W):
            f = F[y, x]
            if f < fmin[y, x]:
                fmin[y, x] = f
            if f > best[y, x]:
                best[y, x] = f
                idx[y, x] = k
                left[y, x] = prev[y, x] if k > 0 else np.nan
                right[y, x] = np.nan
            elif idx[y, x] == k - 1:
                right[y, x] = f


@nb.njit(parallel=True, cache=True)
def _subslice(idx, best, left, right, fmin, K, frac, rel):  # pragma: no cover - numba
    """Gaussian (log-parabola) peak interpolation of the focus curve; reliability."""
    H, W = idx.shape
    tiny = 1e-30
    for y in nb.prange(H):
        for x in range(W):
            b = best[y, x]
            k = idx[y, x]
            off = 0.0
            l = left[y, x]
            r = right[y, x]
            if b > 0 and k > 0 and k < K - 1 and l == l and r == r:
                lb = np.log(max(b, tiny))
                ll = np.log(max(l, tiny))
                lr = np.log(max(r, tiny))
                den = ll - 2.0 * lb + lr
                if den < 0:
                    off = 0.5 * (ll - lr) / den
                    if off > 0.5:
                        off = 0.5
                    elif off < -0.5:
                        off = -0.5
            frac[y, x] = k + off
            if b > 0:
                rel[y, x] = max(0.0, 1.0 - max(fmin[y, x], 0.0) / b)
            else:
                rel[y, x] = 0.0


@nb.njit(parallel=True, cache=True)
def _blend(stack, index, out):  # pragma: no cover - numba
    """``out = (1-t) I[k0] + t I[k0+1]`` with ``k0 = floor(index)``, ``t = index - k0``."""
    K, H, W, C = stack.shape
    for y in nb.prange(H):
        for x in range(W):
            f = index[y, x]
            if f <= 0.0:
                k0 = 0
                t = 0.0
            elif f >= K - 1:
                k0 = K - 1
                t = 0.0
            else:
                k0 = int(f)
                t = f - k0
            for c in range(C):
                v = (1.0 - t) * stack[k0, y, x, c]
                if t > 0.0:
                    v += t * stack[k0 + 1, y, x, c]
                out[y, x, c] = v


def push_pull_fill(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Fill a map from weighted samples: weighted pyramid averages (push) then coarse-to-
    fine interpolation where weight is missing (pull), Gortler et al.'s push-pull.

    Pixels with weight > 0 keep their value; holes of any size get a smooth fill.
    """
    v = np.asarray(values, np.float32)
    w = np.clip(np.asarray(weights, np.float32), 0.0, None)
    pyr = [(v * w, w)]
    while min(pyr[-1][1].shape) > 1:
        vw, ww = pyr[-1]
        pyr.append((cv2.pyrDown(vw), cv2.pyrDown(ww)))
    vw, ww = pyr[-1]
    total = float(w.sum())
    mean = float((v * w).sum() / total) if total > 0 else 0.0
    est = np.where(ww > 1e-12, vw / np.maximum(ww, 1e-12), mean).astype(np.float32)
    for vw, ww in pyr[-2::-1]:
        up = cv2.pyrUp(est, dstsize=(ww.shape[1], ww.shape[0]))
        a = np.clip(ww, 0.0, 1.0)
        est = np.where(ww > 1e-12, a * (vw / np.maximum(ww, 1e-12)) + (1 - a) * up, up)
        est = est.astype(np.float32)
    return np.where(w > 0, v, est).astype(np.float32)


# --------------------------------------------------------------------------- selection
@dataclass(frozen=True, eq=False)
class FocusSelection:
    """Per-pixel focus selection of a K-slice stack.

    ``index``: cleaned fractional slice index (float32, in ``[0, K-1]``) used for blending
    and as the depth-from-focus index; ``raw_index``: per-pixel argmax (int16);
    ``reliability``: ``1 - F_min/F_max`` in [0, 1]; ``peak``: the maximum focus measure.
    """

    index: np.ndarray
    raw_index: np.ndarray
    reliability: np.ndarray
    peak: np.ndarray
    n_slices: int

    @property
    def shape(self) -> tuple[int, int]:
        return self.index.shape

    def fuse(self, images, blend: str = "linear") -> np.ndarray:
        """Fuse a stack of K images of this selection's shape with this selection.

        ``blend="linear"`` mixes the two slices around the fractional index (seamless);
        ``"nearest"`` copies the nearest slice (no mixing at all). The output keeps the
        input dtype (integers are rounded and clipped).
        """
        st = as_stack(images)
        if st.shape[0] != self.n_slices:
            raise ValueError(f"stack has {st.shape[0]} slices, selection was made for {self.n_slices}")
        if st.shape[1:3] != self.index.shape:
            raise ValueError(f"stack images are {st.shape[2]}x{st.shape[1]}, selection is "
                             f"{self.index.shape[1]}x{self.index.shape[0]}")
        if blend == "linear":
            index = self.index
        elif blend == "nearest":
            index = np.rint(self.index).astype(np.float32)
        else:
            raise ValueError(f"unknown blend {blend!r} (use 'linear' or 'nearest')")
        grey = st.ndim == 3
        s4 = st[..., None] if grey else st
        out = np.empty(s4.shape[1:], np.float32)
        _blend(s4, np.ascontiguousarray(index, dtype=np.float32), out)
        if grey:
            out = out[..., 0]
        if st.dtype.kind in "ui":
            info = np.iinfo(st.dtype)
            return np.clip(np.rint(out), info.min, info.max).astype(st.dtype)
        return out.astype(st.dtype, copy=False)


def _level_measure(level, measure: str, window: int) -> np.ndarray:
    """Focus measure of one focus level: one image, or the sum over several frames."""
    if isinstance(level, np.ndarray):
        return focus_measure(level, measure, window)
    frames = list(level)
    if not frames:
        raise ValueError("a focus level holds no frames")
    F = focus_measure(np.asarray(frames[0]), measure, window)
    for fr in frames[1:]:
        fr = np.asarray(fr)
        if fr.shape[:2] != F.shape:
            raise ValueError(f"frames of one focus level have mixed sizes {fr.shape[:2]} vs {F.shape}")
        F += focus_measure(fr, measure, window)
    return F


def noise_reliability(window: int, k_sigma: float = 2.0) -> float:
    """Reliability ``1 - F_min/F_max`` that pure noise reaches: a window of ``n = w^2``
    samples estimates a variance to a relative ``sqrt(2/n)``; the spread of K such
    estimates is about ``+-k_sigma`` of that."""
    s = k_sigma * np.sqrt(2.0 / (window * window))
    return float(1.0 - (1.0 - s) / (1.0 + s))


def select_focus(levels, measure: str = "nglv", window: int = 9, median: int = 5,
                 min_reliability: float | None = None, halo_ratio: float = 0.2,
                 halo_window: int | None = None,
                 valid: Sequence[np.ndarray] | None = None) -> FocusSelection:
    """Choose, per pixel, the sharpest of K focus levels (thesis Appendix A).

    ``levels``: a stack ``(K, H, W[, C])`` / sequence of K images, or a sequence of K
    *sequences of frames* (e.g. all pattern frames of one focus level), whose focus
    measures are summed so the choice does not depend on a fringe's phase.
    ``valid``: optional K boolean maps (e.g. the coverage of aligned slices); a slice is
    never chosen outside its valid area (the area is eroded by the window).
    ``median``: 0/1 (off), 3 or 5. Pixels whose reliability is below ``min_reliability``
    (default :func:`noise_reliability` of the window: what camera noise alone produces),
    or whose peak focus measure is below ``halo_ratio`` times the largest peak within
    ``halo_window`` (default ``4 * window + 1``; the defocus halo of a nearby sharp
    feature), take their index from confident pixels (:func:`push_pull_fill`).
    """
    window = check_window(window)
    if median not in (0, 1, 3, 5):
        raise ValueError(f"median must be 0, 1, 3 or 5, got {median!r}")
    if min_reliability is None:
        min_reliability = noise_reliability(window)
    if not 0.0 <= float(min_reliability) < 1.0:
        raise ValueError(f"min_reliability must be in [0, 1), got {min_reliability!r}")
    if not 0.0 <= float(halo_ratio) < 1.0:
        raise ValueError(f"halo_ratio must be in [0, 1), got {halo_ratio!r}")
    if isinstance(levels, np.ndarray):
        levels = as_stack(levels)
        seq = [levels[k] for k in range(levels.shape[0])]
    else:
        seq = list(levels)
        if len(seq) < 2:
            raise ValueError(f"focus stack needs at least 2 slices, got {len(seq)}")
        if all(isinstance(s, np.ndarray) for s in seq):
            shapes = {s.shape for s in seq}
            if len(shapes) > 1:
                raise ValueError(f"focus stack: images have mixed sizes {sorted(shapes)}")
    K = len(seq)
    if valid is not None and len(valid) != K:
        raise ValueError(f"valid must hold {K} masks, got {len(valid)}")
    if K > np.iinfo(np.int16).max:
        raise ValueError(f"too many focus slices ({K})")

    best = idx = left = right = fmin = prev = None
    erode = cv2.getStructuringElement(cv2.MORPH_RECT, (window + 2, window + 2))
    for k, level in enumerate(seq):
        F = np.ascontiguousarray(_level_measure(level, measure, window), dtype=np.float32)
        if best is None:
            shape = F.shape
            best = np.full(shape, -np.inf, np.float32)
            idx = np.zeros(shape, np.int16)
            left = np.full(shape, np.nan, np.float32)
            right = np.full(shape, np.nan, np.float32)
            fmin = np.full(shape, np.inf, np.float32)
            prev = F
        elif F.shape != shape:
            raise ValueError(f"focus stack: slice {k} is {F.shape[1]}x{F.shape[0]}, "
                             f"slice 0 is {shape[1]}x{shape[0]}")
        if valid is not None:
            m = np.asarray(valid[k], bool)
            if m.shape != shape:
                raise ValueError(f"valid mask {k} has shape {m.shape}, expected {shape}")
            m = cv2.erode(m.astype(np.uint8), erode, borderType=cv2.BORDER_CONSTANT,
                          borderValue=1).astype(bool)
            F = np.where(m, F, np.float32(-1.0))
        _update(k, F, prev, best, idx, left, right, fmin)
        prev = F
    frac = np.empty(shape, np.float32)
    rel = np.empty(shape, np.float32)
    best0 = np.maximum(best, 0.0)
    _subslice(idx, best0, left, right, fmin, K, frac, rel)

    confident = rel >= min_reliability
    if halo_ratio > 0:
        # a pixel next to a much sharper feature only sees that feature's defocus halo
        hw = halo_window or 4 * window + 1
        ker = cv2.getStructuringElement(cv2.MORPH_RECT, (hw, hw))
        confident &= best0 >= halo_ratio * cv2.dilate(best0, ker)
    if confident.all():
        index = frac
    elif confident.any():
        index = np.where(confident, frac, push_pull_fill(frac, confident.astype(np.float32) * rel))
    else:
        index = np.full(shape, (K - 1) / 2.0, np.float32)
    if median in (3, 5):
        index = cv2.medianBlur(index, median)
    index = np.clip(index, 0, K - 1).astype(np.float32)
    return FocusSelection(index=index, raw_index=idx, reliability=rel, peak=best0, n_slices=K)


def fuse_stack(images, measure: str = "nglv", window: int = 9, blend: str = "linear",
               **kw) -> tuple[np.ndarray, FocusSelection]:
    """Select and fuse in one call; returns ``(fused, selection)``."""
    st = as_stack(images)
    sel = select_focus(st, measure=measure, window=window, **kw)
    return sel.fuse(st, blend=blend), sel


def fuse_frames(frames: Mapping[str, Sequence[np.ndarray]], selection: FocusSelection | None = None,
                texture: Sequence[np.ndarray] | None = None, blend: str = "linear",
                **kw) -> tuple[dict[str, np.ndarray], FocusSelection]:
    """Fuse every pattern frame's focus stack with one shared per-pixel selection.

    ``frames`` maps a frame name to its K slices (one per focus level). The selection is
    ``selection`` if given, else made from ``texture`` (K texture images, e.g. a white
    frame or the mean of the phase-shifted frames per level), else from the summed focus
    measure of all frames of each level. Fusing each frame with its own selection
    corrupts the phase (see the module docstring); this is the measurement path.
    """
    if not frames:
        raise ValueError("no pattern frames to fuse")
    names = list(frames)
    stacks = {n: as_stack(frames[n], what=f"focus stack of frame {n!r}") for n in names}
    shapes = {s.shape[:3] for s in stacks.values()}
    if len(shapes) > 1:
        raise ValueError(f"pattern frame stacks differ in slice count or size: {sorted(shapes)}")
    if selection is None:
        if texture is not None:
            selection = select_focus(as_stack(texture, "texture stack"), **kw)
        else:
            K = next(iter(stacks.values())).shape[0]
            levels = [[stacks[n][k] for n in names] for k in range(K)]
            selection = select_focus(levels, **kw)
    return {n: selection.fuse(stacks[n], blend=blend) for n in names}, selection
