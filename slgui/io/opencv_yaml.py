"""OpenCV FileStorage (YAML / XML) interchange for rigs and single cameras.

Written through ``cv2.FileStorage`` (so OpenCV, ROS and the usual procam tools read it
back) into memory, then atomically to disk. The file format follows the extension
(``.yml``/``.yaml`` or ``.xml``). Rig styles:

``procam``  ``cam_K, cam_kc, proj_K, proj_kc, R, T`` + ``cam_size``, ``proj_size`` and
            ``cam_error, proj_error, stereo_error`` (Moreno & Taubin's scan3d-capture keys)
``kamino``  ``img_shape, rms, cam_int, cam_dist, proj_int, proj_dist, roration (sic),
            translation`` (kamino410/procam-calibration's ``calibration_result.xml``)
``stereo``  ``M1, D1, M2, D2, R, T`` (+ ``size1``, ``size2``) as OpenCV's stereo_calib

Reading recognises all three by their keys, plus the single-camera
``camera_matrix`` / ``distortion_coefficients`` / ``image_width`` / ``image_height`` files
of OpenCV's calibration sample (:func:`load_camera_yaml`). Image sizes missing from a
file must be given by the caller. Only the five-term distortion model (k1 k2 p1 p2 k3) is
supported; longer OpenCV vectors are accepted only when the extra terms are zero.
"""
from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from ..core.lens import Lens
from ..core.rig import Rig
from .atomic import atomic_write_text

__all__ = ["RIG_STYLES", "rig_to_opencv_text", "save_opencv_yaml", "load_opencv_yaml",
           "camera_to_opencv_text", "save_camera_yaml", "load_camera_yaml"]

RIG_STYLES = ("procam", "kamino", "stereo")


def _kind(path: str | os.PathLike) -> str:
    ext = Path(path).suffix.lower()
    if ext in (".yml", ".yaml"):
        return ".yml"
    if ext == ".xml":
        return ".xml"
    raise ValueError(f"OpenCV file must end in .yml, .yaml or .xml, got {Path(path).name!r}")


def _writer(kind: str):
    return cv2.FileStorage(kind, cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)


def _dist5(d) -> np.ndarray:
    d = np.asarray(d, dtype=np.float64).ravel()
    if d.size > 5 and np.any(d[5:] != 0):
        raise ValueError(f"distortion has {d.size} terms with non-zero rational/prism terms; "
                         "only k1 k2 p1 p2 k3 are supported")
    out = np.zeros(5)
    out[: min(5, d.size)] = d[:5]
    return out


def rig_to_opencv_text(rig: Rig, style: str = "procam", kind: str = ".yml") -> str:
    """The rig as OpenCV FileStorage text (``kind`` ``.yml`` or ``.xml``)."""
    if style not in RIG_STYLES:
        raise ValueError(f"unknown OpenCV rig style {style!r}; choose from {', '.join(RIG_STYLES)}")
    cal = rig.extra.get("calibration", {}) if isinstance(rig.extra, dict) else {}
    c, p = rig.camera, rig.projector
    fs = _writer(kind)
    T = rig.T.reshape(3, 1)
    if style == "procam":
        fs.write("cam_K", c.K)
        fs.write("cam_kc", c.dist.reshape(1, 5))
        fs.write("proj_K", p.K)
        fs.write("proj_kc", p.dist.reshape(1, 5))
        fs.write("R", rig.R)
        fs.write("T", T)
        fs.write("cam_size", np.array([[c.width, c.height]], dtype=np.int32))
        fs.write("proj_size", np.array([[p.width, p.height]], dtype=np.int32))
        for key, name in (("camera_rms_px", "cam_error"), ("projector_rms_px", "proj_error"),
                          ("stereo_rms_px", "stereo_error")):
            if cal.get(key) is not None:
                fs.write(name, float(cal[key]))
    elif style == "kamino":
        fs.write("img_shape", np.array([[c.height], [c.width]], dtype=np.float64))
        if cal.get("stereo_rms_px") is not None:
            fs.write("rms", float(cal["stereo_rms_px"]))
        fs.write("cam_int", c.K)
        fs.write("cam_dist", c.dist.reshape(1, 5))
        fs.write("proj_int", p.K)
        fs.write("proj_dist", p.dist.reshape(1, 5))
        fs.write("roration", rig.R)
        fs.write("translation", T)
    else:
        fs.write("M1", c.K)
        fs.write("D1", c.dist.reshape(1, 5))
        fs.write("M2", p.K)
        fs.write("D2", p.dist.reshape(1, 5))
        fs.write("R", rig.R)
        fs.write("T", T)
        fs.write("size1", np.array([[c.width, c.height]], dtype=np.int32))
        fs.write("size2", np.array([[p.width, p.height]], dtype=np.int32))
    fs.write("units", "mm")
    return fs.releaseAndGetString()


def save_opencv_yaml(rig: Rig, path: str | os.PathLike, style: str = "procam") -> None:
    atomic_write_text(path, rig_to_opencv_text(rig, style, _kind(path)))


def _open(path: str | os.PathLike):
    path = Path(path)
    _kind(path)
    if not path.is_file():
        raise ValueError(f"OpenCV file not found: {path}")
    try:
        text = path.read_text(encoding="utf-8")
        fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    except (OSError, UnicodeDecodeError, cv2.error) as e:
        raise ValueError(f"{path}: not a readable OpenCV FileStorage file ({e})") from None
    if not fs.isOpened():
        raise ValueError(f"{path}: not a readable OpenCV FileStorage file")
    return fs


def _keys(fs) -> dict[str, str]:
    root = fs.root()
    return {k.lower(): k for k in root.keys()}


def _mat(fs, keys: dict, *names: str, shape=None, what=""):
    for n in names:
        if n.lower() in keys:
            node = fs.getNode(keys[n.lower()])
            m = node.mat()
            if m is None:
                if node.isSeq():
                    m = np.array([node.at(i).real() for i in range(node.size())])
                else:
                    raise ValueError(f"{what}: {keys[n.lower()]} is not a matrix")
            m = np.asarray(m, dtype=np.float64)
            if shape is not None:
                if m.size != int(np.prod(shape)):
                    raise ValueError(f"{what}: {keys[n.lower()]} has {m.size} values, expected "
                                     f"{int(np.prod(shape))}")
                m = m.reshape(shape)
            return m
    return None


def _size(fs, keys, names, what) -> tuple[int, int] | None:
    m = _mat(fs, keys, *names, what=what)
    if m is None:
        return None
    m = m.ravel()
    if m.size != 2:
        raise ValueError(f"{what}: image size must hold 2 values")
    return int(m[0]), int(m[1])


def load_opencv_yaml(path: str | os.PathLike, camera_size: tuple[int, int] | None = None,
                     projector_size: tuple[int, int] | None = None) -> Rig:
    """Read a rig in any of the :data:`RIG_STYLES`; sizes are ``(width, height)``."""
    what = str(path)
    fs = _open(path)
    try:
        keys = _keys(fs)
        styles = {"procam": (("cam_k",), ("cam_kc",), ("proj_k",), ("proj_kc",), ("r",), ("t",)),
                  "kamino": (("cam_int",), ("cam_dist",), ("proj_int",), ("proj_dist",),
                             ("roration", "rotation"), ("translation",)),
                  "stereo": (("m1",), ("d1",), ("m2",), ("d2",), ("r",), ("t",))}
        style = next((s for s, ks in styles.items() if all(any(k in keys for k in alt)
                                                            for alt in ks)), None)
        if style is None:
            raise ValueError(f"{what}: no rig found (expected cam_K/proj_K/R/T, cam_int/"
                             "proj_int/rotation/translation or M1/M2/R/T keys)")
        kK, kd, pK, pd, kr, kt = styles[style]
        Kc = _mat(fs, keys, *kK, shape=(3, 3), what=what)
        dc = _dist5(_mat(fs, keys, *kd, what=what))
        Kp = _mat(fs, keys, *pK, shape=(3, 3), what=what)
        dp = _dist5(_mat(fs, keys, *pd, what=what))
        R = _mat(fs, keys, *kr, what=what)
        if R.size == 3:
            R = cv2.Rodrigues(R.reshape(3, 1))[0]
        R = R.reshape(3, 3)
        T = _mat(fs, keys, *kt, shape=(3,), what=what)
        cs = _size(fs, keys, ("cam_size", "size1"), what)
        ps_ = _size(fs, keys, ("proj_size", "size2"), what)
        if cs is None and "img_shape" in keys:
            rows_cols = _mat(fs, keys, "img_shape", what=what).ravel()
            cs = (int(rows_cols[1]), int(rows_cols[0]))
    finally:
        fs.release()
    cs = cs or (tuple(camera_size) if camera_size else None)
    ps_ = ps_ or (tuple(projector_size) if projector_size else None)
    if cs is None:
        raise ValueError(f"{what}: camera image size not in the file; give camera_size")
    if ps_ is None:
        raise ValueError(f"{what}: projector image size not in the file; give projector_size")
    try:
        return Rig(camera=Lens(cs[0], cs[1], Kc, dc), projector=Lens(ps_[0], ps_[1], Kp, dp),
                   R=R, T=T, extra={"imported_from": {"file": Path(path).name, "style": style}})
    except ValueError as e:
        raise ValueError(f"{what}: {e}") from None


def camera_to_opencv_text(lens: Lens, rms: float | None = None, kind: str = ".yml") -> str:
    fs = _writer(kind)
    fs.write("image_width", int(lens.width))
    fs.write("image_height", int(lens.height))
    fs.write("camera_matrix", lens.K)
    fs.write("distortion_coefficients", lens.dist.reshape(5, 1))
    if rms is not None:
        fs.write("avg_reprojection_error", float(rms))
    return fs.releaseAndGetString()


def save_camera_yaml(lens: Lens, path: str | os.PathLike, rms: float | None = None) -> None:
    """Single camera in the OpenCV calibration-sample layout."""
    atomic_write_text(path, camera_to_opencv_text(lens, rms, _kind(path)))


def load_camera_yaml(path: str | os.PathLike, size: tuple[int, int] | None = None) -> Lens:
    what = str(path)
    fs = _open(path)
    try:
        keys = _keys(fs)
        K = _mat(fs, keys, "camera_matrix", "cam_K", "cam_int", "M1", shape=(3, 3), what=what)
        d = _mat(fs, keys, "distortion_coefficients", "cam_kc", "cam_dist", "D1", what=what)
        if K is None:
            raise ValueError(f"{what}: no camera_matrix in the file")
        w = fs.getNode(keys["image_width"]).real() if "image_width" in keys else None
        h = fs.getNode(keys["image_height"]).real() if "image_height" in keys else None
    finally:
        fs.release()
    if w is None or h is None:
        if size is None:
            raise ValueError(f"{what}: image_width/image_height not in the file; give size")
        w, h = size
    try:
        return Lens(int(w), int(h), K, _dist5(d if d is not None else np.zeros(5)))
    except ValueError as e:
        raise ValueError(f"{what}: {e}") from None
