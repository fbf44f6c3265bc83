"""Parametric microscope model of a camera or projector (thesis 5.4.2, eqs 36-44).

An infinity-corrected objective of focal length ``f_m`` with a tube lens; the object
plane lies ``d`` in front of the objective's front focal plane and the sensor (or DMD)
sits at the tube length ``d_tube`` behind it. With the object small against the working
distance and parallel to the image plane (thesis assumption):

- eq. 36: the object distance is ``t_z = f_m + d``;
- eq. 37: the magnification is ``M = (d_tube + f_m) / (f_m + d)``;
- eqs 38-40: perspective projection ``u = f X/Z, v = f Y/Z`` of the device-frame point
  ``X = R X_w + T``, with the image distance ``f = f_m + d_tube`` (eqs 47-48 substitute
  it for the focal length; the thesis' right-hand side "t_x f_m" is read as ``t_x f``);
- eqs 41-42: radial distortion (Tsai's form, distorted -> undistorted, sensor mm about
  the principal point): ``x_u = x_d (1 + k1 r_d^2)``;
- eqs 43-44: pixels ``u = sx x_d / du + u0``, ``v = y_d / dv + v0`` (``du``, ``dv``: pixel
  pitch; ``sx``: horizontal scale factor).

The data determine only ``f`` and ``t_z``, not ``f_m`` on its own: ``f_m`` is the
objective's catalogue focal length (a fixed prior); ``d`` and ``d_tube`` follow from it.

:meth:`MicroscopeModel.to_lens` gives the equivalent OpenCV pinhole model
(``fx = sx f / du``, ``fy = f / dv``, and ``dist = (-kappa, 3 kappa^2, 0, 0, -12 kappa^3)``
with ``kappa = k1 f^2``, the series inverse of eq. 41 in normalised coordinates, exact to
``O(kappa^4 r^8)``), so triangulation and the rig file work unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from ..lens import Lens

__all__ = ["MicroscopeModel", "rotation_from_rvec", "rvec_from_rotation"]


def rotation_from_rvec(rvec) -> np.ndarray:
    R, _ = cv2.Rodrigues(np.asarray(rvec, np.float64).reshape(3, 1))
    return R


def rvec_from_rotation(R) -> np.ndarray:
    r, _ = cv2.Rodrigues(np.asarray(R, np.float64))
    return r.ravel()


@dataclass(frozen=True, eq=False)
class MicroscopeModel:
    """Intrinsics (f_m, d, d_tube, principal point, k1, sx, pixel pitch) and pose (R, T:
    world -> device, eq. 40) of one microscope-coupled device."""

    width: int
    height: int
    pixel_size: float           # du = dv, mm (camera 5.5 um, DMD 10.8 um)
    f_m: float                  # objective focal length, mm (catalogue prior)
    d: float                    # object plane to front focal plane, mm
    d_tube: float               # tube length, mm
    u0: float
    v0: float
    k1: float = 0.0             # eq. 41, 1/mm^2 in sensor coordinates
    sx: float = 1.0
    R: np.ndarray = None        # world -> device rotation
    T: np.ndarray = None        # world -> device translation, mm

    def __post_init__(self):
        for name in ("pixel_size", "f_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"microscope model: {name} must be > 0, got {getattr(self, name)}")
        if not self.f_m + self.d_tube > 0 or not self.f_m + self.d > 0:
            raise ValueError("microscope model: f_m + d_tube and f_m + d must be > 0")
        if not self.sx > 0:
            raise ValueError(f"microscope model: sx must be > 0, got {self.sx}")
        vals = [self.d, self.d_tube, self.u0, self.v0, self.k1, self.sx]
        if not np.isfinite(vals).all():
            raise ValueError("microscope model: parameters must be finite")
        R = np.eye(3) if self.R is None else np.asarray(self.R, np.float64)
        T = np.zeros(3) if self.T is None else np.asarray(self.T, np.float64).ravel()
        if R.shape != (3, 3) or np.abs(R @ R.T - np.eye(3)).max() > 1e-6:
            raise ValueError("microscope model: R must be a rotation matrix")
        if T.shape != (3,):
            raise ValueError("microscope model: T must have 3 values")
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "T", T)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))

    # -- derived (eqs 36-37) ----------------------------------------------------------------
    @property
    def f(self) -> float:
        """Image distance ``f_m + d_tube`` (mm): the pinhole focal length (eqs 47-48)."""
        return self.f_m + self.d_tube

    @property
    def t_z(self) -> float:
        """Object distance ``f_m + d`` (eq. 36)."""
        return self.f_m + self.d

    @property
    def M(self) -> float:
        """Magnification ``(d_tube + f_m) / (f_m + d)`` (eq. 37)."""
        return self.f / self.t_z

    @property
    def kappa(self) -> float:
        """``k1 f^2``: eq. 41's coefficient in normalised (x = X/Z) coordinates."""
        return self.k1 * self.f ** 2

    def with_(self, **kw) -> "MicroscopeModel":
        return replace(self, **kw)

    # -- projection (eqs 38-44) -------------------------------------------------------------
    def to_device(self, X_world: np.ndarray) -> np.ndarray:
        return np.asarray(X_world, np.float64) @ self.R.T + self.T

    def project(self, X_world: np.ndarray) -> np.ndarray:
        """World points ``(..., 3)`` -> pixels ``(..., 2)`` (eqs 38-44); NaN behind the device."""
        Xc = self.to_device(X_world)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(Xc[..., 2] > 0, Xc[..., 2], np.nan)
            xu = self.f * Xc[..., 0] / z           # eqs 38-39, sensor mm
            yu = self.f * Xc[..., 1] / z
        xd, yd = self._distort(xu, yu)
        u = self.sx * xd / self.pixel_size + self.u0      # eq. 43
        v = yd / self.pixel_size + self.v0                # eq. 44
        return np.stack([u, v], axis=-1)

    def _distort(self, xu, yu):
        """Invert eq. 41: find ``r_d`` with ``r_u = r_d (1 + k1 r_d^2)`` (Newton)."""
        if self.k1 == 0.0:
            return xu, yu
        ru = np.hypot(xu, yu)
        rd = ru.copy()
        for _ in range(8):
            g = rd * (1 + self.k1 * rd * rd) - ru
            rd = rd - g / (1 + 3 * self.k1 * rd * rd)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(ru > 0, rd / ru, 1.0)
        return xu * s, yu * s

    def undistort_pixels(self, u, v) -> tuple[np.ndarray, np.ndarray]:
        """Pixels -> undistorted sensor coordinates (mm) (eqs 41-44 forward)."""
        xd = (np.asarray(u, np.float64) - self.u0) * self.pixel_size / self.sx
        yd = (np.asarray(v, np.float64) - self.v0) * self.pixel_size
        r2 = xd * xd + yd * yd
        return xd * (1 + self.k1 * r2), yd * (1 + self.k1 * r2)

    # -- equivalent pinhole -----------------------------------------------------------------
    def camera_matrix(self) -> np.ndarray:
        return np.array([[self.sx * self.f / self.pixel_size, 0.0, self.u0],
                         [0.0, self.f / self.pixel_size, self.v0],
                         [0.0, 0.0, 1.0]])

    def to_lens(self) -> Lens:
        """Equivalent OpenCV pinhole lens (module docstring)."""
        k = self.kappa
        return Lens(self.width, self.height, self.camera_matrix(),
                    np.array([-k, 3 * k * k, 0.0, 0.0, -12 * k ** 3]))

    # -- (de)serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"width": self.width, "height": self.height, "pixel_size_mm": self.pixel_size,
                "f_m": self.f_m, "d": self.d, "d_tube": self.d_tube, "M": self.M,
                "principal_point": [self.u0, self.v0], "k1": self.k1, "sx": self.sx,
                "R": self.R.tolist(), "T": self.T.tolist()}

    @classmethod
    def from_dict(cls, d: dict, what: str = "microscope model") -> "MicroscopeModel":
        try:
            pp = d["principal_point"]
            return cls(width=d["width"], height=d["height"], pixel_size=float(d["pixel_size_mm"]),
                       f_m=float(d["f_m"]), d=float(d["d"]), d_tube=float(d["d_tube"]),
                       u0=float(pp[0]), v0=float(pp[1]), k1=float(d.get("k1", 0.0)),
                       sx=float(d.get("sx", 1.0)), R=d.get("R"), T=d.get("T"))
        except KeyError as e:
            raise ValueError(f"{what}: missing key {e.args[0]!r}") from None
        except (TypeError, ValueError, IndexError) as e:
            raise ValueError(f"{what}: {e}") from None

    @classmethod
    def from_pinhole(cls, K, R, T, width: int, height: int, pixel_size: float, f_m: float,
                     k1: float = 0.0) -> "MicroscopeModel":
        """Microscope parameters from a pinhole ``K`` (skew ignored) and pose: ``f = fy dv``,
        ``sx = fx / fy``, ``d_tube = f - f_m``, ``d = T_z - f_m`` (eqs 36-37)."""
        K = np.asarray(K, np.float64)
        T = np.asarray(T, np.float64).ravel()
        f = K[1, 1] * pixel_size
        if not f > f_m:
            raise ValueError(f"image distance {f:.4g} mm is not beyond the objective focal "
                             f"length f_m = {f_m:.4g} mm (wrong pixel size or f_m?)")
        return cls(width=width, height=height, pixel_size=pixel_size, f_m=f_m,
                   d=float(T[2]) - f_m, d_tube=f - f_m, u0=float(K[0, 2]), v0=float(K[1, 2]),
                   k1=k1, sx=float(K[0, 0] / K[1, 1]), R=R, T=T)

    def describe(self) -> str:
        return (f"f_m={self.f_m:.4g} mm  d={self.d:.5f} mm  d_tube={self.d_tube:.5g} mm  "
                f"M={self.M:.4f}  u0={self.u0:.2f}  v0={self.v0:.2f}  k1={self.k1:.3e}  "
                f"sx={self.sx:.6f}  |T|={math.hypot(*self.T):.4f} mm")
