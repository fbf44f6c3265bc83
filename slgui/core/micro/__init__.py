"""Micro-scale structured light (thesis chapters 5-6): microscope camera/projector model
(eqs 36-44), DLT initial estimate (eqs 45-48), joint LM refinement (eq. 49), the
stage-moved dot-grid reference table, and the micro experiments (6.3)."""
from .acquire import FocusStack, StackSource, focus_offsets, stage_positions
from .calibrate import (DeviceSpec, MicroCalibration, ReferenceVolume, calibrate_micro,
                        collect_reference, microscope_from_rig)
from .measure import FusedScan, fuse_and_decode, fuse_stack_frames, measure_points, triangulate_sparse
from .dlt import (MIN_POINTS, decompose_projection, dlt_microscope, dlt_projection,
                  microscope_from_projection, stage_axis_from_projections)
from .model import MicroscopeModel
from .reference import ReferenceTable, build_reference_table, projector_points
from .refine import JointResult, refine_joint, stage_axis_from_angles, world_points

__all__ = ["FocusStack", "StackSource", "focus_offsets", "stage_positions", "ReferenceVolume",
           "collect_reference", "FusedScan", "fuse_and_decode", "fuse_stack_frames",
           "measure_points", "triangulate_sparse", "DeviceSpec", "MicroCalibration", "calibrate_micro", "microscope_from_rig",
           "MIN_POINTS", "decompose_projection", "dlt_microscope", "dlt_projection",
           "microscope_from_projection", "stage_axis_from_projections", "MicroscopeModel",
           "ReferenceTable", "build_reference_table", "projector_points", "JointResult",
           "refine_joint", "stage_axis_from_angles", "world_points"]
