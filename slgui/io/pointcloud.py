"""Binary PLY (points, optional grey/colour, normals, quality, faces) and binary STL.

Both are written atomically. PLY vertex properties: ``x y z`` float32, then
``red green blue`` uchar, ``nx ny nz`` float32, ``quality`` float32 as given; faces as
``vertex_indices`` (uchar count, int32 indices).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .atomic import atomic_write

__all__ = ["write_ply", "read_ply", "write_stl", "read_stl"]


def _colors(colors: np.ndarray | None, n: int) -> np.ndarray | None:
    if colors is None:
        return None
    c = np.asarray(colors)
    if c.ndim == 1:
        c = np.repeat(c[:, None], 3, axis=1)
    if c.shape != (n, 3):
        raise ValueError(f"colours must be (N,) grey or (N, 3), got {c.shape} for {n} points")
    if c.dtype != np.uint8:
        c = np.clip(np.rint(c), 0, 255).astype(np.uint8)
    return c


def write_ply(path: str | os.PathLike, points: np.ndarray, colors: np.ndarray | None = None,
              normals: np.ndarray | None = None, quality: np.ndarray | None = None,
              faces: np.ndarray | None = None, comments: tuple[str, ...] = ()) -> None:
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    n = len(pts)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    cols = _colors(colors, n)
    if cols is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    if normals is not None:
        normals = np.asarray(normals, dtype=np.float32).reshape(-1, 3)
        if len(normals) != n:
            raise ValueError("normals must have one row per point")
        fields += [("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")]
    if quality is not None:
        quality = np.asarray(quality, dtype=np.float32).ravel()
        if len(quality) != n:
            raise ValueError("quality must have one value per point")
        fields += [("quality", "<f4")]
    v = np.empty(n, dtype=fields)
    v["x"], v["y"], v["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    if cols is not None:
        v["red"], v["green"], v["blue"] = cols[:, 0], cols[:, 1], cols[:, 2]
    if normals is not None:
        v["nx"], v["ny"], v["nz"] = normals[:, 0], normals[:, 1], normals[:, 2]
    if quality is not None:
        v["quality"] = quality
    types = {"<f4": "float", "u1": "uchar"}
    head = ["ply", "format binary_little_endian 1.0"]
    head += [f"comment {c}" for c in comments]
    head.append(f"element vertex {n}")
    head += [f"property {types[t]} {name}" for name, t in fields]
    fbytes = b""
    if faces is not None:
        f = np.asarray(faces, dtype=np.int32).reshape(-1, 3)
        if f.size and (f.min() < 0 or f.max() >= n):
            raise ValueError("face indices out of range")
        rec = np.empty(len(f), dtype=[("n", "u1"), ("i", "<i4", (3,))])
        rec["n"] = 3
        rec["i"] = f
        head += [f"element face {len(f)}", "property list uchar int vertex_indices"]
        fbytes = rec.tobytes()
    head.append("end_header")
    with atomic_write(path, "wb") as fh:
        fh.write(("\n".join(head) + "\n").encode("ascii"))
        fh.write(v.tobytes())
        fh.write(fbytes)


def read_ply(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a binary little-endian PLY written by :func:`write_ply` (vertex fields, faces)."""
    data = Path(path).read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError(f"not a PLY file: {path}")
    header = data[:end].decode("ascii").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise ValueError(f"only binary little-endian PLY is supported: {path}")
    tmap = {"float": "<f4", "uchar": "u1", "int": "<i4", "double": "<f8"}
    elements, cur = [], None
    for line in header:
        parts = line.split()
        if parts[:1] == ["element"]:
            cur = [parts[1], int(parts[2]), []]
            elements.append(cur)
        elif parts[:1] == ["property"] and cur is not None:
            cur[2].append(parts[1:])
    off = end + len(b"end_header\n")
    out: dict[str, np.ndarray] = {}
    for name, count, props in elements:
        if props and props[0][0] == "list":
            rec = np.frombuffer(data, dtype=[("n", "u1"), ("i", "<i4", (3,))], count=count, offset=off)
            out["faces"] = rec["i"].copy()
            off += rec.nbytes
        else:
            dt = [(p[1], tmap[p[0]]) for p in props]
            rec = np.frombuffer(data, dtype=dt, count=count, offset=off)
            for p in props:
                out[p[1]] = rec[p[1]].copy()
            off += rec.nbytes
    return out


def write_stl(path: str | os.PathLike, vertices: np.ndarray, faces: np.ndarray,
              header: str = "slgui mesh, units mm") -> None:
    v = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0:
        raise ValueError("mesh has no triangles (nothing valid to export)")
    if f.min() < 0 or f.max() >= len(v):
        raise ValueError("face indices out of range")
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    ln[ln == 0] = 1
    rec = np.zeros(len(f), dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"] = n / ln
    rec["v"] = tri
    with atomic_write(path, "wb") as fh:
        fh.write(header.encode("ascii", "replace")[:80].ljust(80, b" "))
        fh.write(np.uint32(len(f)).tobytes())
        fh.write(rec.tobytes())


def read_stl(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Triangles ``(F, 3, 3)`` and normals ``(F, 3)`` of a binary STL."""
    data = Path(path).read_bytes()
    if len(data) < 84:
        raise ValueError(f"not a binary STL: {path}")
    count = int(np.frombuffer(data, "<u4", 1, 80)[0])
    if len(data) != 84 + 50 * count:
        raise ValueError(f"STL size does not match its triangle count: {path}")
    rec = np.frombuffer(data, dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")],
                        count=count, offset=84)
    return rec["v"].copy(), rec["n"].copy()
