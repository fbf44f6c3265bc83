"""Frames -> point cloud: decode, compensate, triangulate (the measurement pipeline).

``reconstruct(rig, ps, frames)`` runs the chain the folder tree reads as:
patterns -> phase -> unwrap (``slgui.core.decode``) -> coordinate corrections ->
triangulate (``slgui.core.triangulate``) -> point corrections.

Corrections are objects with ``apply_correspondence(corr, rig) -> Correspondence`` and/or
``apply_points(pointmap, corr, rig) -> PointMap`` (phase-error LUT, eq. 19 angle handling,
overall XYZ compensation eqs. 23-26). Those stored in the rig file under ``"compensation"``
are loaded by ``slgui.core.compensate.corrections_from_rig`` and applied automatically.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .decode import Correspondence, DecodeOptions, decode
from .patterns.spec import PatternSet
from .rig import Rig
from .triangulate import PointMap, triangulate

__all__ = ["ReconstructOptions", "ScanResult", "reconstruct", "measure", "rig_corrections"]


@dataclass(frozen=True)
class ReconstructOptions:
    decode: DecodeOptions = field(default_factory=DecodeOptions)
    method: str = "plane"                 # "plane" (one coordinate) or "rays" (u and v)
    channel: str | None = None
    corrections: tuple[Any, ...] = ()     # extra corrections, applied after the rig's own
    use_rig_compensation: bool = True
    min_angle_deg: float = 1.0            # drop rays meeting the projector plane flatter


@dataclass
class ScanResult:
    points: np.ndarray          # float32 (H, W, 3) mm, camera frame, NaN invalid
    valid: np.ndarray           # bool (H, W)
    corr: Correspondence
    texture: np.ndarray         # float32 (H, W) grey texture (white frame or mean)

    @property
    def pointmap(self) -> PointMap:
        return PointMap(self.points, self.valid)

    @property
    def count(self) -> int:
        return int(self.valid.sum())

    @property
    def coverage(self) -> float:
        return float(self.valid.mean())

    def cloud(self) -> np.ndarray:
        return self.points[self.valid]


def rig_corrections(rig: Rig) -> list:
    """Corrections stored in the rig file (``"compensation"`` key), in application order."""
    if not rig.extra.get("compensation"):
        return []
    from .compensate import corrections_from_rig  # compensation tables (issue 7)

    return list(corrections_from_rig(rig))


def measure(rig: Rig, corr: Correspondence, options: ReconstructOptions | None = None
            ) -> tuple[Correspondence, PointMap]:
    """Apply the corrections and triangulate an existing correspondence (e.g. an HDR merge
    or a re-processed session); returns the corrected correspondence and the point map."""
    opts = options or ReconstructOptions()
    if corr.shape != rig.camera.shape:
        raise ValueError(f"frames are {corr.shape[1]}x{corr.shape[0]} but the rig camera is "
                         f"{rig.camera.width}x{rig.camera.height}")
    corrections: Sequence[Any] = (rig_corrections(rig) if opts.use_rig_compensation else []) + list(opts.corrections)
    for c in corrections:
        if hasattr(c, "apply_correspondence"):
            corr = c.apply_correspondence(corr, rig)
    pm = triangulate(rig, corr, method=opts.method, channel=opts.channel,
                     min_angle_deg=opts.min_angle_deg)
    for c in corrections:
        if hasattr(c, "apply_points"):
            pm = c.apply_points(pm, corr, rig)
    return corr, pm


def reconstruct(rig: Rig, ps: PatternSet, frames, options: ReconstructOptions | None = None) -> ScanResult:
    """Decode ``frames`` of ``ps`` and triangulate them with ``rig``."""
    opts = options or ReconstructOptions()
    if (ps.width, ps.height) != (rig.projector.width, rig.projector.height):
        raise ValueError(f"pattern set is for a {ps.width}x{ps.height} projector but the rig "
                         f"projector is {rig.projector.width}x{rig.projector.height}")
    corr, pm = measure(rig, decode(ps, frames, opts.decode), opts)
    return ScanResult(points=pm.points, valid=pm.valid, corr=corr, texture=corr.mean)
