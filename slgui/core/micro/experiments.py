"""Micro measurement experiments, scripted as the thesis ran them (6.3).

* :func:`plane_experiment` - "Measurement error in z-axis": the calibration object moved
  in z over 0.2 mm at 0.01 mm steps; at every position all measured points are compared
  with the travel of the plane: RMS and standard deviation of the z error (thesis, on
  hardware: mean RMS 9.52 um, minimum 8.54 um).
* :func:`dot_xy_experiment` - "Measurement error in x-axis and y-axis": at the same
  positions the dot centres are triangulated and compared with their world coordinates
  (pitch x index, stage travel): x and y RMS and std (thesis: y RMS 8.65 um, std 0.70 um;
  x std 1.9 um).
* :func:`coin_experiment` - "Non-uniform object surface": a coin relief scanned in three
  overlapping segments and merged by registering the overlaps (:mod:`.register`).

Everything is evaluated in the *world frame* of the calibration (the dot grid at stage
position 0, ``X_w = R_c^T (X_cam - T_c)`` with the camera pose stored in the rig file), so
the comparison does not depend on how the camera frame itself was estimated. Where the
source supplies ground truth (the twin), errors against it are reported too.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..calibration.dotgrid import EDMUND_DIAMETER_MM, EDMUND_PITCH_MM, detect_dot_grid
from ..rig import Rig
from .acquire import focus_offsets, stage_positions
from .calibrate import microscope_from_rig
from .measure import fuse_and_decode, measure_points, triangulate_sparse
from .reference import projector_points
from .register import apply_transform, register_segments

__all__ = ["THESIS", "COIN_POSITIONS", "ExperimentTable", "world_pose", "plane_experiment", "dot_xy_experiment",
           "coin_experiment"]

THESIS = {"plane_mean_rms_um": 9.52, "plane_min_rms_um": 8.54, "y_rms_um": 8.65,
          "y_std_um": 0.70, "x_std_um": 1.9}


@dataclass
class ExperimentTable:
    """A result table: ``columns`` names, ``rows`` of numbers, a ``summary`` dict."""

    name: str
    columns: tuple
    rows: list
    summary: dict = field(default_factory=dict)
    extras: dict = field(default_factory=dict)

    def column(self, name: str) -> np.ndarray:
        i = self.columns.index(name)
        return np.array([r[i] for r in self.rows], dtype=np.float64)

    def format(self) -> str:
        w = [max(len(c), 10) for c in self.columns]
        lines = ["  ".join(c.rjust(n) for c, n in zip(self.columns, w))]
        for r in self.rows:
            cells = []
            for v, n in zip(r, w):
                if isinstance(v, (int, np.integer)):
                    cells.append(str(int(v)).rjust(n))
                else:
                    cells.append(f"{float(v):.4f}".rjust(n))
            lines.append("  ".join(cells))
        for k, v in self.summary.items():
            lines.append(f"{k}: {v:.4f}" if isinstance(v, float) else f"{k}: {v}")
        return "\n".join(lines)


def world_pose(rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    """Grid (world) -> camera pose ``(R_c, T_c)`` stored by the micro calibration."""
    cam, _ = microscope_from_rig(rig)
    return cam.R, cam.T


def _to_world(rig_pose, P: np.ndarray) -> np.ndarray:
    R, T = rig_pose
    return (np.asarray(P, np.float64) - T) @ R


def _stage_axis(rig: Rig) -> np.ndarray:
    a = rig.extra.get("microscope", {}).get("stage_axis_grid", [0.0, 0.0, 1.0])
    a = np.asarray(a, np.float64)
    return a / np.linalg.norm(a)


def _rms(e):
    e = np.asarray(e, np.float64)
    return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")


def plane_experiment(source, rig: Rig, ps, stages=None, offsets=None, options=None,
                     align: bool = False, window: int = 9) -> ExperimentTable:
    """Thesis 6.3.1 z-axis experiment (module docstring). The plane at stage position 0 is
    the calibration's world plane ``Z_w = 0``; at travel ``s`` it lies at ``Z_w = s a_z``."""
    stages = stage_positions(21, 0.01) if stages is None else np.asarray(stages, float)
    offsets = focus_offsets(5, 0.003) if offsets is None else np.asarray(offsets, float)
    pose = world_pose(rig)
    a = _stage_axis(rig)
    rows = []
    for s in stages:
        stack = source.capture_stack(ps, float(s), offsets)
        scan = fuse_and_decode(stack, ps, options, align=align, window=window)
        pm = measure_points(rig, scan)
        if pm.count == 0:
            raise ValueError(f"stage position {s:.4f} mm: no point measured")
        Xw = _to_world(pose, pm.points[pm.valid])
        ez = (Xw[:, 2] - s * a[2]) * 1e3
        rows.append((float(s), int(pm.count), _rms(ez), float(ez.std()), float(ez.mean())))
    tab = ExperimentTable("plane z error", ("stage_mm", "points", "rms_z_um", "std_z_um",
                                            "mean_z_um"), rows)
    r = tab.column("rms_z_um")
    tab.summary = {"mean_rms_z_um": float(r.mean()), "min_rms_z_um": float(r.min()),
                   "max_rms_z_um": float(r.max()),
                   "thesis_mean_rms_z_um": THESIS["plane_mean_rms_um"],
                   "thesis_min_rms_z_um": THESIS["plane_min_rms_um"]}
    return tab


def dot_xy_experiment(source, rig: Rig, ps, stages=None, offsets=None, options=None,
                      pitch: float = EDMUND_PITCH_MM, diameter: float = EDMUND_DIAMETER_MM,
                      align: bool = False, window: int = 9) -> ExperimentTable:
    """Thesis 6.3.1 x/y experiment: triangulated dot centres against ``(j p, i p) + s a``.

    The dot indices of each image are tied to the world lattice by rounding the measured
    world positions to the pitch (errors are microns, the pitch 125 um)."""
    if not {"u", "v"} <= {c.name for c in ps.channels}:
        raise ValueError("the x/y experiment needs a pattern set coding u and v (e.g. multifreq-xy)")
    stages = stage_positions(21, 0.01) if stages is None else np.asarray(stages, float)
    offsets = focus_offsets(5, 0.003) if offsets is None else np.asarray(offsets, float)
    pose = world_pose(rig)
    a = _stage_axis(rig)
    rows = []
    for s in stages:
        stack = source.capture_stack(ps, float(s), offsets)
        scan = fuse_and_decode(stack, ps, options, align=align, window=window)
        det = detect_dot_grid(scan.texture, pitch=pitch, diameter=diameter)
        pp = projector_points(det, scan.corr.u, scan.corr.v, scan.corr.valid)
        ok = np.isfinite(pp).all(axis=1)
        X = triangulate_sparse(rig, det.image_points[ok], pp[ok])
        good = np.isfinite(X).all(axis=1)
        if good.sum() < 1:
            raise ValueError(f"stage position {s:.4f} mm: no dot triangulated")
        Xw = _to_world(pose, X[good])
        nominal = det.object_points[ok][good] + s * a[None, :]
        d = Xw - nominal
        shift = np.rint(np.median(d[:, :2], axis=0) / pitch) * pitch
        d[:, :2] -= shift
        ex, ey, ez = d[:, 0] * 1e3, d[:, 1] * 1e3, d[:, 2] * 1e3
        rows.append((float(s), int(good.sum()), _rms(ex), float(ex.std()), _rms(ey),
                     float(ey.std()), _rms(ez)))
    tab = ExperimentTable("dot grid x/y error", ("stage_mm", "dots", "rms_x_um", "std_x_um",
                                                 "rms_y_um", "std_y_um", "rms_z_um"), rows)
    tab.summary = {"mean_rms_x_um": float(tab.column("rms_x_um").mean()),
                   "mean_rms_y_um": float(tab.column("rms_y_um").mean()),
                   "mean_std_x_um": float(tab.column("std_x_um").mean()),
                   "mean_std_y_um": float(tab.column("std_y_um").mean()),
                   "thesis_rms_y_um": THESIS["y_rms_um"], "thesis_std_y_um": THESIS["y_std_um"],
                   "thesis_std_x_um": THESIS["x_std_um"]}
    return tab


COIN_POSITIONS = ((-0.8, -0.35), (-0.8, 0.0), (-0.8, 0.35))


def coin_experiment(source, rig: Rig, ps, positions=COIN_POSITIONS, offsets=None, options=None,
                    stage_z: float = 0.0, align: bool = False, window: int = 9,
                    init: str = "relief", nominal_error: float = 0.03, search: float = 0.06,
                    seed: int = 0) -> ExperimentTable:
    """Three overlapping segments (part moved to ``positions``, mm, camera x/y) measured,
    registered pairwise on their overlaps (phase correlation + point-to-plane ICP) and
    merged into the first segment's frame. ``extras["merged"]`` holds the merged cloud
    (camera frame of segment 0) and ``extras["world"]`` the same in the world frame.

    Default positions: down the right edge of the twin coin (rim, bead ring and a bump,
    like the thesis' top-to-bottom segments over the characters), 0.2 mm overlaps. The
    registration is told the positions with a seeded error of up to ``nominal_error`` mm
    per axis (a hand/positioner move) and searches ``search`` mm around them."""
    if len(positions) < 2:
        raise ValueError("the segment experiment needs at least 2 part positions")
    offsets = focus_offsets(5, 0.003) if offsets is None else np.asarray(offsets, float)
    pose = world_pose(rig)
    clouds, textures, truths, counts = [], [], [], []
    for pos in positions:
        stack = source.capture_stack(ps, float(stage_z), offsets, position=tuple(pos))
        scan = fuse_and_decode(stack, ps, options, align=align, window=window)
        pm = measure_points(rig, scan)
        if pm.count < 100:
            raise ValueError(f"segment at {pos}: only {pm.count} points measured")
        clouds.append((pm.points.astype(np.float64), pm.valid))
        textures.append(np.asarray(scan.texture, np.float32))
        truths.append(stack.truth)
        counts.append(pm.count)
    z = np.nanmedian(clouds[0][0][..., 2][clouds[0][1]])
    mm_per_px = z / rig.camera.fx
    rng = np.random.default_rng(seed)
    told = [np.asarray(p, float) + (rng.uniform(-nominal_error, nominal_error, 2) if k else 0.0)
            for k, p in enumerate(positions)]
    regs = register_segments(clouds, mm_per_px, nominal=told, textures=textures, init=init,
                             search=search)
    merged = np.concatenate([apply_transform(r.transform, c[0][c[1]]) for r, c in zip(regs, clouds)])
    # ground truth (twin): the part offsets and points in the true camera frame, and the
    # true pose of the calibration grid (the world frame) in that frame
    have_truth = all("offset" in t and "world_pose" in t for t in truths)
    rows = []
    for k, (reg, pos) in enumerate(zip(regs, positions)):
        # displacement the registration applies at the segment's centroid (a rigid motion
        # with a tiny tilt about the far-away camera origin is not its translation part)
        c = np.mean(clouds[k][0][clouds[k][1]], axis=0)
        est_cam = -(apply_transform(reg.transform, c[None])[0] - c)
        est = est_cam @ pose[0]                      # direction: camera -> world
        err = np.nan
        if have_truth:
            Rg = np.asarray(truths[0]["world_pose"][0], np.float64)
            true = (truths[k]["offset"] - truths[0]["offset"]) @ Rg
            err = float(np.linalg.norm(est - true) * 1e3)
        rows.append((k, float(pos[0]), float(pos[1]), float(est[0]), float(est[1]), err,
                     float(reg.rms * 1e3), int(counts[k])))
    tab = ExperimentTable("coin segments", ("segment", "pos_x_mm", "pos_y_mm", "est_dx_mm",
                                            "est_dy_mm", "reg_err_um", "overlap_rms_um",
                                            "points"), rows)
    tab.summary = {"merged_points": int(len(merged))}
    if have_truth and all("points" in t for t in truths):
        Rg, tg = (np.asarray(v, np.float64) for v in truths[0]["world_pose"])
        errs = []
        for (P, V), reg, t in zip(clouds, regs, truths):
            meas = _to_world(pose, apply_transform(reg.transform, P[V]))
            tp = np.asarray(t["points"], np.float64)[V] - (t["offset"] - truths[0]["offset"])
            true = _to_world((Rg, tg), tp)
            ok = np.isfinite(true).all(axis=1)
            errs.append(meas[ok] - true[ok])
        e = np.concatenate(errs)
        # both world frames are the grid frame; their origins are dots, so they differ by
        # whole pitches in x and y only
        e[:, :2] -= np.rint(np.median(e[:, :2], axis=0) / EDMUND_PITCH_MM) * EDMUND_PITCH_MM
        tab.summary["merged_rms_z_um"] = _rms(e[:, 2] * 1e3)
        tab.summary["merged_mean_z_um"] = float(e[:, 2].mean() * 1e3)
        tab.summary["merged_rms_xy_um"] = _rms(np.linalg.norm(e[:, :2], axis=1) * 1e3)
        tab.summary["max_reg_err_um"] = float(np.nanmax(tab.column("reg_err_um")))
    tab.extras["merged"] = merged
    tab.extras["world"] = _to_world(pose, merged)
    return tab
