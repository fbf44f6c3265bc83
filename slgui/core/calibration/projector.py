"""Projector coordinates of board features: the projector seen as an inverse camera.

The decoded absolute phase maps give, for every camera pixel, the projector column
``u_p`` and row ``v_p`` it sees (thesis ch. 2 and 3.2.3: "the image coordinates of the
3D calibration points can be mapped from the camera sensor to the projector sensor").
Two ways to carry a sub-pixel camera corner into the projector image:

``direct``      bilinear sampling of ``u_p``/``v_p`` at the refined corner position
                (exact for smooth, noise-free phase maps; all four neighbours must be valid)
``homography``  a local homography from the camera pixels of a patch around the corner
                to their decoded projector coordinates, evaluated at the corner (Moreno &
                Taubin 2012). It averages decoding noise over the patch, works with
                pixel-quantised Gray codes, and is made robust by dropping pixels whose
                residual is far above the patch's robust spread and refitting.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["ProjectorPoints", "projector_points", "CORNER_METHODS", "patch_half_size"]

CORNER_METHODS = ("homography", "direct")


@dataclass(frozen=True, eq=False)
class ProjectorPoints:
    points: np.ndarray          # (n, 2) projector pixels, NaN where no correspondence
    ok: np.ndarray              # (n,) bool
    fit_rms: np.ndarray         # (n,) homography residual RMS in projector px (NaN direct)
    n_used: np.ndarray          # (n,) decoded pixels used per corner
    method: str

    @property
    def n_ok(self) -> int:
        return int(self.ok.sum())


def patch_half_size(spacing_px: float) -> int:
    """Half-size of the local-homography patch for corners ``spacing_px`` apart in the camera."""
    return int(np.clip(round(0.25 * spacing_px), 4, 15))


def _bilinear(m: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    h, w = m.shape
    x0 = np.floor(x).astype(np.int64)
    y0 = np.floor(y).astype(np.int64)
    inside = (x0 >= 0) & (y0 >= 0) & (x0 + 1 < w) & (y0 + 1 < h)
    out = np.full(x.shape, np.nan)
    if not inside.any():
        return out
    xi, yi = x0[inside], y0[inside]
    fx, fy = x[inside] - xi, y[inside] - yi
    m = m.astype(np.float64, copy=False)
    v = (m[yi, xi] * (1 - fx) * (1 - fy) + m[yi, xi + 1] * fx * (1 - fy)
         + m[yi + 1, xi] * (1 - fx) * fy + m[yi + 1, xi + 1] * fx * fy)
    out[inside] = v
    return out


def _fit_h(src: np.ndarray, dst: np.ndarray) -> np.ndarray | None:
    H, _ = cv2.findHomography(src, dst, 0)
    return None if H is None or not np.isfinite(H).all() else H


def _apply_h(H: np.ndarray, p: np.ndarray) -> np.ndarray:
    q = p @ H[:, :2].T + H[:, 2]
    return q[..., :2] / q[..., 2:3]


def _local_homography(u_map, v_map, valid, c, half, min_fraction, reject_px):
    h, w = u_map.shape
    cx, cy = int(round(c[0])), int(round(c[1]))
    x0, x1 = max(cx - half, 0), min(cx + half + 1, w)
    y0, y1 = max(cy - half, 0), min(cy + half + 1, h)
    if x1 <= x0 or y1 <= y0:
        return None, np.nan, 0
    m = valid[y0:y1, x0:x1]
    need = max(12, int(np.ceil(min_fraction * (2 * half + 1) ** 2)))
    if m.sum() < need:
        return None, np.nan, int(m.sum())
    yy, xx = np.nonzero(m)
    src = np.stack([xx + x0, yy + y0], axis=1).astype(np.float64)
    dst = np.stack([u_map[y0:y1, x0:x1][m], v_map[y0:y1, x0:x1][m]], axis=1).astype(np.float64)
    keep = np.ones(len(src), bool)
    H = None
    for _ in range(3):
        if keep.sum() < need:
            return None, np.nan, int(keep.sum())
        H = _fit_h(src[keep], dst[keep])
        if H is None:
            return None, np.nan, int(keep.sum())
        r = np.linalg.norm(_apply_h(H, src) - dst, axis=1)
        med = np.median(r[keep])
        thr = max(reject_px, med + 4.0 * 1.4826 * np.median(np.abs(r[keep] - med)))
        new = r <= thr
        if np.array_equal(new, keep):
            break
        keep = new
    r = np.linalg.norm(_apply_h(H, src[keep]) - dst[keep], axis=1)
    p = _apply_h(H, np.asarray(c, dtype=np.float64)[None, :])[0]
    return p, float(np.sqrt(np.mean(r * r))), int(keep.sum())


def projector_points(u_map: np.ndarray, v_map: np.ndarray, corners: np.ndarray,
                     method: str = "homography", half_size: int | None = None,
                     spacing_px: float | None = None, valid: np.ndarray | None = None,
                     min_fraction: float = 0.2, reject_px: float = 1.5,
                     projector_size: tuple[int, int] | None = None) -> ProjectorPoints:
    """Projector pixel of each camera corner ``(n, 2)`` from decoded maps ``u_map``/``v_map``.

    ``valid`` (default: both maps finite) masks decoded pixels. For ``homography`` the patch
    half-size is ``half_size`` or derived from ``spacing_px`` (camera corner spacing); a
    corner needs ``min_fraction`` of its patch decoded. Points outside ``projector_size``
    (width, height) are rejected.
    """
    if method not in CORNER_METHODS:
        raise ValueError(f"unknown projector-corner method {method!r}; choose from "
                         f"{', '.join(CORNER_METHODS)}")
    u_map = np.asarray(u_map)
    v_map = np.asarray(v_map)
    if u_map.ndim != 2 or u_map.shape != v_map.shape:
        raise ValueError(f"u/v maps must be two 2D arrays of one shape, got {u_map.shape} "
                         f"and {v_map.shape}")
    c = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    fin = np.isfinite(u_map) & np.isfinite(v_map)
    valid = fin if valid is None else (np.asarray(valid, bool) & fin)
    n = len(c)
    pts = np.full((n, 2), np.nan)
    fit = np.full(n, np.nan)
    used = np.zeros(n, np.int64)
    if method == "direct":
        uu = np.where(valid, u_map, np.nan)
        vv = np.where(valid, v_map, np.nan)
        pts[:, 0] = _bilinear(uu, c[:, 0], c[:, 1])
        pts[:, 1] = _bilinear(vv, c[:, 0], c[:, 1])
        used[:] = np.where(np.isfinite(pts).all(axis=1), 4, 0)
    else:
        if half_size is None:
            half_size = patch_half_size(spacing_px if spacing_px else 40.0)
        for k in range(n):
            p, r, m = _local_homography(u_map, v_map, valid, c[k], int(half_size),
                                        min_fraction, reject_px)
            used[k] = m
            if p is not None:
                pts[k], fit[k] = p, r
    ok = np.isfinite(pts).all(axis=1)
    if projector_size is not None:
        w, h = projector_size
        ok &= (pts[:, 0] > -0.5) & (pts[:, 0] < w - 0.5) & (pts[:, 1] > -0.5) & (pts[:, 1] < h - 0.5)
    pts[~ok] = np.nan
    return ProjectorPoints(points=pts, ok=ok, fit_rms=fit, n_used=used, method=method)
