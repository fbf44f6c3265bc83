"""Per-frame rendering: projector light -> optical image on the sensor (relative units).

``optical_image`` turns a projector command image into the camera's irradiance image for
one :class:`~slgui.sim.view.View`: projector response (gamma / curve, black level),
projector blur (static pixel fill/lens blur plus depth-dependent defocus, per sub-sample),
pattern jitter, pixel integration over the sub-samples, ambient light, and camera blur
(static plus depth-dependent defocus). The sensor model turns it into a noisy frame.
"""
from __future__ import annotations

import numpy as np

from .kernels import integrate
from .optics import blur_levels, gaussian_blur, level_index, variable_blur

__all__ = ["optical_image", "projector_sigma", "camera_sigma"]


def projector_sigma(twin, view, proj_focus: float) -> np.ndarray:
    """Projector blur sigma (projector pixels) per sub-sample, ``(N, S)`` float32."""
    key = ("psig", float(proj_focus))
    if key not in view.cache:
        static = float(twin.projector_blur_px)
        if twin.projector_focus.enabled:
            delta = view.pd0 - np.float32(proj_focus) * view.pk
            sig = twin.projector_focus.sigma_px(delta, view.pscale)
            sig = np.sqrt(sig * sig + np.float32(static * static))
        else:
            sig = np.full(view.su.shape, static, np.float32)
        sig = np.where(view.sw > 0, sig, np.nan).astype(np.float32)
        view.cache[key] = sig
    return view.cache[key]


def camera_sigma(twin, view, focus: float) -> np.ndarray | None:
    """Camera blur sigma (camera pixels) per pixel ``(H, W)``, or None if sharp."""
    key = ("csig", float(focus))
    if key not in view.cache:
        static = float(twin.camera_blur_px)
        if twin.camera_focus.enabled:
            delta = view.cd0 - np.float32(focus) * view.ck
            sig = twin.camera_focus.sigma_px(np.nan_to_num(delta, nan=0.0), view.cscale)
            sig = np.sqrt(sig * sig + np.float32(static * static))
            sig = np.where(np.isfinite(view.cd0), sig, np.float32(static))
        elif static > 0:
            sig = np.full(view.cd0.shape, static, np.float32)
        else:
            sig = None
        view.cache[key] = None if sig is None else sig.reshape(view.shape).astype(np.float32)
    return view.cache[key]


def _projector_levels(twin, view, proj_focus):
    key = ("plev", float(proj_focus))
    if key not in view.cache:
        sig = projector_sigma(twin, view, proj_focus)
        finite = sig[np.isfinite(sig)]
        if finite.size == 0:
            view.cache[key] = (np.array([0.0]), None, None)
        else:
            levels = blur_levels(float(finite.min()), float(finite.max()), ratio=1.25)
            if len(levels) == 1:
                view.cache[key] = (levels, None, None)
            else:
                lvl, frac = level_index(np.nan_to_num(sig, nan=float(levels[0])), levels)
                view.cache[key] = (levels, lvl, frac)
    return view.cache[key]


def optical_image(twin, view, light: np.ndarray, focus: float = 0.0, proj_focus: float = 0.0,
                  jitter=(0.0, 0.0)) -> np.ndarray:
    """Relative irradiance image ``(H, W)`` float32 for the emitted projector light
    ``light`` (``(Hp, Wp)`` float32, 1 = white)."""
    levels, lvl, frac = _projector_levels(twin, view, proj_focus)
    if len(levels) == 1:
        stack = gaussian_blur(light, float(levels[0]))[None]
    else:
        stack = np.stack([gaussian_blur(light, float(s)) for s in levels])
    irr = integrate(stack, view.su, view.sv, view.sw, float(jitter[0]), float(jitter[1]),
                    lvl, frac, nearest=twin.projector_pixel == "nearest",
                    fill=twin.fill_factor)
    if twin.ambient:
        irr += np.float32(twin.ambient) * view.amb
    img = irr.reshape(view.shape)
    sig = camera_sigma(twin, view, focus)
    if sig is not None:
        img = variable_blur(img, sig)
    return img
