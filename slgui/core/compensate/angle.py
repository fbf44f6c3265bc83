"""Optimal fringe angle (thesis 4.3.2, eq. 19).

A depth change moves a camera pixel's projector correspondence along the epipolar
direction ``(du, dv)``. Fringes whose coordinate ``s = u cos(a) + v sin(a)`` runs along
that direction see the largest phase change per unit depth (optimal angle); fringes
perpendicular to it see none (pessimal angle: the iso-phase planes contain the camera
rays and the depth is undetermined).

The thesis measures ``du`` and ``dv`` as the absolute-phase differences of vertical and
horizontal fringe patterns between a raised 5 mm block and the reference plane and takes
``phi_o = atan(dtheta_V / dtheta_H)`` (eq. 19), reporting 81 degrees (optimal) and -8
degrees (pessimal) from the horizontal. Here the differences are taken in projector
pixels (so unequal fringe periods of the two sets do not bias the ratio) and the
direction is the principal axis of all ``(du, dv)`` samples on the block, which is
insensitive to their sign and robust to noise.

Two conventions are reported:

* ``pattern_angle_deg`` -- slgui's fringe angle for ``make_preset(..., angle_deg=...)``
  (``s`` direction; 0 = vertical fringes encoding ``u``), in ``(-90, 90]``;
* ``thesis_angle_deg`` -- eq. 19's angle of the fringe *lines* from the horizontal,
  counter-clockwise on the projector image viewed with y up (vertical fringes = 90).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FringeAngle", "optimal_fringe_angle", "optimal_angle_from_scans",
           "angle_sensitivity", "wrap_angle"]


def wrap_angle(a_deg: float) -> float:
    """Angle modulo 180 degrees into ``(-90, 90]``."""
    a = math.fmod(float(a_deg), 180.0)
    if a <= -90.0:
        a += 180.0
    elif a > 90.0:
        a -= 180.0
    return a


@dataclass(frozen=True)
class FringeAngle:
    pattern_angle_deg: float       # optimal, slgui convention
    pessimal_pattern_angle_deg: float
    thesis_angle_deg: float        # optimal, eq. 19 convention (fringe lines, y up)
    thesis_pessimal_deg: float
    du: float                      # median |displacement| along u (projector px)
    dv: float                      # along v, signed consistently with du
    n_pixels: int
    vertical_sensitivity: float    # fraction of the optimal phase change vertical fringes get

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def angle_sensitivity(pattern_angle_deg: float, du: float, dv: float) -> float:
    """Phase-change fraction ``|du cos a + dv sin a| / |(du, dv)|`` at a fringe angle."""
    a = math.radians(pattern_angle_deg)
    n = math.hypot(du, dv)
    if n == 0:
        raise ValueError("zero displacement: the block did not move the correspondence")
    return abs(du * math.cos(a) + dv * math.sin(a)) / n


def _masked_mean(a: np.ndarray, size: int) -> np.ndarray:
    """Box mean over finite values only (normalised convolution); NaN where none."""
    import cv2

    fin = np.isfinite(a)
    num = cv2.blur(np.where(fin, a, 0.0), (size, size), borderType=cv2.BORDER_REFLECT)
    den = cv2.blur(fin.astype(np.float64), (size, size), borderType=cv2.BORDER_REFLECT)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0.5, num / den, np.nan)


def optimal_fringe_angle(du, dv, mask=None, min_shift_px: float = 0.5,
                         smooth: int = 5) -> FringeAngle:
    """Eq. 19 from per-pixel correspondence shifts ``du``, ``dv`` (block minus plane, px).

    The shift maps are averaged over ``smooth`` x ``smooth`` pixels (phase noise
    of coarse patterns is comparable to the shift of a small block); pixels whose
    filtered shift is below ``min_shift_px`` and below half of the largest shifts (the
    95th percentile) -- i.e. off the block -- or NaN are ignored.
    """
    du = np.asarray(du, dtype=np.float64)
    dv = np.asarray(dv, dtype=np.float64)
    if du.shape != dv.shape:
        raise ValueError(f"du {du.shape} and dv {dv.shape} differ in shape")
    if smooth > 1 and du.ndim == 2:
        du = _masked_mean(du, int(smooth))
        dv = _masked_mean(dv, int(smooth))
    m = np.isfinite(du) & np.isfinite(dv)
    if mask is not None:
        m &= np.asarray(mask, bool)
    mag = np.hypot(du, dv)
    big = float(np.percentile(mag[m], 95)) if m.any() else 0.0
    m &= mag >= max(min_shift_px, 0.5 * big)
    n = int(m.sum())
    if n < 10:
        raise ValueError(f"only {n} pixels show a correspondence shift >= {min_shift_px} px: "
                         "the raised block must be visible in both scans")
    a, b = du[m], dv[m]
    M = np.array([[a @ a, a @ b], [a @ b, b @ b]])
    w, V = np.linalg.eigh(M)
    d = V[:, 1]
    # sign: make the majority of samples project positively
    if np.median(a * d[0] + b * d[1]) < 0:
        d = -d
    opt = wrap_angle(math.degrees(math.atan2(d[1], d[0])))
    pes = wrap_angle(opt + 90.0)
    proj = a * d[0] + b * d[1]
    amp = float(np.median(proj))
    thesis_opt = wrap_angle(90.0 - opt)
    thesis_pes = wrap_angle(90.0 - pes)
    return FringeAngle(pattern_angle_deg=opt, pessimal_pattern_angle_deg=pes,
                       thesis_angle_deg=thesis_opt, thesis_pessimal_deg=thesis_pes,
                       du=amp * d[0], dv=amp * d[1], n_pixels=n,
                       vertical_sensitivity=abs(d[0]))


def optimal_angle_from_scans(corr_plane, corr_block, min_shift_px: float = 0.5) -> FringeAngle:
    """Eq. 19 from decoded scans (``u`` and ``v`` channels) of the plane and the block."""
    for c, what in ((corr_plane, "plane"), (corr_block, "block")):
        if c.u is None or c.v is None:
            raise ValueError(f"the {what} scan needs both vertical (u) and horizontal (v) "
                             "fringes decoded (e.g. preset 'thesis-xy')")
    if corr_plane.shape != corr_block.shape:
        raise ValueError("plane and block scans differ in size")
    du = corr_block.u.astype(np.float64) - corr_plane.u
    dv = corr_block.v.astype(np.float64) - corr_plane.v
    return optimal_fringe_angle(du, dv, min_shift_px=min_shift_px)
