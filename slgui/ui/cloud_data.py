"""What the 3D viewer shows, computed without Qt: decimation, colour scalars, references,
picks and section profiles of an *organised* scan (one 3D point per camera pixel).

The viewer draws a decimated copy (a regular pixel stride, so a 4-megapoint scan stays
interactive); every measurement — picked coordinates, distances, section profiles,
exports — uses the full-resolution grid, reached through the pixel of the displayed point.

Colour modes (:data:`COLOR_MODES`):

``height``   signed distance above the scan's dominant (base) plane (mm)
``depth``    camera-frame z (mm)
``texture``  grey texture (DN)
``quality``  fringe modulation of the finest phase set (DN)
``error``    deviation from a reference (mm): best-fit plane, best-fit sphere, a reference
             point cloud (signed along its normals when it has them), or the twin's ground
             truth (per pixel, along the viewing ray)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["CloudData", "Decimated", "COLOR_MODES", "Reference", "PlaneReference",
           "SphereReference", "CloudReference", "GroundTruthReference", "SectionProfile",
           "stride_for"]

COLOR_MODES = {"height": "Height above base plane (mm)", "depth": "Depth z (mm)",
               "texture": "Texture (DN)", "quality": "Modulation (DN)",
               "error": "Error vs reference (mm)"}

_FIT_SAMPLE = 50000


def stride_for(n_valid: int, budget: int) -> int:
    """Pixel stride so that about ``budget`` points of ``n_valid`` remain (>= 1)."""
    if budget < 1:
        raise ValueError(f"display budget must be >= 1 point, got {budget}")
    return max(1, int(math.ceil(math.sqrt(n_valid / budget))))


def _sample(P: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    if len(P) <= n:
        return P
    idx = np.random.default_rng(seed).choice(len(P), n, replace=False)
    return P[idx]


# -- references ---------------------------------------------------------------------------
class Reference:
    """Signed deviation of scan points from a nominal shape (mm)."""

    name = "reference"

    def deviation(self, points: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def describe(self) -> dict:
        return {"reference": self.name}


class PlaneReference(Reference):
    name = "best-fit plane"

    def __init__(self, fit):
        self.fit = fit

    @classmethod
    def fit_to(cls, data: "CloudData") -> "PlaneReference":
        from ..core.evaluate.fit import fit_plane

        return cls(fit_plane(_sample(data.cloud(), _FIT_SAMPLE), exclude_fraction=0.003))

    def deviation(self, points, rows, cols):
        return self.fit.distance(points).astype(np.float32)

    def describe(self):
        return {"reference": self.name, "plane normal": np.round(self.fit.normal, 5).tolist(),
                "fit RMS (mm)": self.fit.rms, "flatness (mm)": self.fit.flatness}


class SphereReference(Reference):
    name = "best-fit sphere"

    def __init__(self, fit):
        self.fit = fit

    @classmethod
    def fit_to(cls, data: "CloudData", radius: float | None = None) -> "SphereReference":
        from ..core.evaluate.fit import fit_sphere

        return cls(fit_sphere(_sample(data.cloud(), _FIT_SAMPLE), radius=radius,
                              exclude_fraction=0.003))

    def deviation(self, points, rows, cols):
        d = np.linalg.norm(np.asarray(points, np.float64) - self.fit.center, axis=1)
        return (d - self.fit.radius).astype(np.float32)

    def describe(self):
        return {"reference": self.name, "diameter (mm)": self.fit.diameter,
                "fit RMS (mm)": self.fit.rms, "form range (mm)": self.fit.form_range}


class CloudReference(Reference):
    """Nearest reference point; signed along the reference normal when normals exist."""

    name = "reference cloud"

    def __init__(self, points: np.ndarray, normals: np.ndarray | None = None, label: str = ""):
        from scipy.spatial import cKDTree

        P = np.asarray(points, np.float64)
        if P.ndim != 2 or P.shape[1] != 3 or len(P) < 1:
            raise ValueError(f"reference cloud must be (N, 3) points, got shape {P.shape}")
        ok = np.isfinite(P).all(axis=1)
        self.points = P[ok]
        self.normals = None                 # unit normals; rows of zeros where unknown
        if normals is not None:
            nrm = np.nan_to_num(np.asarray(normals, np.float64)[ok])
            lens = np.linalg.norm(nrm, axis=1)
            if (lens > 0.5).mean() > 0.5:
                has = lens > 0.5
                nrm[has] /= lens[has, None]
                nrm[~has] = 0.0
                self.normals = nrm
        self.label = label
        self._tree = cKDTree(self.points)

    @classmethod
    def from_file(cls, path) -> "CloudReference":
        """A slgui PLY (points, normals) or an STL mesh (face centres, face normals)."""
        from pathlib import Path

        from ..io.pointcloud import read_ply, read_stl

        suffix = Path(path).suffix.lower()
        if suffix == ".stl":
            tris, normals = read_stl(path)
            if len(tris) == 0:
                raise ValueError(f"{path}: STL has no triangles")
            return cls(tris.mean(axis=1), normals, label=Path(path).name)
        if suffix != ".ply":
            raise ValueError(f"{path}: reference must be a .ply point cloud or an .stl mesh")
        d = read_ply(path)
        if not all(k in d for k in ("x", "y", "z")):
            raise ValueError(f"{path}: PLY has no vertex coordinates")
        P = np.stack([d["x"], d["y"], d["z"]], axis=1)
        N = np.stack([d["nx"], d["ny"], d["nz"]], axis=1) if all(k in d for k in ("nx", "ny", "nz")) else None
        return cls(P, N, label=Path(path).name)

    def deviation(self, points, rows, cols):
        P = np.asarray(points, np.float64)
        dist, idx = self._tree.query(P, k=1)
        if self.normals is None:
            return dist.astype(np.float32)
        n = self.normals[idx]
        signed = np.einsum("ij,ij->i", P - self.points[idx], n)
        known = np.any(n != 0, axis=1)
        return np.where(known, signed, dist).astype(np.float32)

    def describe(self):
        return {"reference": f"{self.name} {self.label}".strip(), "reference points": len(self.points),
                "signed": self.normals is not None}


class GroundTruthReference(Reference):
    """The twin's true surface per pixel; deviation along the viewing ray (range error)."""

    name = "twin ground truth"

    def __init__(self, points: np.ndarray, valid: np.ndarray):
        self.points = np.asarray(points, np.float32)
        self.valid = np.asarray(valid, bool)

    def deviation(self, points, rows, cols):
        gt = self.points[rows, cols].astype(np.float64)
        P = np.asarray(points, np.float64)
        out = (np.linalg.norm(P, axis=1) - np.linalg.norm(gt, axis=1)).astype(np.float32)
        out[~self.valid[rows, cols]] = np.nan
        return out


# -- the data --------------------------------------------------------------------------------
@dataclass
class Decimated:
    """The displayed subset: pixel indices into the full grid and their points."""

    stride: int
    rows: np.ndarray
    cols: np.ndarray
    points: np.ndarray           # (n, 3) float32

    def __len__(self) -> int:
        return len(self.rows)


@dataclass
class SectionProfile:
    distance: np.ndarray         # mm along the section (from the first pick)
    height: np.ndarray           # mm (NaN gaps where the scan has no point)
    rows: np.ndarray
    cols: np.ndarray
    quantity: str = "height"

    @property
    def length(self) -> float:
        ok = np.isfinite(self.distance)
        return float(np.ptp(self.distance[ok])) if ok.any() else 0.0


@dataclass
class CloudData:
    points: np.ndarray                   # (H, W, 3) float32 mm, NaN invalid
    valid: np.ndarray                    # (H, W) bool
    texture: np.ndarray | None = None    # (H, W) DN
    quality: np.ndarray | None = None    # (H, W) DN
    sensor_max: float = 255.0
    reference: Reference | None = None
    _base: object = field(default=None, repr=False)

    def __post_init__(self):
        P = np.asarray(self.points)
        if P.ndim != 3 or P.shape[2] != 3:
            raise ValueError(f"points must be an organised (H, W, 3) grid, got {P.shape}")
        if self.valid.shape != P.shape[:2]:
            raise ValueError("valid mask and points differ in shape")
        if not self.valid.any():
            raise ValueError("the scan has no valid points")

    @classmethod
    def from_scan(cls, result, sensor_max: float | None = None) -> "CloudData":
        """From a :class:`slgui.core.pipeline.ScanResult`."""
        corr = result.corr
        smax = float(sensor_max if sensor_max is not None else getattr(corr, "sensor_max", 255.0))
        return cls(points=result.points, valid=result.valid, texture=result.texture,
                   quality=getattr(corr, "quality", None), sensor_max=smax)

    @property
    def shape(self) -> tuple[int, int]:
        return self.valid.shape

    @property
    def count(self) -> int:
        return int(self.valid.sum())

    def cloud(self) -> np.ndarray:
        return self.points[self.valid]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        P = self.cloud()
        return P.min(axis=0), P.max(axis=0)

    # -- display -------------------------------------------------------------------------
    def decimate(self, budget: int) -> Decimated:
        s = stride_for(self.count, budget)
        sub = self.valid[::s, ::s]
        r, c = np.nonzero(sub)
        rows, cols = r * s, c * s
        return Decimated(s, rows, cols, np.ascontiguousarray(self.points[rows, cols], np.float32))

    def base_plane(self):
        """The dominant plane of the scan (the table or plate a part stands on), normal
        towards the camera, fitted once: a least-squares plane refitted three times to
        the half of the points nearest to it, so raised features do not tilt it."""
        if self._base is None:
            from ..core.evaluate.fit import fit_plane

            P = _sample(self.cloud(), _FIT_SAMPLE)
            fit = fit_plane(P)
            for _ in range(3):
                d = np.abs(fit.distance(P))
                near = P[d <= np.percentile(d, 50)]
                if len(near) < 3:
                    break
                fit = fit_plane(near)
            self._base = fit
        return self._base

    def scalars(self, mode: str, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Colour values of the pixels ``(rows, cols)`` for ``mode`` (:data:`COLOR_MODES`)."""
        if mode not in COLOR_MODES:
            raise ValueError(f"unknown colour mode {mode!r} (use {', '.join(COLOR_MODES)})")
        P = self.points[rows, cols]
        if mode == "height":
            return self.base_plane().distance(P).astype(np.float32)
        if mode == "depth":
            return P[:, 2].astype(np.float32)
        if mode == "texture":
            if self.texture is None:
                raise ValueError("this scan has no texture")
            return np.asarray(self.texture, np.float32)[rows, cols]
        if mode == "quality":
            if self.quality is None:
                raise ValueError("this scan has no quality map")
            return np.asarray(self.quality, np.float32)[rows, cols]
        if self.reference is None:
            raise ValueError("choose a reference first (plane, sphere, reference cloud or "
                             "twin ground truth)")
        return self.reference.deviation(P, rows, cols)

    def height_of(self, P: np.ndarray) -> np.ndarray:
        return self.base_plane().distance(P)

    # -- measurements ---------------------------------------------------------------------
    def point_at(self, row: int, col: int) -> np.ndarray:
        h, w = self.shape
        if not (0 <= row < h and 0 <= col < w):
            raise ValueError(f"pixel ({row}, {col}) outside the {w}x{h} scan")
        if not self.valid[row, col]:
            raise ValueError(f"pixel ({row}, {col}) has no 3D point")
        return self.points[row, col].astype(np.float64)

    def section(self, a: tuple[int, int], b: tuple[int, int], quantity: str = "height") -> SectionProfile:
        """Profile along the camera-image line from pixel ``a`` to pixel ``b`` (row, col):
        every pixel the line crosses, distance measured in 3D along the section from the
        point at ``a`` towards the point at ``b``."""
        if quantity not in ("height", "depth", "error"):
            raise ValueError(f"section quantity must be height, depth or error, not {quantity!r}")
        pa, pb = self.point_at(*a), self.point_at(*b)
        axis = pb - pa
        length = float(np.linalg.norm(axis))
        if length <= 0:
            raise ValueError("the two section points coincide")
        axis /= length
        n = max(abs(b[0] - a[0]), abs(b[1] - a[1])) + 1
        rows = np.rint(np.linspace(a[0], b[0], n)).astype(np.intp)
        cols = np.rint(np.linspace(a[1], b[1], n)).astype(np.intp)
        ok = self.valid[rows, cols]
        P = self.points[rows, cols].astype(np.float64)
        dist = np.full(n, np.nan)
        val = np.full(n, np.nan)
        dist[ok] = (P[ok] - pa) @ axis
        if ok.any():
            val[ok] = self.scalars(quantity, rows[ok], cols[ok])
        return SectionProfile(dist, val, rows, cols, quantity)

    def stats(self) -> dict:
        """Summary table of the scan (counts, extent, base plane)."""
        lo, hi = self.bounds()
        h = self.height_of(_sample(self.cloud(), _FIT_SAMPLE))
        return {"points": self.count, "grid (W x H)": f"{self.shape[1]} x {self.shape[0]}",
                "coverage (%)": 100.0 * self.count / self.valid.size,
                "x range (mm)": f"{lo[0]:.3f} .. {hi[0]:.3f}",
                "y range (mm)": f"{lo[1]:.3f} .. {hi[1]:.3f}",
                "z range (mm)": f"{lo[2]:.3f} .. {hi[2]:.3f}",
                "height range (mm)": float(np.ptp(h)),
                "base plane RMS (mm)": self.base_plane().rms}
