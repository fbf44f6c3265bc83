"""Meshes and normals from organised point maps (for STL/PLY export).

Two triangles per 2x2 block of valid pixels; a triangle is dropped when any edge is longer
than ``max_edge`` mm (default: ``edge_factor`` x the median neighbour spacing), so no
triangle bridges a depth discontinuity or a masked pixel.
"""
from __future__ import annotations

import numpy as np

__all__ = ["grid_mesh", "grid_normals", "face_normals"]


def _edge(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(a - b, axis=-1)


def grid_mesh(points: np.ndarray, valid: np.ndarray, max_edge: float | None = None,
              edge_factor: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (M, 3) float32, faces (F, 3) int32)`` from an organised ``(H, W, 3)`` map."""
    h, w = valid.shape
    if points.shape != (h, w, 3):
        raise ValueError(f"points {points.shape} do not match mask {valid.shape}")
    P = points.astype(np.float64)
    a, b, c, d = P[:-1, :-1], P[:-1, 1:], P[1:, :-1], P[1:, 1:]
    va, vb, vc, vd = valid[:-1, :-1], valid[:-1, 1:], valid[1:, :-1], valid[1:, 1:]
    if max_edge is None:
        horiz = _edge(a, b)[va & vb]
        vert = _edge(a, c)[va & vc]
        both = np.concatenate([horiz, vert])
        if both.size == 0:
            return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32)
        max_edge = edge_factor * float(np.median(both))
    ab, ac, bc, bd, cd = _edge(a, b), _edge(a, c), _edge(b, c), _edge(b, d), _edge(c, d)
    with np.errstate(invalid="ignore"):
        t1 = va & vb & vc & (ab < max_edge) & (ac < max_edge) & (bc < max_edge)
        t2 = vb & vc & vd & (bc < max_edge) & (bd < max_edge) & (cd < max_edge)
    index = np.full((h, w), -1, np.int64)
    index[valid] = np.arange(int(valid.sum()))
    ia, ib, ic, id_ = index[:-1, :-1], index[:-1, 1:], index[1:, :-1], index[1:, 1:]
    # winding (a, c, b) faces the camera (-z) for a map seen from the origin
    f1 = np.stack([ia[t1], ic[t1], ib[t1]], axis=-1)
    f2 = np.stack([ib[t2], ic[t2], id_[t2]], axis=-1)
    faces = np.concatenate([f1, f2]).astype(np.int32)
    return points[valid].astype(np.float32), faces


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    v = vertices.astype(np.float64)
    n = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    ln[ln == 0] = 1
    return (n / ln).astype(np.float32)


def _short_side(P: np.ndarray, axis: int) -> np.ndarray:
    """Per-pixel difference to the nearer valid neighbour along ``axis`` (forward or
    backward, whichever is shorter), so normals next to a depth edge do not lean over it."""
    fwd = np.full_like(P, np.nan)
    bwd = np.full_like(P, np.nan)
    if axis == 1:
        fwd[:, :-1] = P[:, 1:] - P[:, :-1]
        bwd[:, 1:] = P[:, 1:] - P[:, :-1]
    else:
        fwd[:-1] = P[1:] - P[:-1]
        bwd[1:] = P[1:] - P[:-1]
    lf = np.linalg.norm(fwd, axis=-1)
    lb = np.linalg.norm(bwd, axis=-1)
    use_f = np.isnan(lb) | (lf <= lb)
    return np.where(use_f[..., None], fwd, bwd)


def grid_normals(points: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Unit normals ``(H, W, 3)`` from neighbour differences, oriented towards the camera."""
    P = np.where(valid[..., None], points.astype(np.float64), np.nan)
    dx = _short_side(P, 1)
    dy = _short_side(P, 0)
    n = np.cross(dx, dy)
    ln = np.linalg.norm(n, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = n / ln
        flip = np.einsum("...i,...i", n, P) > 0
    n[flip] *= -1
    n[~valid] = np.nan
    return n.astype(np.float32)
