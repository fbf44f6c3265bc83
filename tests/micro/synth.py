"""Synthetic images for the micro tests, drawn directly (no twin): dot grids under a
homography with exact ground truth, and focus stacks of a textured, sloped surface."""
from __future__ import annotations

import cv2
import numpy as np


def perspective_homography(f_px: float, R: np.ndarray, t: np.ndarray, c: tuple[float, float]):
    """Board (x, y mm, z=0) -> image homography of a pinhole camera ``K [r1 r2 t]``."""
    K = np.array([[f_px, 0, c[0]], [0, f_px, c[1]], [0, 0, 1.0]])
    return K @ np.c_[R[:, 0], R[:, 1], t]


def rot(ax_deg: float, ay_deg: float, az_deg: float = 0.0) -> np.ndarray:
    R, _ = cv2.Rodrigues(np.deg2rad([ax_deg, 0, 0]))
    R2, _ = cv2.Rodrigues(np.deg2rad([0, ay_deg, 0]))
    R3, _ = cv2.Rodrigues(np.deg2rad([0, 0, az_deg]))
    return R3 @ R2 @ R


def render_dot_grid(H: np.ndarray, shape: tuple[int, int], pitch: float, diameter: float,
                    ss: int = 6, dark: float = 0.15, light: float = 0.85, blur: float = 0.0,
                    noise: float = 0.0, missing=(), rng=None) -> np.ndarray:
    """Anti-aliased image of dots of ``diameter`` at ``(j p, i p)`` seen through ``H``
    (board mm -> pixel). ``missing``: (j, i) dots left out. Returns float32 in [0, 1]."""
    h, w = shape
    Hi = np.linalg.inv(H)
    acc = np.zeros(shape, np.float64)
    off = (np.arange(ss) + 0.5) / ss - 0.5
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    r2 = (diameter / 2.0) ** 2
    miss = {tuple(m) for m in missing}
    for oy in off:
        for ox in off:
            q = Hi @ np.stack([(u + ox).ravel(), (v + oy).ravel(), np.ones(h * w)])
            x, y = q[0] / q[2], q[1] / q[2]
            j, i = np.rint(x / pitch), np.rint(y / pitch)
            inside = (x - j * pitch) ** 2 + (y - i * pitch) ** 2 < r2
            if miss:
                for (mj, mi) in miss:
                    inside &= ~((j == mj) & (i == mi))
            acc += inside.reshape(shape)
    frac = acc / (ss * ss)
    img = light + (dark - light) * frac
    if blur > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur)
    if noise > 0:
        rng = np.random.default_rng(0) if rng is None else rng
        img = img + rng.normal(0, noise, img.shape)
    return img.astype(np.float32)


def true_centres(H: np.ndarray, indices: np.ndarray, pitch: float) -> np.ndarray:
    xy = np.c_[indices.astype(np.float64) * pitch, np.ones(len(indices))]
    p = xy @ H.T
    return p[:, :2] / p[:, 2:3]


def texture(shape, seed=0, scale=2.0) -> np.ndarray:
    """Rich random texture in [0.1, 0.9] (smoothed noise)."""
    rng = np.random.default_rng(seed)
    t = cv2.GaussianBlur(rng.random(shape).astype(np.float32), (0, 0), scale)
    t = (t - t.min()) / (t.max() - t.min())
    return (0.1 + 0.8 * t).astype(np.float32)


def blur_stack(image: np.ndarray, depth: np.ndarray, K: int, blur_per_slice: float = 1.2,
               min_sigma: float = 0.3) -> np.ndarray:
    """K slices: slice k blurs pixel x with sigma = blur_per_slice * |depth(x) - k|
    (depth in slice units), by interpolating between precomputed Gaussian blur levels."""
    sig_levels = np.r_[0.0, np.geomspace(min_sigma, blur_per_slice * K + 1, 24)]
    blurred = [image.astype(np.float32)] + [cv2.GaussianBlur(image.astype(np.float32), (0, 0), s)
                                            for s in sig_levels[1:]]
    B = np.stack(blurred)
    out = []
    for k in range(K):
        sig = blur_per_slice * np.abs(depth - k)
        i = np.clip(np.searchsorted(sig_levels, sig) - 1, 0, len(sig_levels) - 2)
        lo, hi = sig_levels[i], sig_levels[i + 1]
        t = np.clip((sig - lo) / (hi - lo), 0, 1)
        yy, xx = np.indices(depth.shape)
        out.append(((1 - t) * B[i, yy, xx] + t * B[i + 1, yy, xx]).astype(np.float32))
    return np.stack(out)


def slope_depth(shape, K: int, margin: float = 0.5) -> np.ndarray:
    """Depth (slice units) rising left to right from ``margin`` to ``K - 1 - margin``."""
    h, w = shape
    x = np.linspace(margin, K - 1 - margin, w, dtype=np.float32)
    return np.broadcast_to(x, shape).copy()


def to_u8(a: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(a * 255.0), 0, 255).astype(np.uint8)


def micro_devices(k1c: float = 2e-6, k1p: float = -3e-6):
    """A camera and a projector microscope model like the thesis rig (20.5x camera at
    ~20 mm, 16.6x projector at ~36 mm, 30 deg apart), grid frame = world."""
    from slgui.core.micro import MicroscopeModel

    Rc = rot(180 + 1.0, 0.8, 0.5)
    cam = MicroscopeModel(2048, 2048, 0.0055, 10.0, 10.0, 400.0, 1030.0, 1015.0, k1=k1c,
                          sx=1.0004, R=Rc, T=np.array([0.02, -0.03, 20.0]))
    Cp = np.array([-np.sin(np.deg2rad(30)) * 36.0, 0.0, -np.cos(np.deg2rad(30)) * 36.0])
    zc = -Cp / np.linalg.norm(Cp)
    xc = np.cross([0, 1, 0], zc)
    xc /= np.linalg.norm(xc)
    yc = np.cross(zc, xc)
    Rp = np.vstack([xc, yc, zc])
    proj = MicroscopeModel(1024, 768, 0.0108, 10.0, 26.0, 587.6, 512.0, 384.0, k1=k1p, sx=1.0,
                           R=Rp, T=-Rp @ Cp)
    return cam, proj


def stage_grid(cols=4, rows=4, planes=20, step=0.01):
    """(grid_xy, stage, index) of ``cols x rows`` dots (centred) on ``planes`` stage steps."""
    j, i = np.meshgrid(np.arange(cols) - cols // 2, np.arange(rows) - rows // 2)
    idx = np.c_[j.ravel(), i.ravel()]
    s = np.repeat(np.arange(planes) * step, len(idx))
    idx = np.tile(idx, (planes, 1))
    return idx * 0.125, s, idx
