"""Circle-grid targets in scans: centre detection and 3D position of each centre.

Used by the lateral (x/y) error experiment and to build the XYZ compensation reference
volume (thesis 4.5: "ellipse fitting and center detection algorithms are used to obtain
the image coordinates (u, v) of the circular reference points").

* :func:`detect_circle_grid` -- OpenCV's grid finder orders the blobs, then each centre is
  refined by a least-squares ellipse fit to the blob's sub-pixel edge (the boundary of
  the Otsu-thresholded window, ``cv2.fitEllipse``);
* :func:`surface_points_at` -- the 3D point of the surface under each centre: dark circles
  return little fringe modulation, so the point is the intersection of the centre's
  camera ray with a plane fitted to the valid scan points around the circle.
"""
from __future__ import annotations

import cv2
import numpy as np

from .fit import fit_plane

__all__ = ["detect_circle_grid", "refine_centers", "surface_points_at", "match_to_truth"]


def _gray8(img: np.ndarray) -> np.ndarray:
    a = np.asarray(img)
    if a.ndim != 2:
        raise ValueError(f"circle detection needs a 2-D grey image, got shape {a.shape}")
    if a.dtype == np.uint8:
        return a
    f = a.astype(np.float64)
    fin = np.isfinite(f)
    if not fin.any():
        raise ValueError("image has no finite pixels")
    lo, hi = np.percentile(f[fin], [0.5, 99.5])
    f = np.clip((np.where(fin, f, lo) - lo) / max(hi - lo, 1e-12), 0, 1)
    return np.rint(f * 255).astype(np.uint8)


def refine_centers(gray: np.ndarray, centers: np.ndarray, radius_px: float) -> np.ndarray:
    """Ellipse-fit refinement of approximate blob centres (dark blobs on light)."""
    g = _gray8(gray)
    h, w = g.shape
    out = np.array(centers, np.float64, copy=True)
    half = int(np.ceil(1.6 * radius_px)) + 2
    for i, (cx, cy) in enumerate(out):
        x0, y0 = int(round(cx)) - half, int(round(cy)) - half
        if x0 < 0 or y0 < 0 or x0 + 2 * half + 1 > w or y0 + 2 * half + 1 > h:
            continue
        win = g[y0:y0 + 2 * half + 1, x0:x0 + 2 * half + 1]
        _, bw = cv2.threshold(win, 0, 255, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
        cnts, _ = cv2.findContours(bw, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not cnts:
            continue
        c = max(cnts, key=cv2.contourArea)
        if len(c) < 8:
            continue
        # sub-pixel edge: move each contour point to the half-level crossing along the
        # gradient (linear interpolation between the inside and outside neighbour)
        pts = c[:, 0, :].astype(np.float64)
        thr = float(win[bw > 0].mean() + win[bw == 0].mean()) / 2 if (bw == 0).any() else 128.0
        gx = cv2.Sobel(win.astype(np.float32), cv2.CV_32F, 1, 0, ksize=3)
        gy = cv2.Sobel(win.astype(np.float32), cv2.CV_32F, 0, 1, ksize=3)
        xi, yi = pts[:, 0].astype(int), pts[:, 1].astype(int)
        gxx, gyy = gx[yi, xi], gy[yi, xi]
        gn = np.hypot(gxx, gyy) + 1e-9
        nx, ny = gxx / gn, gyy / gn
        samp = []
        for tt in np.linspace(-2, 2, 9):
            xs = np.clip(pts[:, 0] + tt * nx, 0, win.shape[1] - 1.001)
            ys = np.clip(pts[:, 1] + tt * ny, 0, win.shape[0] - 1.001)
            samp.append(cv2.remap(win.astype(np.float32), xs.astype(np.float32)[None],
                                  ys.astype(np.float32)[None], cv2.INTER_LINEAR)[0])
        S = np.stack(samp, 1)                       # intensity along the normal
        tt = np.linspace(-2, 2, 9)
        sub = np.zeros(len(pts))
        for k in range(len(pts)):
            s = S[k] - thr
            j = np.flatnonzero(np.sign(s[:-1]) != np.sign(s[1:]))
            if j.size:
                j0 = j[np.argmin(np.abs(tt[j]))]
                sub[k] = tt[j0] + (tt[j0 + 1] - tt[j0]) * s[j0] / (s[j0] - s[j0 + 1])
        edge = pts + sub[:, None] * np.stack([nx, ny], 1)
        (ex, ey), axes, _ = cv2.fitEllipse(edge.astype(np.float32))
        if abs(ex + x0 - cx) < radius_px and abs(ey + y0 - cy) < radius_px and min(axes) > 2:
            out[i] = (ex + x0, ey + y0)
    return out


def detect_circle_grid(image: np.ndarray, cols: int, rows: int, refine: bool = True
                       ) -> np.ndarray:
    """Centres ``(rows * cols, 2)`` of a symmetric grid of dark circles, row by row.

    Raises ``ValueError`` when the grid is not found.
    """
    g = _gray8(image)
    params = cv2.SimpleBlobDetector_Params()
    params.minArea = 4
    params.maxArea = g.size / (cols * rows) * 2
    params.filterByInertia = False
    params.filterByConvexity = False
    params.minThreshold = 10
    params.maxThreshold = 230
    det = cv2.SimpleBlobDetector_create(params)
    ok, c = cv2.findCirclesGrid(g, (int(cols), int(rows)), flags=cv2.CALIB_CB_SYMMETRIC_GRID,
                                blobDetector=det)
    if not ok or c is None:
        raise ValueError(f"circle grid {cols}x{rows} not found in the image")
    c = c.reshape(-1, 2).astype(np.float64)
    if refine:
        sp = np.median(np.linalg.norm(np.diff(c.reshape(rows, cols, 2), axis=1), axis=-1))
        c = refine_centers(g, c, radius_px=0.3 * sp)
    return c


def surface_points_at(rig, points, valid, centers_px, radius_px: float,
                      min_points: int = 12) -> np.ndarray:
    """3D surface point under each pixel centre: local plane fit around it, ray hit.

    Uses the valid scan points within ``radius_px`` of the centre (the circle itself is
    usually invalid); NaN rows where too few points remain.
    """
    P = np.asarray(points, np.float64)
    V = np.asarray(valid, bool) & np.isfinite(P).all(-1)
    h, w = V.shape
    C = np.asarray(centers_px, np.float64).reshape(-1, 2)
    x, y = rig.camera.undistort_pixels(C[:, 0], C[:, 1])
    rays = np.stack([x, y, np.ones_like(x)], 1)
    out = np.full((len(C), 3), np.nan)
    r = int(np.ceil(radius_px))
    for i, (cu, cv_) in enumerate(C):
        u0, v0 = int(round(cu)), int(round(cv_))
        ys, xs = np.mgrid[max(0, v0 - r):min(h, v0 + r + 1), max(0, u0 - r):min(w, u0 + r + 1)]
        m = V[ys, xs] & ((xs - cu) ** 2 + (ys - cv_) ** 2 <= radius_px ** 2)
        if m.sum() < min_points:
            continue
        pl = fit_plane(P[ys[m], xs[m]])
        den = rays[i] @ pl.normal
        if abs(den) < 1e-12:
            continue
        out[i] = (-pl.d / den) * rays[i]
    return out


def match_to_truth(centers_px, truth_px, max_dist_px: float) -> np.ndarray:
    """Index of the detected centre nearest each projected truth centre (-1 if none)."""
    from scipy.spatial import cKDTree

    C = np.asarray(centers_px, float).reshape(-1, 2)
    T = np.asarray(truth_px, float).reshape(-1, 2)
    d, idx = cKDTree(C).query(T)
    idx = np.where(d <= max_dist_px, idx, -1)
    return idx
