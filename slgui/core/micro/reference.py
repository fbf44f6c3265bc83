"""Stage-moved dot-grid reference table (thesis 5.4.2 and 6.2: "600 reference points LUT").

For every stage position the fused (all-in-focus) camera image of the dot grid gives the
dot centres in the camera (:mod:`slgui.core.calibration.dotgrid`, ellipse fits with
eccentricity-bias correction); the decoded projector coordinates of the same focus-fused
pattern frames map each centre to the projector ("projector as a reverse camera",
thesis fig. 91): a homography from camera to projector pixels is fitted to the decoded
pixels of a ring around the dot (the plane maps to the projector by a homography; the
ring avoids the dot's own edge, where defocus mixes albedos) and evaluated at the
centre. Indices are carried from plane to plane (:func:`align_indices`) so a dot keeps
its ``(j, i)`` through the stack; world coordinates are ``(j p, i p)`` plus the stage
travel along the (refined) stage axis.
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import cv2
import numpy as np

from ..calibration.dotgrid import DotGridDetection, align_indices
from .refine import world_points

__all__ = ["ReferenceTable", "projector_points", "build_reference_table"]


def projector_points(det: DotGridDetection, u_map: np.ndarray, v_map: np.ndarray,
                     valid: np.ndarray | None = None, ring=(1.3, 1.9), step: int = 2,
                     min_pixels: int = 40) -> np.ndarray:
    """Projector pixel ``(u_p, v_p)`` of every dot centre of ``det`` (NaN where the ring
    around the dot has fewer than ``min_pixels`` decoded pixels). ``ring``: inner and
    outer radius in dot radii; ``step``: sampling stride in camera pixels."""
    u_map = np.asarray(u_map, np.float64)
    v_map = np.asarray(v_map, np.float64)
    if u_map.shape != v_map.shape or u_map.ndim != 2:
        raise ValueError("projector coordinate maps must be two (H, W) arrays of one shape")
    ok_map = np.isfinite(u_map) & np.isfinite(v_map)
    if valid is not None:
        ok_map &= np.asarray(valid, bool)
    H, W = u_map.shape
    out = np.full((det.n, 2), np.nan)
    for n, ((cu, cv), dot) in enumerate(zip(det.image_points, det.dots)):
        r = 0.25 * (dot.major + dot.minor)
        r0, r1 = ring[0] * r, ring[1] * r
        x0, x1 = int(max(0, np.floor(cu - r1))), int(min(W - 1, np.ceil(cu + r1)))
        y0, y1 = int(max(0, np.floor(cv - r1))), int(min(H - 1, np.ceil(cv + r1)))
        ys, xs = np.mgrid[y0:y1 + 1:step, x0:x1 + 1:step]
        rr = np.hypot(xs - cu, ys - cv)
        m = (rr >= r0) & (rr <= r1) & ok_map[ys, xs]
        if m.sum() < min_pixels:
            continue
        src = np.c_[xs[m], ys[m]].astype(np.float64)
        dst = np.c_[u_map[ys[m], xs[m]], v_map[ys[m], xs[m]]]
        Hm, _ = cv2.findHomography(src - (cu, cv), dst, 0)
        if Hm is None:
            continue
        p = Hm @ np.array([0.0, 0.0, 1.0])
        out[n] = p[:2] / p[2]
    return out


@dataclass(frozen=True, eq=False)
class ReferenceTable:
    """Reference points: per row a dot ``(j, i)`` on plane ``plane`` at stage travel
    ``stage`` (mm), its camera and projector pixels (projector NaN if unknown)."""

    index: np.ndarray        # (N, 2) int (j, i)
    plane: np.ndarray        # (N,) int
    stage: np.ndarray        # (N,) mm
    cam_uv: np.ndarray       # (N, 2)
    proj_uv: np.ndarray      # (N, 2)
    pitch: float

    def __post_init__(self):
        n = len(self.index)
        for name, shape in (("plane", (n,)), ("stage", (n,)), ("cam_uv", (n, 2)), ("proj_uv", (n, 2))):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"reference table: {name} must have shape {shape}")

    @property
    def n(self) -> int:
        return len(self.index)

    @property
    def n_planes(self) -> int:
        return len(np.unique(self.plane))

    @property
    def grid_xy(self) -> np.ndarray:
        return self.index.astype(np.float64) * self.pitch

    def world(self, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
        """World (grid-frame) coordinates with the given stage direction."""
        return world_points(self.grid_xy, self.stage, axis)

    def to_dict(self) -> dict:
        return {"pitch_mm": self.pitch, "index": self.index.tolist(), "plane": self.plane.tolist(),
                "stage_mm": self.stage.tolist(), "camera_uv": self.cam_uv.tolist(),
                "projector_uv": np.where(np.isfinite(self.proj_uv), self.proj_uv, None).tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> "ReferenceTable":
        try:
            pu = np.array([[np.nan if x is None else x for x in row] for row in d["projector_uv"]],
                          np.float64).reshape(-1, 2)
            return cls(index=np.asarray(d["index"], np.int64).reshape(-1, 2),
                       plane=np.asarray(d["plane"], np.int64), stage=np.asarray(d["stage_mm"], float),
                       cam_uv=np.asarray(d["camera_uv"], float).reshape(-1, 2), proj_uv=pu,
                       pitch=float(d["pitch_mm"]))
        except KeyError as e:
            raise ValueError(f"reference table: missing key {e.args[0]!r}") from None

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    def subset(self, mask: np.ndarray) -> "ReferenceTable":
        m = np.asarray(mask, bool)
        return ReferenceTable(self.index[m], self.plane[m], self.stage[m], self.cam_uv[m],
                              self.proj_uv[m], self.pitch)


def build_reference_table(detections: list[DotGridDetection], stages, proj_uv: list | None = None,
                          max_dots: int | None = None) -> ReferenceTable:
    """Assemble the table from one detection per stage position (in stage order).

    ``proj_uv``: per plane the projector pixels of the detection's dots (from
    :func:`projector_points`) or ``None``. Indices of every plane are aligned to the
    previous plane's. ``max_dots`` keeps only the dots seen on every plane, nearest the
    image centre first (thesis: 30 per plane).
    """
    stages = np.asarray(stages, np.float64).ravel()
    if len(detections) != len(stages):
        raise ValueError(f"{len(detections)} detections for {len(stages)} stage positions")
    if len(detections) < 2:
        raise ValueError("the reference volume needs at least 2 stage positions")
    if proj_uv is not None and len(proj_uv) != len(detections):
        raise ValueError("need one projector-point array per plane")
    aligned = [detections[0]]
    for det in detections[1:]:
        aligned.append(align_indices(det, aligned[-1]))
    keep = None
    if max_dots is not None:
        sets = [set(map(tuple, d.indices.tolist())) for d in aligned]
        common = set.intersection(*sets)
        if not common:
            raise ValueError("no dot is seen on every plane of the reference volume")
        d0 = aligned[0]
        c = np.array(d0.image_size, float) / 2.0
        pos = {tuple(k): p for k, p in zip(d0.indices.tolist(), d0.image_points)}
        ranked = sorted(common, key=lambda k: float(np.linalg.norm(pos[k] - c)))
        keep = set(ranked[:int(max_dots)])
    idx, plane, stage, cuv, puv = [], [], [], [], []
    for k, det in enumerate(aligned):
        pp = np.full((det.n, 2), np.nan) if proj_uv is None or proj_uv[k] is None \
            else np.asarray(proj_uv[k], float)
        if pp.shape != (det.n, 2):
            raise ValueError(f"plane {k}: projector points must be ({det.n}, 2)")
        for n in range(det.n):
            key = tuple(det.indices[n].tolist())
            if keep is not None and key not in keep:
                continue
            idx.append(key)
            plane.append(k)
            stage.append(stages[k])
            cuv.append(det.image_points[n])
            puv.append(pp[n])
    return ReferenceTable(index=np.asarray(idx, np.int64).reshape(-1, 2), plane=np.asarray(plane),
                          stage=np.asarray(stage), cam_uv=np.asarray(cuv).reshape(-1, 2),
                          proj_uv=np.asarray(puv).reshape(-1, 2), pitch=aligned[0].pitch)
