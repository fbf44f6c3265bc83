"""Which lens parameters a calibration estimates, and their packing into a vector.

:class:`LensModel` holds the user's flags (number of radial terms, tangential terms,
fixed aspect ratio, fixed principal point). It converts to OpenCV ``calibrateCamera``
flags and packs/unpacks the free parameters of a :class:`~slgui.core.lens.Lens` for the
joint bundle adjustment. The model is the thesis' camera model (eqs 38-44): pinhole
projection with radial (k1, k2, k3) and tangential (p1, p2) distortion; ``linear`` is the
distortion-free projector model the thesis found sufficient for its DLP (section 3.2.3).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..lens import Lens

__all__ = ["LensModel", "project_points"]


@dataclass(frozen=True)
class LensModel:
    radial: int = 3              # radial terms k1..k3 estimated (0 = none)
    tangential: bool = True      # estimate p1, p2
    fix_aspect: bool = False     # keep fy / fx at its initial value
    fix_principal_point: bool = False

    def __post_init__(self):
        if self.radial not in (0, 1, 2, 3):
            raise ValueError(f"number of radial distortion terms must be 0..3, got {self.radial}")

    @classmethod
    def linear(cls) -> "LensModel":
        """No distortion at all (the thesis' projector model)."""
        return cls(radial=0, tangential=False)

    @classmethod
    def parse(cls, name: str) -> "LensModel":
        """``full`` (k1 k2 k3 p1 p2), ``linear``, ``radialN`` or ``radialN-notan``."""
        key = str(name).strip().lower()
        if key == "full":
            return cls()
        if key == "linear":
            return cls.linear()
        if key.startswith("radial"):
            rest = key[6:]
            tang = not rest.endswith("-notan")
            rest = rest.removesuffix("-notan")
            if rest.isdigit():
                return cls(radial=int(rest), tangential=tang)
        raise ValueError(f"unknown lens model {name!r}: use full, linear, radial0..3 or "
                         "radialN-notan")

    @property
    def is_linear(self) -> bool:
        return self.radial == 0 and not self.tangential

    def to_dict(self) -> dict:
        return {"radial": self.radial, "tangential": self.tangential,
                "fix_aspect": self.fix_aspect, "fix_principal_point": self.fix_principal_point}

    @classmethod
    def from_dict(cls, d: dict) -> "LensModel":
        return cls(radial=int(d.get("radial", 3)), tangential=bool(d.get("tangential", True)),
                   fix_aspect=bool(d.get("fix_aspect", False)),
                   fix_principal_point=bool(d.get("fix_principal_point", False)))

    # -- OpenCV --------------------------------------------------------------------------
    def cv_flags(self) -> int:
        f = 0
        if self.radial < 3:
            f |= cv2.CALIB_FIX_K3
        if self.radial < 2:
            f |= cv2.CALIB_FIX_K2
        if self.radial < 1:
            f |= cv2.CALIB_FIX_K1
        if not self.tangential:
            f |= cv2.CALIB_ZERO_TANGENT_DIST
        if self.fix_aspect:
            f |= cv2.CALIB_FIX_ASPECT_RATIO
        if self.fix_principal_point:
            f |= cv2.CALIB_FIX_PRINCIPAL_POINT
        return f

    # -- parameter vector -----------------------------------------------------------------
    def names(self) -> list[str]:
        n = ["f"] if self.fix_aspect else ["fx", "fy"]
        if not self.fix_principal_point:
            n += ["cx", "cy"]
        n += ["k1", "k2", "k3"][: self.radial]
        if self.tangential:
            n += ["p1", "p2"]
        return n

    @property
    def size(self) -> int:
        return len(self.names())

    def pack(self, lens: Lens) -> np.ndarray:
        k1, k2, p1, p2, k3 = lens.dist
        v = [lens.fx] if self.fix_aspect else [lens.fx, lens.fy]
        if not self.fix_principal_point:
            v += [lens.cx, lens.cy]
        v += [k1, k2, k3][: self.radial]
        if self.tangential:
            v += [p1, p2]
        return np.asarray(v, dtype=np.float64)

    def unpack(self, vec: np.ndarray, template: Lens) -> Lens:
        """Lens with the free parameters from ``vec`` and the fixed ones from ``template``."""
        fx, fy, cx, cy, dist = self._split(vec, template)
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        return template.with_(K=K, dist=dist)

    def _split(self, vec, template: Lens):
        vec = np.asarray(vec, dtype=np.float64)
        i = 0
        if self.fix_aspect:
            fx = vec[0]
            fy = fx * (template.fy / template.fx)
            i = 1
        else:
            fx, fy = vec[0], vec[1]
            i = 2
        if self.fix_principal_point:
            cx, cy = template.cx, template.cy
        else:
            cx, cy = vec[i], vec[i + 1]
            i += 2
        k = np.zeros(3)
        k[: self.radial] = vec[i: i + self.radial]
        i += self.radial
        p = vec[i: i + 2] if self.tangential else np.zeros(2)
        dist = np.array([k[0], k[1], p[0], p[1], k[2]])
        return fx, fy, cx, cy, dist

    def project(self, vec: np.ndarray, template: Lens, X: np.ndarray) -> np.ndarray:
        """Project device-frame points ``(n, 3)`` with the parameters ``vec`` (eqs 38-44)."""
        fx, fy, cx, cy, dist = self._split(vec, template)
        return project_points(X, fx, fy, cx, cy, dist)


def project_points(X: np.ndarray, fx: float, fy: float, cx: float, cy: float,
                   dist: np.ndarray) -> np.ndarray:
    """Pinhole + Brown-Conrady projection of ``(n, 3)`` points to pixels ``(n, 2)``."""
    z = X[:, 2]
    x = X[:, 0] / z
    y = X[:, 1] / z
    k1, k2, p1, p2, k3 = dist
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return np.stack([fx * xd + cx, fy * yd + cy], axis=1)
