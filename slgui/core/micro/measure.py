"""Micro measurement technique (thesis 5.5): fuse every pattern frame's focus stack with
one shared selection, decode, triangulate.

"Once all images are obtained, the images with the same projected pattern are fused to
obtain one all-in-focus 2-D image" - with *one* per-pixel selection for all frames of a
focus level (:func:`slgui.core.focus.fuse_frames`), chosen from the summed focus measure
of the frames, so the phase-shift relations between the fused frames hold. Optional
slice alignment (ECC on the texture frame, the same warp applied to every frame of the
level) for set-ups whose image moves between focus levels.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..decode import Correspondence, DecodeOptions, decode
from ..focus import FocusSelection, align_stack, apply_warp, fuse_frames
from ..patterns import PatternSet
from ..rig import Rig
from ..triangulate import PointMap, triangulate, triangulate_rays
from .acquire import FocusStack

__all__ = ["FusedScan", "texture_name", "fuse_stack_frames", "fuse_and_decode",
           "measure_points", "triangulate_sparse"]


@dataclass(frozen=True, eq=False)
class FusedScan:
    frames: dict                   # fused frame per name
    selection: FocusSelection
    corr: Correspondence
    texture: np.ndarray            # fused texture (white frame, else frame mean)


def texture_name(ps: PatternSet) -> str | None:
    w = ps.find("white")
    return None if w is None else w.name


def fuse_stack_frames(stack: FocusStack, ps: PatternSet | None = None, align: bool = False,
                      window: int = 9, motion: str = "scale") -> tuple[dict, FocusSelection]:
    """Fuse all frames of a focus stack with one shared selection."""
    names = stack.names
    frames = {n: stack.frame_stack(n) for n in names}
    if len(stack.levels) == 1:
        raise ValueError("focus fusion needs at least 2 focus levels (got 1)")
    if align:
        ref_name = (texture_name(ps) if ps is not None else None) or names[0]
        al = align_stack(frames[ref_name], motion=motion)
        frames = {n: [apply_warp(img, al.warps[k]) for k, img in enumerate(frames[n])]
                  for n in names}
    return fuse_frames(frames, window=window)


def fuse_and_decode(stack: FocusStack, ps: PatternSet, options: DecodeOptions | None = None,
                    align: bool = False, window: int = 9) -> FusedScan:
    """Fuse (shared selection) and decode one focus stack; a 1-level stack is used as is."""
    if len(stack.levels) == 1:
        fused = dict(stack.levels[0])
        sel = None
    else:
        fused, sel = fuse_stack_frames(stack, ps, align=align, window=window)
    corr = decode(ps, fused, options)
    tn = texture_name(ps)
    tex = fused[tn] if tn is not None and tn in fused else np.mean(
        [np.asarray(f, np.float32) for f in fused.values()], axis=0)
    return FusedScan(frames=fused, selection=sel, corr=corr, texture=np.asarray(tex))


def measure_points(rig: Rig, scan: FusedScan, method: str = "plane") -> PointMap:
    """Point map of a fused scan (thesis 5.5: 'coordinate transformation using known
    component parameters')."""
    return triangulate(rig, scan.corr, method=method)


def triangulate_sparse(rig: Rig, cam_uv: np.ndarray, proj_uv: np.ndarray) -> np.ndarray:
    """3-D points (camera frame) of sub-pixel camera points with projector ``(u, v)``."""
    cu = np.asarray(cam_uv, np.float64).reshape(-1, 2)
    pu = np.asarray(proj_uv, np.float64).reshape(-1, 2)
    if cu.shape != pu.shape:
        raise ValueError("need one projector point per camera point")
    x, y = rig.camera.undistort_pixels(cu[:, 0], cu[:, 1])
    return triangulate_rays(rig, pu[:, 0], pu[:, 1], rays=np.stack([x, y], axis=-1))
