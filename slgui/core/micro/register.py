"""Registration and merging of overlapping scan segments (thesis 6.3.2: the dime was
scanned in three segments and stitched with external software; here it is done in slgui).

Two stages per pair of segments:

1. feature-based initial translation: phase correlation (``cv2.phaseCorrelate``, Hanning
   windowed) of the two segments' *height maps* (the relief is the feature; a coin's
   albedo is nearly uniform) or of their fused texture images gives the image shift of
   the overlap, which the segment's depth and focal length turn into a lateral offset in
   mm (a nominal positioner offset can be given instead, and bounds the result);
2. point-to-plane ICP (rigid, 6 dof, linearised Gauss-Newton steps) on the overlap, with
   correspondences from a k-d tree (``scipy.spatial.cKDTree``), normals of the organised
   point map, and a trimmed rejection of pairs beyond ``3 x`` the median distance (the
   non-overlapping parts find no partner).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial import cKDTree

from ..mesh import grid_normals

__all__ = ["Registration", "phase_correlation_offset", "icp_point_to_plane", "register_segments",
           "apply_transform", "smooth_normals", "height_image",
           "relief_image", "match_offset"]


def smooth_normals(points: np.ndarray, valid: np.ndarray, window: int = 7) -> np.ndarray:
    """Normals of the organised map after a ``window`` box smoothing of the valid points
    (normalised convolution): pixel-neighbour differences of a micro scan are dominated by
    noise (0.1 um noise over 1 um spacing), smoothing first steadies them."""
    V = np.asarray(valid, bool)
    w = V.astype(np.float32)
    den = cv2.boxFilter(w, cv2.CV_32F, (window, window), normalize=False)
    P = np.where(V[..., None], np.asarray(points, np.float64), 0.0)
    S = np.empty(P.shape, np.float64)
    for c in range(3):
        S[..., c] = cv2.boxFilter(P[..., c], cv2.CV_64F, (window, window), normalize=False)
    with np.errstate(invalid="ignore", divide="ignore"):
        S = S / den[..., None]
    return grid_normals(S, V & (den > 0.5 * window * window))


def apply_transform(T: np.ndarray, P: np.ndarray) -> np.ndarray:
    return np.asarray(P, np.float64) @ T[:3, :3].T + T[:3, 3]


def _rodrigues_small(w: np.ndarray) -> np.ndarray:
    R, _ = cv2.Rodrigues(np.asarray(w, np.float64).reshape(3, 1))
    return R


def phase_correlation_offset(tex_a: np.ndarray, tex_b: np.ndarray, mm_per_px: float
                             ) -> tuple[np.ndarray, float]:
    """Lateral offset (mm, camera x/y) of the part between two texture images: a part point
    at pixel p in ``a`` appears at p + shift in ``b``; returns ``(shift * mm_per_px, response)``."""
    a = np.asarray(tex_a, np.float32)
    b = np.asarray(tex_b, np.float32)
    if a.shape != b.shape or a.ndim != 2:
        raise ValueError("phase correlation needs two grey images of one size")
    win = cv2.createHanningWindow(a.shape[::-1], cv2.CV_32F)
    na = (a - a.mean()) / (a.std() + 1e-9)
    nb = (b - b.mean()) / (b.std() + 1e-9)
    (dx, dy), resp = cv2.phaseCorrelate(na, nb, win)
    return np.array([dx, dy]) * float(mm_per_px), float(resp)


def height_image(points: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """The z map of an organised scan as a float32 image, holes filled with the median."""
    z = np.asarray(points, np.float64)[..., 2]
    V = np.asarray(valid, bool) & np.isfinite(z)
    if not V.any():
        raise ValueError("segment has no valid points")
    med = float(np.median(z[V]))
    return np.where(V, z - med, 0.0).astype(np.float32)


def relief_image(points: np.ndarray, valid: np.ndarray, sigma: float = 1.5) -> np.ndarray:
    """Slope image of an organised scan: the (x, y) gradient of the Gaussian-smoothed
    (``sigma`` px, normalised convolution over the valid pixels) height map, 2 channels.
    A local operator, so it moves with the part right up to the field edge (a wide
    high-pass would change near the edges), free of the overall height and tilt."""
    z = height_image(points, valid).astype(np.float64)
    V = np.asarray(valid, bool) & np.isfinite(np.asarray(points)[..., 2])
    w = V.astype(np.float64)
    num = cv2.GaussianBlur(z * w, (0, 0), sigma, borderType=cv2.BORDER_CONSTANT)
    den = cv2.GaussianBlur(w, (0, 0), sigma, borderType=cv2.BORDER_CONSTANT)
    zs = num / np.maximum(den, 1e-6)
    gx = cv2.Sobel(zs, cv2.CV_64F, 1, 0, ksize=3)
    gy = cv2.Sobel(zs, cv2.CV_64F, 0, 1, ksize=3)
    ok = cv2.erode(V.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    g = np.where(ok[..., None], np.stack([gx, gy], axis=-1), 0.0)
    sd = g[ok].std() if ok.any() else 1.0
    return (g / (sd if sd > 0 else 1.0)).astype(np.float32)


def _subpeak(v, i) -> float:
    if 0 < i < len(v) - 1:
        p, q, r = v[i - 1], v[i], v[i + 1]
        d = p - 2 * q + r
        return i + (0.5 * (p - r) / d if d < 0 else 0.0)
    return float(i)


def _match_once(img_prev, img_k, gx: int, gy: int, m: int, margin: int, inside: bool):
    """Best shift within ``+-m`` of ``(gx, gy)`` (parabolic sub-pixel peak). ``inside``:
    shrink the template so every candidate lies inside ``img_prev`` (unbiased, for the
    fine search); otherwise search a zero-padded area (coarse search, small overlaps)."""
    H, W = img_k.shape[:2]
    e = margin + (m if inside else 0)
    x0, x1 = max(0, gx) + e, min(W, W + gx) - e
    y0, y1 = max(0, gy) + e, min(H, H + gy) - e
    if x1 - x0 < 12 or y1 - y0 < 12:
        raise ValueError("segments overlap too little for feature matching "
                         f"(usable overlap {max(0, x1 - x0)}x{max(0, y1 - y0)} px)")
    tmpl = np.ascontiguousarray(img_k[y0:y1, x0:x1])
    sx0, sy0 = x0 - gx - m, y0 - gy - m
    sx1, sy1 = x1 - gx + m, y1 - gy + m
    pad = max(0, -sx0, -sy0, sx1 - W, sy1 - H)
    src = img_prev if pad == 0 else cv2.copyMakeBorder(img_prev, pad, pad, pad, pad,
                                                        cv2.BORDER_CONSTANT, value=0)
    area = np.ascontiguousarray(src[sy0 + pad:sy1 + pad, sx0 + pad:sx1 + pad])
    res = cv2.matchTemplate(area, tmpl, cv2.TM_CCOEFF_NORMED)
    _, score, _, (bx, by) = cv2.minMaxLoc(res)
    fx, fy = _subpeak(res[by], bx), _subpeak(res[:, bx], by)
    # template top-left (x0, y0) of img_k sits at (sx0 + fx, sy0 + fy) in img_prev
    return np.array([x0 - (sx0 + fx), y0 - (sy0 + fy)]), float(score)


def match_offset(img_prev: np.ndarray, img_k: np.ndarray, guess_px, search_px: int,
                 margin: int = 3) -> tuple[np.ndarray, float]:
    """Image shift (px) of the part from ``img_prev`` to ``img_k`` near ``guess_px``: the
    predicted overlap of ``img_k`` is found in ``img_prev`` by normalised cross-correlation
    (``cv2.matchTemplate``) within ``+-search_px``, then re-matched at full overlap size
    within +-2 px for the sub-pixel peak."""
    a = np.asarray(img_prev, np.float32)
    b = np.asarray(img_k, np.float32)
    if a.shape != b.shape or a.ndim not in (2, 3):
        raise ValueError("feature matching needs two images of one size")
    gx, gy = (int(round(v)) for v in guess_px)
    coarse, score = _match_once(a, b, gx, gy, int(search_px), margin, inside=False)
    cx, cy = (int(round(v)) for v in coarse)
    try:
        return _match_once(a, b, cx, cy, 2, margin, inside=True)
    except ValueError:
        return coarse, score


@dataclass(frozen=True, eq=False)
class Registration:
    transform: np.ndarray      # 4x4: moves the source points onto the target
    rms: float                 # point-to-plane rms of the kept pairs (mm)
    pairs: int
    iterations: int
    init: np.ndarray           # initial 4x4


def icp_point_to_plane(src: np.ndarray, dst: np.ndarray, dst_normals: np.ndarray,
                       init: np.ndarray | None = None, max_iter: int = 40, trim: float = 3.0,
                       max_dist: float | None = None, tol: float = 1e-9,
                       max_points: int = 60000, seed: int = 0) -> Registration:
    """Rigid transform taking ``src`` (N, 3) onto the surface sampled by ``dst`` (M, 3)."""
    S = np.asarray(src, np.float64).reshape(-1, 3)
    D = np.asarray(dst, np.float64).reshape(-1, 3)
    Nd = np.asarray(dst_normals, np.float64).reshape(-1, 3)
    okd = np.isfinite(D).all(axis=1) & np.isfinite(Nd).all(axis=1) & (np.linalg.norm(Nd, axis=1) > 0.5)
    D, Nd = D[okd], Nd[okd]
    S = S[np.isfinite(S).all(axis=1)]
    if len(S) < 50 or len(D) < 50:
        raise ValueError(f"ICP needs at least 50 points per cloud (have {len(S)} and {len(D)})")
    rng = np.random.default_rng(seed)
    if len(S) > max_points:
        S = S[rng.choice(len(S), max_points, replace=False)]
    tree = cKDTree(D)
    T = np.eye(4) if init is None else np.asarray(init, np.float64).copy()
    T0 = T.copy()
    rms, kept, it = np.inf, 0, 0
    for it in range(1, max_iter + 1):
        P = apply_transform(T, S)
        dist, nb = tree.query(P, distance_upper_bound=np.inf if max_dist is None else max_dist)
        ok = np.isfinite(dist)
        if ok.sum() < 50:
            raise ValueError("ICP: the segments do not overlap (fewer than 50 pairs)")
        med = np.median(dist[ok])
        ok &= dist <= trim * max(med, 1e-12)
        p, q, n = P[ok], D[nb[ok]], Nd[nb[ok]]
        r = ((p - q) * n).sum(axis=1)
        A = np.c_[np.cross(p, n), n]
        x, *_ = np.linalg.lstsq(A, -r, rcond=None)
        dT = np.eye(4)
        dT[:3, :3] = _rodrigues_small(x[:3])
        dT[:3, 3] = x[3:]
        T = dT @ T
        rms = float(np.sqrt(np.mean(r ** 2)))
        kept = int(ok.sum())
        if np.linalg.norm(x) < tol:
            break
    return Registration(transform=T, rms=rms, pairs=kept, iterations=it, init=T0)


def _translation_from_shift(Pp, Vp, Pk, Vk, shift_px) -> np.ndarray:
    """3-D translation taking segment k onto segment k-1 given the image shift of the
    part: median of ``P_prev(p - shift) - P_k(p)`` over the overlap (frame independent:
    in a camera frame tilted against the image axes a lateral move has a z part too)."""
    H, W = Vk.shape
    dx, dy = (int(round(v)) for v in shift_px)
    ys, xs = np.nonzero(Vk)
    yp, xp = ys - dy, xs - dx
    ok = (yp >= 0) & (yp < H) & (xp >= 0) & (xp < W)
    ys, xs, yp, xp = ys[ok], xs[ok], yp[ok], xp[ok]
    ok = Vp[yp, xp]
    if ok.sum() < 50:
        raise ValueError("the matched segments share fewer than 50 valid pixels")
    d = Pp[yp[ok], xp[ok]] - Pk[ys[ok], xs[ok]]
    return np.median(d, axis=0)


def register_segments(clouds: list[tuple[np.ndarray, np.ndarray]], mm_per_px: float,
                      nominal: list | None = None, textures: list[np.ndarray] | None = None,
                      init: str = "relief", search: float = 0.06, **icp_kw) -> list[Registration]:
    """Register every segment to the previous one and chain the transforms to segment 0.

    ``clouds``: per segment the organised point map ``(H, W, 3)`` and its valid mask;
    ``mm_per_px``: the lateral pixel footprint; ``nominal``: per segment the positioner's
    part offset (x, y) mm (default: none known, the whole overlap is searched by phase
    correlation). ``init``: ``"relief"`` (feature matching on the high-passed height
    maps), ``"texture"`` (on ``textures``) or ``"nominal"`` (no matching). ``search``:
    how far (mm) from the nominal offset the match may lie. Then point-to-plane ICP on
    the overlap. Returns per segment the registration onto segment 0.
    """
    if len(clouds) < 2:
        raise ValueError("registration needs at least 2 segments")
    if init not in ("relief", "texture", "nominal"):
        raise ValueError(f"init must be 'relief', 'texture' or 'nominal', got {init!r}")
    if init == "texture" and (textures is None or len(textures) != len(clouds)):
        raise ValueError("texture initialisation needs one texture image per segment")
    if init == "nominal" and nominal is None:
        raise ValueError("nominal initialisation needs the nominal part offsets")
    if not (mm_per_px and mm_per_px > 0):
        raise ValueError("registration needs the pixel footprint mm_per_px > 0")
    icp_kw.setdefault("max_dist", 4.0 * mm_per_px)
    out = [Registration(np.eye(4), 0.0, 0, 0, np.eye(4))]
    for k in range(1, len(clouds)):
        Pk, Vk = clouds[k]
        Pp, Vp = clouds[k - 1]
        guess = None
        if nominal is not None:
            guess = np.asarray(nominal[k], float)[:2] - np.asarray(nominal[k - 1], float)[:2]
        if init != "nominal":
            if init == "relief":
                a, b = relief_image(Pp, Vp), relief_image(Pk, Vk)
            else:
                a = np.asarray(textures[k - 1], np.float32)
                b = np.asarray(textures[k], np.float32)
            if guess is None:
                flat = (lambda im: np.linalg.norm(im, axis=-1) if im.ndim == 3 else im)
                guess, _ = phase_correlation_offset(flat(a), flat(b), mm_per_px)
            shift, _ = match_offset(a, b, guess / mm_per_px, int(np.ceil(search / mm_per_px)))
            guess = shift * mm_per_px
        T0 = np.eye(4)
        T0[:3, 3] = _translation_from_shift(Pp, Vp, Pk, Vk, guess / mm_per_px)
        normals = smooth_normals(Pp, Vp)
        reg = icp_point_to_plane(Pk[Vk], Pp[Vp], normals[Vp], init=T0, **icp_kw)
        chained = out[k - 1].transform @ reg.transform
        out.append(Registration(chained, reg.rms, reg.pairs, reg.iterations, T0))
    return out
