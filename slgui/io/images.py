"""Image files: read grey frames with clear errors, write atomically (8/16-bit PNG, TIFF...)."""
from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from .atomic import atomic_write_bytes

__all__ = ["read_grey", "write_image", "IMAGE_EXTS"]

IMAGE_EXTS = (".png", ".tif", ".tiff", ".bmp", ".jpg", ".jpeg", ".pgm")


def read_grey(path: str | os.PathLike) -> np.ndarray:
    """Read an image as a 2-D grey array (uint8 or uint16); colour is converted to grey."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"image not found: {path}")
    data = np.fromfile(path, dtype=np.uint8)
    img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if img is None:
        raise ValueError(f"image unreadable or corrupt: {path}")
    if img.ndim == 3:
        code = cv2.COLOR_BGRA2GRAY if img.shape[2] == 4 else cv2.COLOR_BGR2GRAY
        img = cv2.cvtColor(img, code)
    if img.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"image {path}: unsupported pixel type {img.dtype}")
    return img


def write_image(path: str | os.PathLike, img: np.ndarray) -> None:
    path = Path(path)
    ok, buf = cv2.imencode(path.suffix or ".png", np.ascontiguousarray(img))
    if not ok:
        raise ValueError(f"cannot encode image as {path.suffix}: {path}")
    atomic_write_bytes(path, buf.tobytes())
