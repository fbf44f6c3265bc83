"""Scene model of the digital twin: posed surfaces, materials and exact ground truth.

A :class:`Scene` is a tuple of :class:`Surface` primitives defined in the scene's own
frame plus a pose ``(R, t)`` that maps scene-frame points into the camera (world) frame:
``X_cam = R @ X_scene + t``. Moving a scene (stage motion, target poses) only composes
that pose, so ground truth stored in the scene frame (feature points, planes, centres)
is reported in the camera frame exactly, by the same transform the renderer uses.

Every surface intersects rays analytically (planes, spheres, boxes, cylinders) or by
bracketing + bisection on an exact inside test (height fields, extruded profiles; see
``implicit.py``), so the ground-truth point of every camera pixel is known to ~1e-9 mm.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np

from ._kernels import merge_hits

__all__ = ["Material", "Surface", "Scene", "Truth", "rotation", "pose", "FACING_CAMERA",
           "as_rotation", "MISS"]

MISS = np.inf
_EPS_T = 1e-9        # rays start this far (mm) from their origin to avoid self-hits

# Part frame "z up toward the camera": x_part = x_cam, y_part = -y_cam, z_part = -z_cam.
FACING_CAMERA = np.diag([1.0, -1.0, -1.0])


def _rot_rows(v: np.ndarray, M: np.ndarray) -> np.ndarray:
    """``v @ M.T`` row-wise for (3,) or (N, 3) without BLAS threads (einsum)."""
    if v.ndim == 1:
        return M @ v
    return np.einsum("ij,kj->ik", v, M)


def rotation(rx: float = 0.0, ry: float = 0.0, rz: float = 0.0) -> np.ndarray:
    """Rotation matrix ``Rz @ Ry @ Rx`` from angles in degrees (rotate about x first)."""
    ax, ay, az = (math.radians(a) for a in (rx, ry, rz))
    cx, sx, cy, sy, cz, sz = (math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay),
                              math.cos(az), math.sin(az))
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def as_rotation(R, what: str = "rotation") -> np.ndarray:
    R = np.asarray(R, dtype=np.float64)
    if R.shape != (3, 3) or not np.isfinite(R).all():
        raise ValueError(f"{what} must be a finite 3x3 matrix, got shape {R.shape}")
    if np.abs(R @ R.T - np.eye(3)).max() > 1e-6 or np.linalg.det(R) <= 0:
        raise ValueError(f"{what} is not a proper rotation matrix")
    return R


def _as_vec3(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).ravel()
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ValueError(f"{what} must be 3 finite numbers, got {v!r}")
    return a


def pose(rx: float = 0.0, ry: float = 0.0, rz: float = 0.0,
         t: Sequence[float] = (0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """``(R, t)`` from Euler angles in degrees (see :func:`rotation`) and a translation (mm)."""
    return rotation(rx, ry, rz), _as_vec3(t, "translation")


# --------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Material:
    """Lambertian albedo (constant or a texture of local ``(x, y)``) + Blinn-Phong lobe.

    ``specular`` is the lobe weight relative to a white Lambertian surface; the lobe is
    energy-normalised, ``specular * (shininess + 8) / 8 * (n.h) ** shininess``, so shiny
    metal (``specular=0.5, shininess=200``) is ~13x brighter than white paper at the
    mirror angle and saturates the sensor (issue 7 HDR tests).
    """

    albedo: float | Callable = 0.8
    specular: float = 0.0
    shininess: float = 50.0

    def __post_init__(self):
        if not callable(self.albedo):
            a = float(self.albedo)
            if not 0.0 <= a <= 1.0:
                raise ValueError(f"albedo must be within 0..1, got {a}")
            object.__setattr__(self, "albedo", a)
        if not self.specular >= 0:
            raise ValueError(f"specular weight must be >= 0, got {self.specular}")
        if not self.shininess > 0:
            raise ValueError(f"shininess must be > 0, got {self.shininess}")

    def albedo_at(self, p_local: np.ndarray, face: np.ndarray) -> np.ndarray:
        if callable(self.albedo):
            a = np.asarray(self.albedo(p_local[:, 0], p_local[:, 1], face), dtype=np.float64)
            return np.clip(a, 0.0, 1.0)
        return np.full(p_local.shape[0], self.albedo)


def as_material(material=None, albedo=None, specular=None, shininess=None) -> Material:
    m = material if material is not None else Material()
    kw = {}
    if albedo is not None:
        kw["albedo"] = albedo
    if specular is not None:
        kw["specular"] = specular
    if shininess is not None:
        kw["shininess"] = shininess
    return replace(m, **kw) if kw else m


# --------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Surface:
    """A primitive with its own local frame (``X_parent = R @ X_local + t``) and material.

    Subclasses implement :meth:`intersect` for rays in the parent frame and return
    ``(s, normal_parent, face, p_local)``: hit distance (``inf`` = miss), normal, a small
    integer naming the part of the primitive that was hit (see each subclass) and the hit
    point in the local frame (for textures).
    """

    name: str = "surface"
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    t: np.ndarray = field(default_factory=lambda: np.zeros(3))
    material: Material = field(default_factory=Material)

    def __post_init__(self):
        object.__setattr__(self, "R", as_rotation(self.R, f"{self.name} rotation"))
        object.__setattr__(self, "t", _as_vec3(self.t, f"{self.name} position"))

    def intersect(self, o: np.ndarray, d: np.ndarray, local_points: bool = True):
        """Rays ``o + s d`` (``o`` (3,) or (N, 3), ``d`` (N, 3), parent frame)."""
        raise NotImplementedError(f"{type(self).__name__} does not implement intersect")

    def moved(self, R=None, t=None) -> "Surface":
        Rm = np.eye(3) if R is None else as_rotation(R)
        tm = np.zeros(3) if t is None else _as_vec3(t, "translation")
        return replace(self, R=Rm @ self.R, t=Rm @ self.t + tm)


# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Truth:
    """One ground-truth entry stored in the scene frame; ``kind`` says how it transforms.

    ``point`` (3,), ``points`` (N, 3), ``vector`` (3,) / ``vectors`` (N, 3) (rotate only),
    ``plane`` (point, unit normal), ``pose`` (R, t) of a sub-frame, ``value`` (unchanged).
    """

    kind: str
    value: object

    def to_world(self, R: np.ndarray, t: np.ndarray):
        k, v = self.kind, self.value
        if k in ("point", "points"):
            return np.asarray(v) @ R.T + t
        if k in ("vector", "vectors"):
            return np.asarray(v) @ R.T
        if k == "plane":
            p, n = v
            return (np.asarray(p) @ R.T + t, np.asarray(n) @ R.T)
        if k == "pose":
            Rb, tb = v
            return (R @ np.asarray(Rb), R @ np.asarray(tb) + t)
        if k == "value":
            return v
        raise ValueError(f"unknown truth kind {k!r}")


class Scene:
    """Posed collection of surfaces with exact ground truth.

    ``regions`` maps a region name (e.g. ``"step_2.5"``) to ``(surface index, face)``;
    :meth:`region_mask` turns it into a pixel mask of a :class:`~slgui.sim.view.View`.
    Ground-truth entries are reachable as attributes in the camera frame
    (``scene.center``, ``scene.features``, ``scene.plane`` ...) or via :meth:`truth`.
    """

    def __init__(self, name: str, surfaces: Sequence[Surface], truth: dict | None = None,
                 regions: dict | None = None, R=None, t=None, description: str = ""):
        if not surfaces:
            raise ValueError(f"scene {name!r} has no surfaces")
        self.name = str(name)
        self.surfaces = tuple(surfaces)
        self._truth = dict(truth or {})
        self.regions = dict(regions or {})
        self.R = np.eye(3) if R is None else as_rotation(R, "scene rotation")
        self.t = np.zeros(3) if t is None else _as_vec3(t, "scene position")
        self.description = description
        for key in self._truth:
            if not isinstance(self._truth[key], Truth):
                raise TypeError(f"truth entry {key!r} must be a Truth")
        self._identity = bool(np.array_equal(self.R, np.eye(3)) and not self.t.any())
        # a lone plane or sphere cannot cast a shadow on itself (back faces are unlit by
        # the incidence test), so the renderer can skip its shadow rays
        self.may_shadow = not (len(self.surfaces) == 1
                               and type(self.surfaces[0]).__name__ in ("PlaneSurface", "SphereSurface"))

    # -- pose --------------------------------------------------------------------------
    def moved(self, R=None, t=None) -> "Scene":
        """The scene after a rigid motion ``X -> R_m X + t_m`` in the camera frame."""
        Rm = np.eye(3) if R is None else as_rotation(R)
        tm = np.zeros(3) if t is None else _as_vec3(t, "translation")
        return Scene(self.name, self.surfaces, self._truth, self.regions, Rm @ self.R,
                     Rm @ self.t + tm, self.description)

    def translated(self, offset) -> "Scene":
        return self.moved(t=offset)

    def combined(self, other: "Scene", name: str | None = None) -> "Scene":
        """Union of two scenes in the camera frame (truth keys of ``other`` prefixed)."""
        a = [s.moved(self.R, self.t) for s in self.surfaces]
        b = [s.moved(other.R, other.t) for s in other.surfaces]
        truth = {k: Truth(v.kind, v.to_world(self.R, self.t)) if v.kind != "value" else v
                 for k, v in self._truth.items()}
        for k, v in other._truth.items():
            truth[f"{other.name}.{k}"] = (Truth(v.kind, v.to_world(other.R, other.t))
                                          if v.kind != "value" else v)
        regions = dict(self.regions)
        off = len(a)
        for k, (i, f) in other.regions.items():
            regions[f"{other.name}.{k}"] = (i + off, f)
        return Scene(name or f"{self.name}+{other.name}", a + b, truth, regions)

    # -- truth -------------------------------------------------------------------------
    def truth(self, key: str | None = None):
        """Ground truth in the camera frame: one entry, or all as a dict."""
        if key is None:
            return {k: v.to_world(self.R, self.t) for k, v in self._truth.items()}
        if key not in self._truth:
            raise KeyError(f"scene {self.name!r} has no truth entry {key!r}; "
                           f"has {sorted(self._truth)}")
        return self._truth[key].to_world(self.R, self.t)

    @property
    def truth_keys(self) -> tuple[str, ...]:
        return tuple(self._truth)

    def __getattr__(self, key):
        if key.startswith("_"):
            raise AttributeError(key)
        truth = self.__dict__.get("_truth", {})
        if key in truth:
            return truth[key].to_world(self.R, self.t)
        raise AttributeError(f"scene {self.__dict__.get('name')!r} has no attribute {key!r}")

    def to_world(self, points_scene: np.ndarray) -> np.ndarray:
        return np.asarray(points_scene) @ self.R.T + self.t

    def to_scene(self, points_world: np.ndarray) -> np.ndarray:
        return (np.asarray(points_world) - self.t) @ self.R

    def region_mask(self, view, name: str) -> np.ndarray:
        """Pixels of ``view`` whose centre ray hits region ``name`` (and is lit)."""
        if name not in self.regions:
            raise KeyError(f"scene {self.name!r} has no region {name!r}; has {sorted(self.regions)}")
        idx, face = self.regions[name]
        m = (view.label == idx) & view.valid
        if face is not None:
            m &= view.face == face
        return m

    # -- ray casting -------------------------------------------------------------------
    def intersect(self, o: np.ndarray, d: np.ndarray, shading: bool = True):
        """Nearest hit of rays (camera frame) with the scene.

        Returns ``s`` (N,) (inf = miss) and, when ``shading``, unit normals facing the ray
        origin (N, 3), surface label (N,) int16 (-1 = miss), face (N,) int8, albedo (N,),
        specular weight and shininess (N,).
        """
        o = np.asarray(o, dtype=np.float64)
        d = np.ascontiguousarray(d, dtype=np.float64)
        ident = self._identity
        os_ = o - self.t if ident else _rot_rows(o - self.t, self.R.T)
        ds = d if ident else _rot_rows(d, self.R.T)
        n_rays = d.shape[0]
        best = np.full(n_rays, MISS)
        label = np.full(n_rays, -1, dtype=np.int16)
        normal = np.zeros((n_rays, 3))
        face = np.zeros(n_rays, dtype=np.int8)
        plocal = np.zeros((n_rays, 3))
        for i, surf in enumerate(self.surfaces):
            s, n, f, pl = surf.intersect(os_, ds, local_points=shading)
            if i == 0:
                best = s
                label[np.isfinite(s)] = 0
                normal, face, plocal = n, f, pl
            else:
                merge_hits(best, label, normal, face, plocal, s, n, f, pl, i)
        if not shading:
            return best
        hit = label >= 0
        if not ident:
            normal = _rot_rows(normal, self.R)
        nn = np.sqrt(np.einsum("ij,ij->i", normal, normal))
        nn[~hit] = 1.0
        normal /= nn[:, None]
        flip = np.einsum("ij,ij->i", normal, d) > 0
        normal[flip] *= -1
        albedo = np.zeros(n_rays)
        spec = np.zeros(n_rays)
        shin = np.ones(n_rays)
        for i, surf in enumerate(self.surfaces):
            m = label == i
            if m.all():
                albedo = surf.material.albedo_at(plocal, face)
                spec[:] = surf.material.specular
                shin[:] = surf.material.shininess
            elif m.any():
                albedo[m] = surf.material.albedo_at(plocal[m], face[m])
                spec[m] = surf.material.specular
                shin[m] = surf.material.shininess
        return best, normal, label, face, albedo, spec, shin

    def __repr__(self) -> str:
        return f"Scene({self.name!r}, {len(self.surfaces)} surfaces)"
