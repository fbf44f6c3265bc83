"""Dot-grid target detection: sub-pixel dot centres, lattice indexing, eccentricity bias
(thesis 5.4.2 and 6.2: Edmund fixed-frequency grid, 62.5 um dots at 125 um pitch).

1. **Dots**: the image is split into dot and background classes (Otsu, polarity chosen
   automatically), every blob that does not touch the border gets a provisional ellipse,
   then ``n_rays`` rays from its centre locate the edge at sub-pixel precision (where the
   profile crosses half-way between the dot's and the local background's level), and a
   direct least-squares ellipse fit (Fitzgibbon et al. 1999, ``cv2.fitEllipseDirect``)
   through those edge points gives the centre.
2. **Indexing**: the two lattice directions come from the nearest-neighbour vectors; the
   lattice is grown breadth-first from the dot nearest the image centre, following the
   local spacing (perspective), stepping over missing dots, then every dot is re-indexed
   through a homography fitted to the indexed ones (robust to gaps and partial views;
   spurious blobs off the lattice are dropped). Indices are ``(col j, row i)``; ``j``
   grows with ``u`` (image x), ``i`` with ``v``. A fixed-frequency grid has no origin
   mark: index ``(0, 0)`` is the dot nearest the image centre unless re-based with
   :func:`align_indices` (the stage-moved reference table does this plane to plane).
3. **Eccentricity bias**: under perspective the centre of a circle's image ellipse is
   not the image of the circle's centre. With the board-to-image homography the exact
   image conic of every dot is ``H^-T C H^-1``; its centre minus the projected dot centre
   is the bias. When the largest bias exceeds ``bias_threshold`` (0.01 px) it is
   subtracted (iterated with a refitted homography).

Object points follow :mod:`slgui.core.calibration.boards` ("dots"): dot ``(j, i)`` at
``(j p, i p, 0)`` mm.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np
from scipy.spatial import cKDTree

__all__ = ["DotNotFoundError", "Dot", "DotGridDetection", "detect_dots", "index_grid",
           "detect_dot_grid", "eccentricity_bias", "align_indices", "find_dot_grid",
           "EDMUND_PITCH_MM", "EDMUND_DIAMETER_MM"]

EDMUND_PITCH_MM = 0.125
EDMUND_DIAMETER_MM = 0.0625


class DotNotFoundError(ValueError):
    """No usable dot grid in an image."""


@dataclass(frozen=True)
class Dot:
    """One detected dot: centre (u, v), ellipse axes (full lengths, px), angle (deg)."""

    u: float
    v: float
    major: float
    minor: float
    angle: float
    area: float
    edge_rms: float


@dataclass(frozen=True, eq=False)
class DotGridDetection:
    """Indexed dots of one image. ``image_points`` are bias-corrected when
    ``bias_corrected`` (else equal to ``raw_points``, the ellipse centres)."""

    image_points: np.ndarray          # (N, 2) float64
    raw_points: np.ndarray            # (N, 2) ellipse-fit centres
    indices: np.ndarray               # (N, 2) int64 (j, i)
    pitch: float
    diameter: float
    homography: np.ndarray            # board mm (x, y, 1) -> image px
    bias: np.ndarray                  # (N, 2) estimated eccentricity bias, px
    bias_corrected: bool
    dots: tuple = field(repr=False, default=())
    image_size: tuple = (0, 0)        # (width, height)
    rejected: int = 0

    @property
    def n(self) -> int:
        return int(self.indices.shape[0])

    @property
    def object_points(self) -> np.ndarray:
        j, i = self.indices[:, 0].astype(np.float64), self.indices[:, 1].astype(np.float64)
        return np.stack([j * self.pitch, i * self.pitch, np.zeros_like(j)], axis=1)

    @property
    def max_bias(self) -> float:
        return float(np.abs(self.bias).max()) if self.bias.size else 0.0

    def shifted(self, dj: int, di: int) -> "DotGridDetection":
        """The same detection with indices shifted by ``(dj, di)`` (homography updated)."""
        S = np.array([[1.0, 0, -dj * self.pitch], [0, 1.0, -di * self.pitch], [0, 0, 1.0]])
        return replace(self, indices=self.indices + np.array([dj, di]),
                       homography=self.homography @ S)

    def lookup(self, j: int, i: int) -> np.ndarray | None:
        m = (self.indices[:, 0] == j) & (self.indices[:, 1] == i)
        return self.image_points[m][0] if m.any() else None


# --------------------------------------------------------------------------- dots
def _to_float_grey(image: np.ndarray) -> np.ndarray:
    a = np.asarray(image)
    if a.ndim == 3:
        if a.shape[2] == 1:
            a = a[..., 0]
        elif a.shape[2] in (3, 4):
            a = cv2.cvtColor(np.ascontiguousarray(a[..., :3]).astype(np.float32), cv2.COLOR_BGR2GRAY)
        else:
            raise ValueError(f"image must be grey or colour, got shape {a.shape}")
    if a.ndim != 2 or a.size == 0:
        raise ValueError(f"image must be a 2-D array, got shape {a.shape}")
    g = a.astype(np.float32)
    if not np.isfinite(g).all():
        raise ValueError("image contains NaN or infinite values")
    return g


def _otsu_masks(g: np.ndarray, smooth: float) -> tuple[np.ndarray, float]:
    lo, hi = float(g.min()), float(g.max())
    if hi - lo <= 1e-9 * max(1.0, abs(hi)):
        raise DotNotFoundError("image is uniform: no dots")
    s = cv2.GaussianBlur(g, (0, 0), smooth) if smooth > 0 else g
    g8 = np.clip((s - lo) * (255.0 / (hi - lo)), 0, 255).astype(np.uint8)
    t, bright = cv2.threshold(g8, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    return bright > 0, lo + (t / 255.0) * (hi - lo)


def _blob_candidates(mask: np.ndarray, min_area: float, max_area: float):
    n, lab, stats, cent = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    H, W = mask.shape
    out = []
    for k in range(1, n):
        x, y, w, h, area = stats[k]
        if area < min_area or area > max_area:
            continue
        if x <= 1 or y <= 1 or x + w >= W - 1 or y + h >= H - 1:
            continue                       # touches the border: centre would be biased
        sub = (lab[y:y + h, x:x + w] == k).astype(np.uint8)
        cnts, _ = cv2.findContours(sub, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not cnts:
            continue
        c = max(cnts, key=len)
        if len(c) < 6:
            continue
        pts = c.reshape(-1, 2).astype(np.float64) + (x, y)
        out.append((pts, float(area)))
    return out


def _refine_dot(g: np.ndarray, pts: np.ndarray, area: float, n_rays: int, dark: bool) -> Dot | None:
    (cx, cy), (A, B), ang = cv2.fitEllipseDirect(pts.astype(np.float32))
    if not (np.isfinite([cx, cy, A, B]).all() and A > 0 and B > 0):
        return None
    a, b = max(A, B) / 2.0, min(A, B) / 2.0
    if b < 1.5 or a / b > 4.0:
        return None
    ell_area = np.pi * a * b
    if not 0.75 < area / ell_area < 1.3:
        return None                       # not elliptical (merged blobs, dust)
    H, W = g.shape
    t = np.deg2rad(ang)
    phi = np.linspace(0.0, 2 * np.pi, n_rays, endpoint=False)
    # ellipse radius along each ray direction
    ca, sa = np.cos(phi - t), np.sin(phi - t)
    rA, rB = A / 2.0, B / 2.0
    r_edge = 1.0 / np.sqrt((ca / rA) ** 2 + (sa / rB) ** 2)
    n_s = 48
    s = np.linspace(0.45, 1.6, n_s)
    rr = r_edge[:, None] * s[None, :]
    xs = cx + rr * np.cos(phi)[:, None]
    ys = cy + rr * np.sin(phi)[:, None]
    if xs.min() < 0 or ys.min() < 0 or xs.max() > W - 1 or ys.max() > H - 1:
        return None
    prof = cv2.remap(g, xs.astype(np.float32), ys.astype(np.float32), cv2.INTER_LINEAR)
    inner = np.median(prof[:, :6])
    outer = np.median(prof[:, -6:])
    if abs(outer - inner) < 1e-6:
        return None
    mid = 0.5 * (inner + outer)
    sign = 1.0 if outer > inner else -1.0
    q = sign * (prof - mid)            # rises through 0 at the edge
    edge = []
    for k in range(n_rays):
        row = q[k]
        idx = np.nonzero((row[:-1] < 0) & (row[1:] >= 0))[0]
        if idx.size == 0:
            continue
        # the crossing closest to the provisional edge (s = 1)
        m = idx[np.argmin(np.abs(s[idx] - 1.0))]
        f = row[m] / (row[m] - row[m + 1])
        r = rr[k, m] + f * (rr[k, m + 1] - rr[k, m])
        edge.append((cx + r * np.cos(phi[k]), cy + r * np.sin(phi[k])))
    if len(edge) < max(8, n_rays // 2):
        return None
    e = np.asarray(edge, np.float64)
    (ux, uy), (A2, B2), ang2 = cv2.fitEllipseDirect(e.astype(np.float32))
    if not np.isfinite([ux, uy, A2, B2]).all() or A2 <= 0 or B2 <= 0:
        return None
    # float32 fit: refit about the centre for precision
    (dx, dy), (A2, B2), ang2 = cv2.fitEllipseDirect((e - (ux, uy)).astype(np.float32))
    ux, uy = ux + dx, uy + dy
    # rms algebraic distance of the edge points to the fitted ellipse (px)
    t2 = np.deg2rad(ang2)
    x0, y0 = e[:, 0] - ux, e[:, 1] - uy
    xr = x0 * np.cos(t2) + y0 * np.sin(t2)
    yr = -x0 * np.sin(t2) + y0 * np.cos(t2)
    rho = np.sqrt((xr / (A2 / 2)) ** 2 + (yr / (B2 / 2)) ** 2)
    rms = float(np.sqrt(np.mean(((rho - 1) * 0.25 * (A2 + B2)) ** 2)))
    return Dot(u=float(ux), v=float(uy), major=float(max(A2, B2)), minor=float(min(A2, B2)),
               angle=float(ang2), area=float(np.pi * A2 * B2 / 4), edge_rms=rms)


def detect_dots(image: np.ndarray, polarity: str = "auto", min_area: float = 30.0,
                max_area: float | None = None, n_rays: int = 90, smooth: float = 1.0,
                max_edge_rms: float = 1.0) -> tuple[list[Dot], bool]:
    """Find elliptical dots; returns ``(dots, dark)`` (``dark``: dots darker than background).

    ``polarity``: ``"dark"``, ``"bright"`` or ``"auto"`` (the class with more valid,
    uniformly-sized ellipses). Raises :class:`DotNotFoundError` if none is found.
    """
    if polarity not in ("auto", "dark", "bright"):
        raise ValueError(f"polarity must be 'auto', 'dark' or 'bright', got {polarity!r}")
    if n_rays < 16:
        raise ValueError(f"n_rays must be >= 16, got {n_rays}")
    g = _to_float_grey(image)
    bright, _ = _otsu_masks(g, smooth)
    max_area = float(g.size) / 4.0 if max_area is None else float(max_area)
    results = {}
    for pol in (("dark", "bright") if polarity == "auto" else (polarity,)):
        dark = pol == "dark"
        cands = _blob_candidates(~bright if dark else bright, min_area, max_area)
        dots = []
        for pts, area in cands:
            d = _refine_dot(g, pts, area, n_rays, dark)
            if d is not None and d.edge_rms <= max_edge_rms:
                dots.append(d)
        if dots:
            # keep the dominant size class (the dots), reject odd blobs
            areas = np.array([d.area for d in dots])
            med = np.median(areas)
            dots = [d for d in dots if 0.5 * med <= d.area <= 2.0 * med]
        results[dark] = dots
    dark = max(results, key=lambda k: len(results[k]))
    if not results[dark]:
        raise DotNotFoundError("no dots found (no elliptical blobs clear of the image border)")
    return results[dark], dark


# --------------------------------------------------------------------------- indexing
def _fold(v: np.ndarray) -> np.ndarray:
    """Map vectors and their negatives to one half-plane (angle in [-90, 90) deg)."""
    f = v.copy()
    neg = (f[:, 0] < 0) | ((f[:, 0] == 0) & (f[:, 1] < 0))
    f[neg] *= -1
    return f


def _lattice_basis(P: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    tree = cKDTree(P)
    k = min(5, len(P))
    d, nb = tree.query(P, k=k)
    vecs = (P[nb[:, 1:]] - P[:, None, :]).reshape(-1, 2)
    lens = d[:, 1:].ravel()
    s = float(np.median(d[:, 1]))
    keep = (lens > 0.7 * s) & (lens < 1.3 * s)
    v = _fold(vecs[keep])
    ang = np.arctan2(v[:, 1], v[:, 0])                 # [-pi/2, pi/2]
    # dominant direction: circular mode with period pi
    grid = np.linspace(-np.pi / 2, np.pi / 2, 180, endpoint=False)
    dist = np.abs(((ang[None, :] - grid[:, None]) + np.pi / 2) % np.pi - np.pi / 2)
    score = (dist < np.deg2rad(8)).sum(axis=1)
    a1 = grid[np.argmax(score)]
    d1 = np.abs(((ang - a1) + np.pi / 2) % np.pi - np.pi / 2)
    m1 = d1 < np.deg2rad(15)
    m2 = d1 > np.deg2rad(35)
    if m1.sum() < 1 or m2.sum() < 1:
        raise DotNotFoundError("dots do not form a 2-D lattice (need at least 2 rows and 2 columns)")
    def signed(vs, a):
        u = np.array([np.cos(a), np.sin(a)])
        return np.where((vs @ u)[:, None] < 0, -vs, vs)

    e1 = np.median(signed(v[m1], a1), axis=0)
    v2 = v[m2]
    # second direction: its own mode
    ang2 = ang[m2]
    dist2 = np.abs(((ang2[None, :] - grid[:, None]) + np.pi / 2) % np.pi - np.pi / 2)
    a2 = grid[np.argmax((dist2 < np.deg2rad(8)).sum(axis=1))]
    m2b = np.abs(((ang2 - a2) + np.pi / 2) % np.pi - np.pi / 2) < np.deg2rad(15)
    e2 = np.median(signed(v2[m2b], a2), axis=0)
    # orient: ex closest to +u, ey closest to +v (right-handed in image coords)
    if abs(e1[0]) / np.linalg.norm(e1) < abs(e2[0]) / np.linalg.norm(e2):
        e1, e2 = e2, e1
    if e1[0] < 0:
        e1 = -e1
    if e2[1] < 0:
        e2 = -e2
    return e1, e2, s


def index_grid(points: np.ndarray, tol: float = 0.3, max_residual: float = 0.25):
    """Lattice indices ``(j, i)`` of dot centres (module docstring, step 2).

    Returns ``(indices (N, 2) int64 with -1 rows for rejected points, homography
    index->image (3x3))``. ``tol``: search radius as a fraction of the spacing;
    ``max_residual``: largest allowed distance (in lattice units) of a dot from its
    lattice node after the homography refit.
    """
    P = np.asarray(points, np.float64).reshape(-1, 2)
    N = len(P)
    if N < 4:
        raise DotNotFoundError(f"need at least 4 dots to index a grid, found {N}")
    e1, e2, s = _lattice_basis(P)
    tree = cKDTree(P)
    centre = P.mean(axis=0)
    seed = int(np.argmin(np.linalg.norm(P - centre, axis=1)))
    idx = np.full((N, 2), np.iinfo(np.int64).min, np.int64)
    idx[seed] = (0, 0)
    basis = {seed: (e1.copy(), e2.copy())}
    queue = [seed]
    r = tol * s
    while queue:
        cur = queue.pop(0)
        b1, b2 = basis[cur]
        for dj, di in ((1, 0), (-1, 0), (0, 1), (0, -1), (2, 0), (-2, 0), (0, 2), (0, -2)):
            pred = P[cur] + dj * b1 + di * b2
            dd, nb = tree.query(pred)
            if dd > r * max(abs(dj), abs(di)):
                continue
            target = (idx[cur, 0] + dj, idx[cur, 1] + di)
            if idx[nb, 0] != np.iinfo(np.int64).min:
                continue
            idx[nb] = target
            step = (P[nb] - P[cur])
            nb1, nb2 = b1.copy(), b2.copy()
            if dj:
                nb1 = step / dj
            else:
                nb2 = step / di
            basis[nb] = (nb1, nb2)
            queue.append(nb)
    found = idx[:, 0] != np.iinfo(np.int64).min
    if found.sum() < 4:
        raise DotNotFoundError("could not index the dot grid (fewer than 4 dots on a lattice)")
    # global refit: homography from lattice index to image, re-index every dot
    for _ in range(3):
        src = idx[found].astype(np.float64)
        if len(np.unique(src[:, 0])) < 2 or len(np.unique(src[:, 1])) < 2:
            raise DotNotFoundError("dot grid needs at least 2 rows and 2 columns")
        Hm, _ = cv2.findHomography(src, P[found], 0)
        if Hm is None:
            raise DotNotFoundError("dot grid homography failed (degenerate layout)")
        Hi = np.linalg.inv(Hm)
        q = np.c_[P, np.ones(N)] @ Hi.T
        q = q[:, :2] / q[:, 2:3]
        rnd = np.rint(q)
        res = np.linalg.norm(q - rnd, axis=1)
        new_found = res <= max_residual
        new_idx = rnd.astype(np.int64)
        # a lattice node claimed twice: keep the closer dot
        keys = {}
        for n in np.nonzero(new_found)[0]:
            key = (new_idx[n, 0], new_idx[n, 1])
            if key in keys and res[keys[key]] <= res[n]:
                new_found[n] = False
                continue
            if key in keys:
                new_found[keys[key]] = False
            keys[key] = n
        if new_found.sum() < 4:
            raise DotNotFoundError("dot grid does not fit a lattice")
        if np.array_equal(new_found, found) and np.array_equal(new_idx[found], idx[found]):
            break
        found, idx = new_found, np.where(new_found[:, None], new_idx, idx)
    # a real grid: dots sit on the nodes (tight residuals) and fill their bounding box
    ij = idx[found]
    span = (ij.max(axis=0) - ij.min(axis=0) + 1).prod()
    fill = found.sum() / float(span)
    if np.median(res[found]) > 0.08 or fill < 0.5:
        raise DotNotFoundError(f"blobs do not form a regular dot grid (median lattice residual "
                               f"{np.median(res[found]):.2f}, fill {fill:.2f})")
    out = np.where(found[:, None], idx, -1)
    out[~found] = -1
    return out, Hm, found


# --------------------------------------------------------------------------- bias
def _conic_centre(Q: np.ndarray) -> np.ndarray:
    A = np.array([[Q[0, 0], Q[0, 1]], [Q[1, 0], Q[1, 1]]])
    return np.linalg.solve(A, -Q[:2, 2])


def eccentricity_bias(H: np.ndarray, board_xy: np.ndarray, radius: float) -> np.ndarray:
    """Perspective bias (px) of ellipse centres of circles of ``radius`` (mm) at
    ``board_xy`` (N, 2) mm under the board->image homography ``H``:
    centre of the image conic ``H^-T C H^-1`` minus the image of the circle centre."""
    H = np.asarray(H, np.float64)
    Hi = np.linalg.inv(H)
    out = np.empty((len(board_xy), 2))
    for n, (X, Y) in enumerate(np.asarray(board_xy, np.float64)):
        C = np.array([[1.0, 0.0, -X], [0.0, 1.0, -Y], [-X, -Y, X * X + Y * Y - radius * radius]])
        Q = Hi.T @ C @ Hi
        c = _conic_centre(Q)
        p = H @ np.array([X, Y, 1.0])
        out[n] = c - p[:2] / p[2]
    return out


# --------------------------------------------------------------------------- top level
def detect_dot_grid(image: np.ndarray, pitch: float = EDMUND_PITCH_MM,
                    diameter: float | None = EDMUND_DIAMETER_MM, polarity: str = "auto",
                    correct_bias: bool = True, bias_threshold: float = 0.01,
                    min_dots: int = 4, **dot_kw) -> DotGridDetection:
    """Detect, index and (if the bias exceeds ``bias_threshold`` px) bias-correct a dot grid.

    ``diameter=None`` estimates the dot diameter from the ellipse areas. Raises
    :class:`DotNotFoundError` (a ``ValueError``) if fewer than ``min_dots`` dots index.
    """
    if not pitch > 0:
        raise ValueError(f"dot pitch must be > 0 mm, got {pitch}")
    if diameter is not None and not 0 < diameter < pitch:
        raise ValueError(f"dot diameter must be in (0, pitch), got {diameter}")
    g = _to_float_grey(image)
    dots, _ = detect_dots(g, polarity=polarity, **dot_kw)
    P = np.array([(d.u, d.v) for d in dots])
    idx, Hidx, found = index_grid(P)
    if found.sum() < min_dots:
        raise DotNotFoundError(f"only {int(found.sum())} dots indexed, need {min_dots}")
    dots_f = tuple(d for d, f in zip(dots, found) if f)
    P, idx = P[found], idx[found]
    S = np.diag([1.0 / pitch, 1.0 / pitch, 1.0])
    H = Hidx @ S                                       # board mm -> image
    xy = idx.astype(np.float64) * pitch
    if diameter is None:
        # image area of a dot ~ |det J_H| * pi r^2 (local Jacobian at the dot)
        areas = np.array([d.area for d in dots_f])
        jac = []
        for (X, Y) in xy:
            w = H[2] @ (X, Y, 1.0)
            J = (H[:2, :2] * w - np.outer(H[:2] @ (X, Y, 1.0), H[2, :2])) / (w * w)
            jac.append(abs(np.linalg.det(J)))
        diameter = float(2 * np.sqrt(np.median(areas / np.array(jac)) / np.pi))
    radius = diameter / 2.0
    bias = eccentricity_bias(H, xy, radius)
    corrected = False
    pts = P.copy()
    if correct_bias and np.abs(bias).max() > bias_threshold:
        corrected = True
        for _ in range(3):
            pts = P - bias
            H, _ = cv2.findHomography(xy, pts, 0)
            new_bias = eccentricity_bias(H, xy, radius)
            if np.abs(new_bias - bias).max() < 1e-4:
                bias = new_bias
                break
            bias = new_bias
        pts = P - bias
    else:
        H, _ = cv2.findHomography(xy, P, 0)
    h, w = g.shape
    return DotGridDetection(image_points=pts, raw_points=P, indices=idx, pitch=float(pitch),
                            diameter=float(diameter), homography=H, bias=bias,
                            bias_corrected=corrected, dots=dots_f, image_size=(w, h),
                            rejected=len(dots) - len(dots_f))


def align_indices(det: DotGridDetection, reference: DotGridDetection,
                  tol_fraction: float = 0.3) -> DotGridDetection:
    """Shift ``det``'s indices so the dots that coincide (within ``tol_fraction`` of the
    spacing) with ``reference`` dots get the reference's indices (same physical dot in
    two images of a target that moved less than a third of the pitch)."""
    if det.n == 0 or reference.n == 0:
        raise DotNotFoundError("cannot align indices of an empty detection")
    tree = cKDTree(reference.image_points)
    spacing = float(np.median(cKDTree(det.image_points).query(det.image_points, k=2)[0][:, 1])) \
        if det.n > 1 else 1.0
    dd, nb = tree.query(det.image_points)
    ok = dd < tol_fraction * spacing
    if not ok.any():
        raise DotNotFoundError("no dot of this image coincides with the reference image's dots "
                               "(target moved more than a third of the pitch?)")
    shifts = reference.indices[nb[ok]] - det.indices[ok]
    vals, counts = np.unique(shifts, axis=0, return_counts=True)
    dj, di = vals[np.argmax(counts)]
    return det.shifted(int(dj), int(di))


def find_dot_grid(gray: np.ndarray, pattern_size: tuple[int, int], pitch: float = 1.0):
    """Hook for ``slgui.core.calibration.detect``: the ``cols x rows`` dot block nearest the
    image centre as ``(cols*rows, 2)`` points in row-major order, or ``None``.

    A fixed-frequency grid has no origin, so any complete block is a valid board.
    """
    cols, rows = (int(pattern_size[0]), int(pattern_size[1]))
    try:
        det = detect_dot_grid(gray, pitch=pitch, diameter=None)
    except DotNotFoundError:
        return None
    have = {(int(j), int(i)): n for n, (j, i) in enumerate(det.indices)}
    jmin, imin = det.indices.min(axis=0)
    jmax, imax = det.indices.max(axis=0)
    c = np.array([det.image_size[0] / 2.0, det.image_size[1] / 2.0])
    best, best_d = None, np.inf
    for j0 in range(jmin, jmax - cols + 2):
        for i0 in range(imin, imax - rows + 2):
            ids = [have.get((j0 + a, i0 + b)) for b in range(rows) for a in range(cols)]
            if any(x is None for x in ids):
                continue
            pts = det.image_points[ids]
            d = float(np.linalg.norm(pts.mean(axis=0) - c))
            if d < best_d:
                best, best_d = pts, d
    return best
