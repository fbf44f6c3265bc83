"""Micro-scale system calibration from the reference table (thesis 5.4.2, 6.2).

Closed-form DLT estimate of each device (eqs 45-48, >= 14 non-coplanar points) in stage
coordinates, the stage axis that makes both devices' intrinsics skew-free
(:func:`~.dlt.stage_axis_from_projections`), then the joint LM refinement of eq. 49 with
the stage axis free. The result converts to a :class:`~slgui.core.rig.Rig` whose pinhole lenses
are the microscope models' equivalents (camera frame = world frame, ``X_p = R X_c + T``)
and whose ``extra["microscope"]`` keeps the microscope parameters, the stage axis and
the residuals, so triangulation and the rig file work unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..calibration.dotgrid import (EDMUND_DIAMETER_MM, EDMUND_PITCH_MM, DotNotFoundError,
                                   detect_dot_grid)
from ..rig import Rig
from .dlt import dlt_projection, microscope_from_projection, stage_axis_from_projections
from .model import MicroscopeModel
from .measure import fuse_and_decode
from .reference import ReferenceTable, build_reference_table, projector_points
from .refine import JointResult, refine_joint

__all__ = ["DeviceSpec", "MicroCalibration", "calibrate_micro", "microscope_from_rig",
           "ReferenceVolume", "collect_reference"]


@dataclass(frozen=True)
class DeviceSpec:
    """What the catalogue says about one device: sensor size, pixel pitch, objective f_m."""

    width: int
    height: int
    pixel_size: float       # mm
    f_m: float              # objective focal length, mm

    def __post_init__(self):
        if self.width <= 0 or self.height <= 0 or not self.pixel_size > 0 or not self.f_m > 0:
            raise ValueError(f"device spec needs positive size, pixel size and f_m: {self}")


@dataclass(frozen=True, eq=False)
class MicroCalibration:
    camera: MicroscopeModel
    projector: MicroscopeModel
    stage_axis: np.ndarray            # unit vector in the grid frame
    joint: JointResult
    initial_camera: MicroscopeModel
    initial_projector: MicroscopeModel
    n_points: int
    n_planes: int

    @property
    def camera_rms(self) -> float:
        return self.joint.camera_rms

    @property
    def projector_rms(self) -> float:
        return self.joint.projector_rms

    @property
    def stage_axis_camera(self) -> np.ndarray:
        """Stage direction in the camera (world) frame."""
        return self.camera.R @ self.stage_axis

    def rig(self) -> Rig:
        cam, proj = self.camera, self.projector
        R = proj.R @ cam.R.T
        T = proj.T - R @ cam.T
        extra = {"microscope": {
            "model": "thesis eqs 36-44 (Tsai radial k1), LM eq 49",
            "camera": cam.to_dict(), "projector": proj.to_dict(),
            "stage_axis_grid": self.stage_axis.tolist(),
            "stage_axis_camera": self.stage_axis_camera.tolist(),
            "rms_px": {"camera": self.camera_rms, "projector": self.projector_rms},
            "reference_points": self.n_points, "planes": self.n_planes,
            "world_frame": "camera frame (device poses R, T are grid -> device)"}}
        return Rig(camera=cam.to_lens(), projector=proj.to_lens(), R=R, T=T, extra=extra)

    def summary(self) -> str:
        j = self.joint
        return (f"reference points {self.n_points} on {self.n_planes} planes\n"
                f"camera    {self.camera.describe()}\n"
                f"projector {self.projector.describe()}\n"
                f"stage axis (grid frame) {np.array2string(self.stage_axis, precision=5)}\n"
                f"rms reprojection: camera {self.camera_rms:.4f} px (DLT {j.initial_rms[0]:.4f}), "
                f"projector {self.projector_rms:.4f} px (DLT {j.initial_rms[1]:.4f})")


def calibrate_micro(table: ReferenceTable, camera: DeviceSpec, projector: DeviceSpec,
                    refine_axis: bool = True, refine_k1: bool = True, refine_sx=(True, False),
                    loss: str = "linear") -> MicroCalibration:
    """DLT + joint LM (module docstring) from a reference table with projector points.
    ``refine_sx``: (camera, projector); the projector's sx stays 1 by default (thesis
    Table 21: square DMD mirrors)."""
    X0 = table.world()
    cam_ok = np.isfinite(table.cam_uv).all(axis=1)
    proj_ok = np.isfinite(table.proj_uv).all(axis=1)
    Pc = dlt_projection(X0[cam_ok], table.cam_uv[cam_ok])
    Pp = dlt_projection(X0[proj_ok], table.proj_uv[proj_ok])
    axis0 = stage_axis_from_projections([Pc, Pp]) if refine_axis else np.array([0.0, 0.0, 1.0])
    cam0 = microscope_from_projection(Pc, axis0, camera.width, camera.height,
                                      camera.pixel_size, camera.f_m)
    proj0 = microscope_from_projection(Pp, axis0, projector.width, projector.height,
                                       projector.pixel_size, projector.f_m)
    sx_free = (bool(refine_sx), bool(refine_sx)) if np.ndim(refine_sx) == 0 else tuple(map(bool, refine_sx))
    if not sx_free[0]:
        cam0 = cam0.with_(sx=1.0)
    if not sx_free[1]:
        proj0 = proj0.with_(sx=1.0)
    # The principal point is the weakest parameter of a narrow-field microscope (it trades
    # against the pose and, with distortion, against k1): refine first with it held at
    # the sensor centre (the pose absorbs the change), then release everything.
    centred = [m.with_(u0=(m.width - 1) / 2.0, v0=(m.height - 1) / 2.0) for m in (cam0, proj0)]
    stage_a = refine_joint(table.grid_xy, table.stage, table.cam_uv, table.proj_uv, *centred,
                           stage_axis=axis0, refine_axis=refine_axis, refine_k1=refine_k1,
                           refine_sx=sx_free, refine_pp=False, loss=loss)
    joint = refine_joint(table.grid_xy, table.stage, table.cam_uv, table.proj_uv,
                         stage_a.camera, stage_a.projector, stage_axis=stage_a.stage_axis,
                         refine_axis=refine_axis, refine_k1=refine_k1, refine_sx=sx_free,
                         loss=loss)
    Xa = table.world(axis0)

    def rms(m, uv, ok):
        return float(np.sqrt(((m.project(Xa[ok]) - uv[ok]) ** 2).sum(axis=1).mean()))

    joint = replace(joint, initial_rms=(rms(cam0, table.cam_uv, cam_ok),
                                        rms(proj0, table.proj_uv, proj_ok)))
    return MicroCalibration(camera=joint.camera, projector=joint.projector,
                            stage_axis=joint.stage_axis, joint=joint, initial_camera=cam0,
                            initial_projector=proj0, n_points=table.n, n_planes=table.n_planes)


def microscope_from_rig(rig: Rig) -> tuple[MicroscopeModel, MicroscopeModel]:
    """The camera and projector microscope models stored in a rig file's extra key."""
    m = rig.extra.get("microscope")
    if not isinstance(m, dict) or "camera" not in m or "projector" not in m:
        raise ValueError("rig file holds no microscope model (key 'microscope')")
    return (MicroscopeModel.from_dict(m["camera"], "microscope camera"),
            MicroscopeModel.from_dict(m["projector"], "microscope projector"))


@dataclass(frozen=True, eq=False)
class ReferenceVolume:
    """The reference table plus what it was built from (per plane)."""

    table: ReferenceTable
    detections: tuple
    projector_points: tuple
    stages: np.ndarray


def collect_reference(source, ps, stages, offsets, pitch: float = EDMUND_PITCH_MM,
                      diameter: float | None = EDMUND_DIAMETER_MM, max_dots: int | None = None,
                      options=None, align: bool = False, window: int = 9,
                      progress=None) -> ReferenceVolume:
    """Thesis 6.2: at every stage position capture the focus stack of ``ps`` (which must
    decode both projector axes), fuse with a shared selection, find the dots in the fused
    texture and map them to the projector; build the reference table."""
    if ps.find("white") is None:
        raise ValueError("the calibration pattern set needs a white frame (dot texture)")
    chans = {c.name for c in ps.channels}
    if not {"u", "v"} <= chans:
        raise ValueError("the calibration pattern set must code both projector axes (u and v), "
                         "e.g. preset 'multifreq-xy' or 'thesis-xy'")
    stages = np.asarray(stages, np.float64).ravel()
    dets, pps = [], []
    for k, z in enumerate(stages):
        stack = source.capture_stack(ps, float(z), offsets)
        scan = fuse_and_decode(stack, ps, options, align=align, window=window)
        try:
            det = detect_dot_grid(scan.texture, pitch=pitch, diameter=diameter)
        except DotNotFoundError as e:
            raise DotNotFoundError(f"stage position {z:.4f} mm: {e}") from None
        pp = projector_points(det, scan.corr.u, scan.corr.v, scan.corr.valid)
        dets.append(det)
        pps.append(pp)
        if progress is not None:
            progress(k, len(stages), det)
    table = build_reference_table(dets, stages, pps, max_dots=max_dots)
    return ReferenceVolume(table=table, detections=tuple(dets), projector_points=tuple(pps),
                           stages=stages)
