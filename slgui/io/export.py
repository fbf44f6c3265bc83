"""Export a scan: ``.ply`` point cloud (grey texture, normals, quality) or ``.stl`` mesh."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._version import __version__
from ..core.mesh import grid_mesh, grid_normals
from .pointcloud import write_ply, write_stl

__all__ = ["export_scan", "EXPORT_SUFFIXES"]

EXPORT_SUFFIXES = (".ply", ".stl")


def export_scan(path: str | os.PathLike, points: np.ndarray, valid: np.ndarray,
                texture: np.ndarray | None = None, quality: np.ndarray | None = None,
                sensor_max: float = 255.0, mesh_ply: bool = False) -> dict:
    """Write an organised scan; returns counts ``{"points": n, "triangles": m}``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise ValueError(f"unknown export format {path.suffix!r} (use .ply or .stl)")
    n = int(valid.sum())
    if n == 0:
        raise ValueError("scan has no valid points to export")
    if suffix == ".stl":
        verts, faces = grid_mesh(points, valid)
        write_stl(path, verts, faces, header=f"slgui {__version__} mesh, units mm")
        return {"points": len(verts), "triangles": len(faces)}
    grey = None
    if texture is not None:
        grey = np.clip(texture[valid] * (255.0 / sensor_max), 0, 255)
    normals = grid_normals(points, valid)[valid]
    normals = np.nan_to_num(normals, nan=0.0)
    q = quality[valid] if quality is not None else None
    faces = None
    if mesh_ply:
        _, faces = grid_mesh(points, valid)
    write_ply(path, points[valid], colors=grey, normals=normals, quality=q, faces=faces,
              comments=(f"slgui {__version__}", "units mm", "frame camera"))
    return {"points": n, "triangles": 0 if faces is None else len(faces)}
