"""Projector-camera rig calibration: the contract every tool reads and writes.

Frames and units: millimetres; the camera frame is the world frame; the projector frame
is reached by ``X_proj = R @ X_cam + T``. On disk (JSON, see ``slgui.io.rigfile``)::

    {"camera":    {"width": W, "height": H, "K": [[fx,0,cx],[0,fy,cy],[0,0,1]],
                   "dist": [k1,k2,p1,p2,k3]},
     "projector": {"width": Wp, "height": Hp, "K": [[...]], "dist": [...]},
     "extrinsics": {"R": [[3x3]], "T": [tx,ty,tz]},
     "units": "mm"}

Any other top-level key (metadata, microscope model, compensation tables) is kept in
``Rig.extra`` and written back unchanged.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from .lens import Lens

__all__ = ["Rig", "rotation_angle_deg"]

_CORE_KEYS = ("camera", "projector", "extrinsics", "units")


def _as_rotation(R) -> np.ndarray:
    R = np.asarray(R, dtype=np.float64)
    if R.shape != (3, 3) or not np.isfinite(R).all():
        raise ValueError(f"extrinsics.R must be a finite 3x3 matrix, got shape {R.shape}")
    err = np.abs(R @ R.T - np.eye(3)).max()
    if err > 1e-6 or np.linalg.det(R) < 0:
        raise ValueError(f"extrinsics.R is not a rotation (|R R^T - I| = {err:.2e})")
    return R


def rotation_angle_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle of the rotation ``R_a^T R_b`` in degrees (distance between two rotations)."""
    c = (np.trace(np.asarray(R_a).T @ np.asarray(R_b)) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


@dataclass(frozen=True, eq=False)
class Rig:
    camera: Lens
    projector: Lens
    R: np.ndarray
    T: np.ndarray
    units: str = "mm"
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "R", _as_rotation(self.R))
        T = np.asarray(self.T, dtype=np.float64).ravel()
        if T.shape != (3,) or not np.isfinite(T).all():
            raise ValueError(f"extrinsics.T must be 3 finite values, got {T.shape}")
        object.__setattr__(self, "T", T)
        if self.units != "mm":
            raise ValueError(f"units must be 'mm', got {self.units!r}")
        self.R.setflags(write=False)
        self.T.setflags(write=False)

    # -- geometry -------------------------------------------------------------------------
    def to_projector(self, X_cam: np.ndarray) -> np.ndarray:
        """Camera-frame points ``(..., 3)`` -> projector frame (``R X + T``)."""
        return np.asarray(X_cam) @ self.R.T + self.T

    @property
    def projector_center(self) -> np.ndarray:
        """Projector centre of projection in the camera frame (``-R^T T``)."""
        return -self.R.T @ self.T

    @property
    def baseline_mm(self) -> float:
        return float(np.linalg.norm(self.projector_center))

    def with_(self, **changes) -> "Rig":
        kw = dict(camera=self.camera, projector=self.projector, R=self.R.copy(),
                  T=self.T.copy(), units=self.units, extra=copy.deepcopy(self.extra))
        kw.update(changes)
        return Rig(**kw)

    # -- (de)serialisation ----------------------------------------------------------------
    def to_dict(self) -> dict:
        d = copy.deepcopy(self.extra)
        d.update({
            "camera": self.camera.to_dict(),
            "projector": self.projector.to_dict(),
            "extrinsics": {"R": self.R.tolist(), "T": self.T.tolist()},
            "units": self.units,
        })
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Rig":
        if not isinstance(d, dict):
            raise ValueError("rig file must hold a JSON object")
        for key in ("camera", "projector", "extrinsics"):
            if key not in d:
                raise ValueError(f"rig file: missing key {key!r}")
        ext = d["extrinsics"]
        if not isinstance(ext, dict) or "R" not in ext or "T" not in ext:
            raise ValueError("rig file: extrinsics must hold 'R' and 'T'")
        extra = {k: copy.deepcopy(v) for k, v in d.items() if k not in _CORE_KEYS}
        try:
            return cls(
                camera=Lens.from_dict(d["camera"], "camera"),
                projector=Lens.from_dict(d["projector"], "projector"),
                R=ext["R"],
                T=ext["T"],
                units=d.get("units", "mm"),
                extra=extra,
            )
        except ValueError as e:
            raise ValueError(f"rig file: {e}") from None
