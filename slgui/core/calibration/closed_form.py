"""Closed-form initial intrinsics from plane homographies, and pose-diversity checks.

OpenCV's ``calibrateCamera`` starts from a principal point at the image centre. A DLP
projector's principal point sits near (or beyond) the bottom edge of the DMD (thesis
3.2.3: the projector throws its image upwards at an 11 degree offset), so we also start
from Zhang's closed-form solution, which estimates the principal point freely, and keep
whichever start converges to the lower error.
"""
from __future__ import annotations

import cv2
import numpy as np

__all__ = ["plane_homographies", "zhang_intrinsics", "board_normals", "max_tilt_difference_deg"]


def plane_homographies(object_points: list[np.ndarray],
                       image_points: list[np.ndarray]) -> list[np.ndarray]:
    """Homography board-plane (X, Y) -> pixels for each view (least squares, normalised)."""
    out = []
    for obj, img in zip(object_points, image_points):
        if len(obj) < 4:
            raise ValueError(f"a view has {len(obj)} points; at least 4 are needed")
        H, _ = cv2.findHomography(np.asarray(obj)[:, :2].astype(np.float64),
                                  np.asarray(img).astype(np.float64), 0)
        if H is None:
            raise ValueError("board points of a view are degenerate (collinear?)")
        out.append(H / H[2, 2])
    return out


def _v(H: np.ndarray, i: int, j: int) -> np.ndarray:
    h = H.T
    return np.array([h[i, 0] * h[j, 0], h[i, 0] * h[j, 1] + h[i, 1] * h[j, 0],
                     h[i, 1] * h[j, 1], h[i, 2] * h[j, 0] + h[i, 0] * h[j, 2],
                     h[i, 2] * h[j, 1] + h[i, 1] * h[j, 2], h[i, 2] * h[j, 2]])


def zhang_intrinsics(homographies: list[np.ndarray], image_size: tuple[int, int]) -> np.ndarray | None:
    """Zhang's closed-form ``K`` (zero skew) from >= 3 homographies, or None if ill-posed.

    Pixel coordinates are normalised first (Hartley) so the linear system is well scaled.
    """
    if len(homographies) < 3:
        return None
    w, h = image_size
    s = 2.0 / (w + h)
    N = np.array([[s, 0, -s * w / 2], [0, s, -s * h / 2], [0, 0, 1.0]])
    rows = []
    for H in homographies:
        Hn = N @ H
        rows += [_v(Hn, 0, 1), _v(Hn, 0, 0) - _v(Hn, 1, 1)]
    rows.append(np.array([0, 1.0, 0, 0, 0, 0]))        # zero skew
    V = np.asarray(rows)
    _, sv, vt = np.linalg.svd(V)
    b = vt[-1]
    if sv[-2] < 1e-9 * sv[0]:
        return None
    B11, B12, B22, B13, B23, B33 = b
    den = B11 * B22 - B12 * B12
    if abs(den) < 1e-300 or abs(B11) < 1e-300:
        return None
    v0 = (B12 * B13 - B11 * B23) / den
    lam = B33 - (B13 * B13 + v0 * (B12 * B13 - B11 * B23)) / B11
    alpha2 = lam / B11
    beta2 = lam * B11 / den
    if not (alpha2 > 0 and beta2 > 0):
        return None
    alpha, beta = np.sqrt(alpha2), np.sqrt(beta2)
    u0 = -B13 * alpha2 / lam
    Kn = np.array([[alpha, 0, u0], [0, beta, v0], [0, 0, 1.0]])
    K = np.linalg.inv(N) @ Kn
    K /= K[2, 2]
    K[0, 1] = 0.0
    if not np.isfinite(K).all() or K[0, 0] <= 0 or K[1, 1] <= 0:
        return None
    return K


def board_normals(homographies: list[np.ndarray], K: np.ndarray) -> np.ndarray:
    """Unit normal of each board in the device frame, ``(n, 3)``, from ``H = K [r1 r2 t]``."""
    Ki = np.linalg.inv(K)
    out = []
    for H in homographies:
        M = Ki @ H
        r1, r2 = M[:, 0], M[:, 1]
        n = np.cross(r1, r2)
        n /= np.linalg.norm(n)
        out.append(n * np.sign(n[2] or 1.0))
    return np.asarray(out)


def max_tilt_difference_deg(homographies: list[np.ndarray], image_size: tuple[int, int],
                            K: np.ndarray | None = None) -> float:
    """Largest angle between any two board normals.

    Parallel boards give ~0 whatever ``K`` is used (their homographies share the first
    two columns up to scale and in-plane rotation), so a nominal ``K`` (focal = image
    diagonal, centred principal point) suffices to detect the degenerate case.
    """
    if K is None:
        w, h = image_size
        f = float(np.hypot(w, h))
        K = np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1.0]])
    n = board_normals(homographies, K)
    c = np.clip(n @ n.T, -1.0, 1.0)
    return float(np.degrees(np.arccos(c.min())))
