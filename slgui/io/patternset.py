"""Pattern-set folders: images + ``manifest.json``, and capture folders named like them."""
from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np

from ..core.patterns.render import render_frame
from ..core.patterns.spec import PatternSet
from .atomic import atomic_dir
from .images import IMAGE_EXTS, read_grey

__all__ = ["MANIFEST", "write_pattern_set", "load_pattern_set", "load_frames", "frame_files"]

MANIFEST = "manifest.json"


def write_pattern_set(ps: PatternSet, out_dir: str | os.PathLike, image_ext: str = "png") -> Path:
    """Write every frame and the manifest into a new folder (atomically)."""
    out = Path(out_dir)
    with atomic_dir(out) as tmp:
        for f in ps.frames:
            img = render_frame(ps, f.name)
            ok, buf = cv2.imencode(f".{image_ext}", img)
            if not ok:
                raise ValueError(f"cannot encode pattern image as .{image_ext}")
            (tmp / f"{f.name}.{image_ext}").write_bytes(buf.tobytes())
        (tmp / MANIFEST).write_text(json.dumps(ps.to_manifest(image_ext), indent=1) + "\n",
                                    encoding="utf-8")
    return out


def _read_manifest(folder: Path) -> dict:
    mpath = folder / MANIFEST
    if not folder.is_dir():
        raise ValueError(f"pattern folder not found: {folder}")
    if not mpath.is_file():
        raise ValueError(f"no {MANIFEST} in pattern folder {folder}")
    try:
        return json.loads(mpath.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{mpath} is not valid JSON: {e}") from None


def load_pattern_set(folder: str | os.PathLike) -> PatternSet:
    folder = Path(folder)
    m = _read_manifest(folder)
    try:
        return PatternSet.from_manifest(m)
    except ValueError as e:
        raise ValueError(f"{folder / MANIFEST}: {e}") from None


def frame_files(folder: str | os.PathLike) -> dict[str, str]:
    """``{frame name: file name}`` from a pattern folder's manifest."""
    m = _read_manifest(Path(folder))
    return {f["name"]: f.get("file", f"{f['name']}.png") for f in m["frames"]}


def _find(folder: Path, file_name: str) -> Path | None:
    p = folder / file_name
    if p.is_file():
        return p
    stem = Path(file_name).stem
    for ext in IMAGE_EXTS:
        q = folder / f"{stem}{ext}"
        if q.is_file():
            return q
    return None


def load_frames(folder: str | os.PathLike, ps: PatternSet, names=None,
                files: dict[str, str] | None = None) -> dict[str, np.ndarray]:
    """Read the captures of ``ps`` from ``folder``: same file names as the pattern images
    (any image extension accepted for the same stem). Clear errors for missing, unreadable
    or mismatched frames."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"frames folder not found: {folder}")
    names = list(names) if names is not None else list(ps.names)
    files = files or {n: f"{n}.png" for n in ps.names}
    paths, missing = {}, []
    for n in names:
        p = _find(folder, files.get(n, f"{n}.png"))
        if p is None:
            missing.append(files.get(n, n))
        else:
            paths[n] = p
    if missing:
        raise ValueError(f"{folder}: {len(missing)} of {len(names)} frames missing "
                         f"({', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''})")
    out, shape = {}, None
    for n, p in paths.items():
        img = read_grey(p)
        if shape is None:
            shape, first = img.shape, p.name
        elif img.shape != shape:
            raise ValueError(f"{p.name} is {img.shape[1]}x{img.shape[0]} but {first} is "
                             f"{shape[1]}x{shape[0]}")
        out[n] = img
    return out
