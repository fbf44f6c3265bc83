"""Analytic ray-surface intersections: plane (bounded or not), sphere, box, cylinder.

The ray loops run in numba (``_kernels.py``); each primitive returns, for rays in its
parent frame, the hit distance (inf = miss), the normal in the parent frame, a face code
and the hit point in its local frame (see ``base.Surface.intersect``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels import numba_threads
from . import _kernels as K
from .base import Surface

__all__ = ["PlaneSurface", "SphereSurface", "BoxSurface", "CylinderSurface",
           "FACE_MAIN", "FACE_SIDE", "BOX_FACES"]

FACE_MAIN = 0      # plane, sphere, cylinder mantle, top of height fields / prisms
FACE_SIDE = 1      # walls of height fields / extruded profiles
# box faces: -x, +x, -y, +y, -z, +z (cylinder caps use 5 / 6 as well)
BOX_FACES = {"-x": 1, "+x": 2, "-y": 3, "+y": 4, "-z": 5, "+z": 6}


def _buffers(n):
    return (np.empty(n), np.empty((n, 3)), np.empty(n, np.int8), np.empty((n, 3)))


def _origin(o):
    o = np.ascontiguousarray(o, dtype=np.float64)
    return o.reshape(1, 3) if o.ndim == 1 else o


@dataclass(frozen=True, eq=False)
class PlaneSurface(Surface):
    """Plane ``z = 0`` of the local frame, normal ``+z``; optionally bounded.

    ``bounds = (x0, x1, y0, y1)`` keeps a rectangle, ``radius`` keeps a disc; both None
    is an infinite plane.
    """

    bounds: tuple | None = None
    radius: float | None = None

    def intersect(self, o, d, local_points: bool = True):
        T, N, F, P = _buffers(len(d))
        b = np.zeros(4) if self.bounds is None else np.asarray(self.bounds, float)
        with numba_threads(4 * len(d)):
            K.plane_hits(_origin(o), np.ascontiguousarray(d), self.R, self.t, b,
                         self.bounds is not None, float(self.radius or 0.0), T, N, F, P)
        return T, N, F, P


@dataclass(frozen=True, eq=False)
class SphereSurface(Surface):
    """Sphere of ``radius`` centred on the local origin (outward normals)."""

    radius: float = 1.0

    def __post_init__(self):
        super().__post_init__()
        if not self.radius > 0:
            raise ValueError(f"sphere radius must be > 0, got {self.radius}")

    def intersect(self, o, d, local_points: bool = True):
        T, N, F, P = _buffers(len(d))
        with numba_threads(4 * len(d)):
            K.sphere_hits(_origin(o), np.ascontiguousarray(d), self.R, self.t, float(self.radius),
                          T, N, F, P)
        return T, N, F, P


@dataclass(frozen=True, eq=False)
class BoxSurface(Surface):
    """Axis-aligned box ``lo <= X <= hi`` of the local frame (slab method); faces 1..6 =
    -x, +x, -y, +y, -z, +z."""

    lo: tuple = (0.0, 0.0, 0.0)
    hi: tuple = (1.0, 1.0, 1.0)

    def __post_init__(self):
        super().__post_init__()
        lo, hi = np.asarray(self.lo, float), np.asarray(self.hi, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
            raise ValueError(f"box {self.name!r}: need lo < hi on every axis")

    def intersect(self, o, d, local_points: bool = True):
        T, N, F, P = _buffers(len(d))
        with numba_threads(4 * len(d)):
            K.box_hits(_origin(o), np.ascontiguousarray(d), self.R, self.t,
                       np.asarray(self.lo, float), np.asarray(self.hi, float), T, N, F, P)
        return T, N, F, P


@dataclass(frozen=True, eq=False)
class CylinderSurface(Surface):
    """Solid cylinder of ``radius`` along local z from ``z0`` to ``z1`` (capped).

    Faces: 0 mantle, 5 bottom cap (-z), 6 top cap (+z).
    """

    radius: float = 1.0
    z0: float = 0.0
    z1: float = 1.0

    def __post_init__(self):
        super().__post_init__()
        if not (self.radius > 0 and self.z1 > self.z0):
            raise ValueError(f"cylinder {self.name!r}: need radius > 0 and z1 > z0")

    def intersect(self, o, d, local_points: bool = True):
        T, N, F, P = _buffers(len(d))
        with numba_threads(4 * len(d)):
            K.cylinder_hits(_origin(o), np.ascontiguousarray(d), self.R, self.t, float(self.radius),
                            float(self.z0), float(self.z1), T, N, F, P)
        return T, N, F, P
