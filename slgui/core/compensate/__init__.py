"""Error compensation (thesis 4.3, 4.5): phase-error LUT, optimal fringe angle (eq. 19),
overall XYZ compensation (eqs. 23-26), stored in the rig file and applied by the pipeline."""
from .angle import (FringeAngle, angle_sensitivity, optimal_angle_from_scans,
                    optimal_fringe_angle, wrap_angle)
from .phase_lut import (ChannelLUT, PhaseErrorLUT, build_phase_lut, channel_period,
                        ideal_from_plane, ideal_from_poly)
from .store import KEY, attach_compensation, compensation_of, corrections_from_rig
from .xyz import (XYZCompensation, axis_improvement, build_xyz_compensation, error_vectors,
                  rigid_transform)

__all__ = ["FringeAngle", "angle_sensitivity", "optimal_angle_from_scans",
           "optimal_fringe_angle", "wrap_angle", "ChannelLUT", "PhaseErrorLUT",
           "build_phase_lut", "channel_period", "ideal_from_plane", "ideal_from_poly", "KEY",
           "attach_compensation", "compensation_of", "corrections_from_rig",
           "XYZCompensation", "axis_improvement", "build_xyz_compensation", "error_vectors",
           "rigid_transform"]
