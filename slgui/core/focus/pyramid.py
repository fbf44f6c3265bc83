"""Multi-scale selective focus fusion on Laplacian pyramids (thesis Appendix A).

The per-pixel selection of :mod:`.fuse` copies whole pixels; near depth edges and on
specular highlights the defocus halo of one slice bleeds into the chosen one. Selecting
per *pyramid band* (Burt & Kolczynski's salience/match rule, the scheme behind wavelet
extended-depth-of-field fusion) keeps every detail scale from the slice where it is
strongest:

- salience of slice k in band l: box-filter window mean of ``|L_l(I_k)|`` (cost
  independent of the window), summed over the frames of a focus level if several;
- noise-robust rule: where the best salience clearly dominates, the band coefficient is
  copied from that slice; where all slices are alike (textureless areas, noise only) the
  coefficients are *averaged*, which lowers the noise instead of picking its maximum;
  the weight moves smoothly between the two (match ratio ``min/max`` between
  ``match_lo`` and ``match_hi``); a median filter removes isolated band selections;
- the low-pass residual is the slice average.

The selection is an object applied to any stack of the same geometry, so, like the
per-pixel selection, it can be chosen once from a texture stack and shared by all
pattern frames of a focus level: the fused frame is then a fixed *linear* combination of
the slices, identical for every phase shift, and the phase-shift equations still hold.

Two streaming passes over the slices (selection, then blending); only the pyramids of
one slice and the running maps are held in memory.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numba as nb
import numpy as np

from .fuse import as_stack
from .measures import check_window, to_grey

__all__ = ["PyramidSelection", "select_pyramid", "fuse_pyramid", "laplacian_pyramid",
           "collapse_pyramid"]


def laplacian_pyramid(img: np.ndarray, levels: int) -> list[np.ndarray]:
    """Band-pass images ``L_0..L_{n-1}`` (finest first) and the low-pass residual."""
    g = np.asarray(img, dtype=np.float32)
    out = []
    for _ in range(levels):
        down = cv2.pyrDown(g)
        up = cv2.pyrUp(down, dstsize=(g.shape[1], g.shape[0]))
        out.append(g - up)
        g = down
    out.append(g)
    return out


def collapse_pyramid(pyr: list[np.ndarray]) -> np.ndarray:
    g = pyr[-1]
    for band in pyr[-2::-1]:
        g = cv2.pyrUp(g, dstsize=(band.shape[1], band.shape[0])) + band
    return g


def max_levels(shape: tuple[int, int], min_size: int = 8) -> int:
    n, s = 0, min(shape[:2])
    while s // 2 >= min_size:
        s //= 2
        n += 1
    return n


@nb.njit(parallel=True, cache=True)
def _update(k, S, best, idx, smin):  # pragma: no cover - numba
    H, W = S.shape
    for y in nb.prange(H):
        for x in range(W):
            s = S[y, x]
            if s < smin[y, x]:
                smin[y, x] = s
            if s > best[y, x]:
                best[y, x] = s
                idx[y, x] = k


@dataclass(frozen=True, eq=False)
class PyramidSelection:
    """Per-band slice choice (``index[l]``, int16) and averaging weight (``average[l]``)."""

    index: tuple
    average: tuple
    n_slices: int
    shape: tuple

    @property
    def levels(self) -> int:
        return len(self.index)

    def fuse(self, images) -> np.ndarray:
        """Fuse a K-slice stack of this selection's geometry (output keeps the dtype)."""
        st = as_stack(images)
        if st.shape[0] != self.n_slices or st.shape[1:3] != self.shape:
            raise ValueError(f"stack {st.shape[:3]} does not match the selection "
                             f"({self.n_slices}, {self.shape[0]}, {self.shape[1]})")
        K = self.n_slices
        acc = None
        chans = None
        for k in range(K):
            img = st[k].astype(np.float32)
            pyr = laplacian_pyramid(img, self.levels)
            if acc is None:
                acc = [np.zeros_like(b) for b in pyr]
                chans = img.ndim == 3
            for l in range(self.levels):
                a = self.average[l]
                w = np.where(self.index[l] == k, 1.0 - a, 0.0).astype(np.float32) + a / K
                acc[l] += pyr[l] * (w[..., None] if chans else w)
            acc[-1] += pyr[-1] / K
        out = collapse_pyramid(acc)
        if st.dtype.kind in "ui":
            info = np.iinfo(st.dtype)
            return np.clip(np.rint(out), info.min, info.max).astype(st.dtype)
        return out.astype(st.dtype, copy=False)


def _salience(level, levels: int, window: int) -> list[np.ndarray]:
    frames = [level] if isinstance(level, np.ndarray) else list(level)
    if not frames:
        raise ValueError("a focus level holds no frames")
    total = None
    for fr in frames:
        pyr = laplacian_pyramid(to_grey(np.asarray(fr)), levels)
        sal = [cv2.boxFilter(np.abs(b), cv2.CV_32F, (window, window),
                             borderType=cv2.BORDER_REFLECT) for b in pyr[:-1]]
        if total is None:
            total = sal
        else:
            if sal[0].shape != total[0].shape:
                raise ValueError("frames of one focus level have mixed sizes")
            total = [t + s for t, s in zip(total, sal)]
    return total


def select_pyramid(levels, n_levels: int = 5, window: int = 9, median: int = 5,
                   match_lo: float = 0.5, match_hi: float = 0.8) -> PyramidSelection:
    """Choose per pyramid band and pixel the slice of highest salience (module docstring).

    ``levels``: stack ``(K, H, W[, C])``, sequence of K images, or sequence of K sequences
    of frames (saliences summed per focus level).
    """
    window = check_window(window)
    if median not in (0, 1, 3, 5):
        raise ValueError(f"median must be 0, 1, 3 or 5, got {median!r}")
    if not 0.0 <= match_lo < match_hi <= 1.0:
        raise ValueError("need 0 <= match_lo < match_hi <= 1")
    seq = [levels[k] for k in range(levels.shape[0])] if isinstance(levels, np.ndarray) else list(levels)
    if isinstance(levels, np.ndarray):
        as_stack(levels)
    K = len(seq)
    if K < 2:
        raise ValueError(f"focus stack needs at least 2 slices, got {K}")
    first = seq[0] if isinstance(seq[0], np.ndarray) else np.asarray(list(seq[0])[0])
    shape = first.shape[:2]
    n = int(n_levels)
    if n < 1:
        raise ValueError(f"pyramid needs at least 1 level, got {n_levels!r}")
    n = min(n, max_levels(shape))
    if n < 1:
        raise ValueError(f"images too small for a pyramid ({shape[1]}x{shape[0]})")
    best = idx = smin = None
    for k, level in enumerate(seq):
        sal = _salience(level, n, window)
        if sal[0].shape != shape:
            raise ValueError(f"focus stack: slice {k} is {sal[0].shape[1]}x{sal[0].shape[0]}, "
                             f"slice 0 is {shape[1]}x{shape[0]}")
        if best is None:
            best = [np.full(s.shape, -np.inf, np.float32) for s in sal]
            idx = [np.zeros(s.shape, np.int16) for s in sal]
            smin = [np.full(s.shape, np.inf, np.float32) for s in sal]
        for l in range(n):
            _update(k, np.ascontiguousarray(sal[l]), best[l], idx[l], smin[l])
    index, average = [], []
    for l in range(n):
        ratio = smin[l] / np.maximum(best[l], 1e-12)
        a = np.clip((ratio - match_lo) / (match_hi - match_lo), 0.0, 1.0).astype(np.float32)
        ix = idx[l]
        if median in (3, 5):
            ix = cv2.medianBlur(ix.astype(np.uint8), median).astype(np.int16) if K <= 255 else ix
        index.append(ix)
        average.append(a)
    return PyramidSelection(index=tuple(index), average=tuple(average), n_slices=K, shape=tuple(shape))


def fuse_pyramid(images, n_levels: int = 5, window: int = 9, **kw) -> tuple[np.ndarray, PyramidSelection]:
    """Select and fuse in one call; returns ``(fused, selection)``."""
    st = as_stack(images)
    sel = select_pyramid(st, n_levels=n_levels, window=window, **kw)
    return sel.fuse(st), sel
