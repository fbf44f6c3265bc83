"""A tiny stand-in camera for decoder tests that must not depend on the twin: each camera
pixel sees the projector at a known smooth (u, v) with gain, offset and Gaussian noise."""
from __future__ import annotations

import cv2
import numpy as np

from slgui.core.patterns import render_frame


def warp_maps(h=120, w=160):
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    U = 40 + xx * 5.8 + 3 * np.sin(yy / 30)
    V = 30 + yy * 5.9 + 2 * np.cos(xx / 40)
    return U, V


def capture(ps, U, V, gain=0.7, offset=20.0, sigma=1.0, seed=0, dtype=np.uint8, full=255):
    rng = np.random.default_rng(seed)
    out = {}
    for f in ps.frames:
        img = render_frame(ps, f.name).astype(np.float32) * (full / ps.max_level)
        cam = cv2.remap(img, U, V, cv2.INTER_LINEAR)
        cam = offset + gain * cam + rng.normal(0, sigma, cam.shape)
        out[f.name] = np.clip(np.rint(cam), 0, full).astype(dtype)
    return out
