"""Evaluation experiments and acceptance (thesis 4.1-4.2; VDI/VDE 2634-2), Qt-free:
geometric fits, plane z sweep, step block, stability, circle-grid lateral error,
acceptance quantities PF/PS/SD/F and per-point depth uncertainty. Each experiment takes
measurement callables, so the twin and real scans run the same code."""
from .acceptance import (Artefacts, Limits, MeasuringVolume, run_acceptance)
from .fit import PlaneFit, SphereFit, fit_plane, fit_sphere
from .plane_z import PlaneZResult, plane_z_sweep, thesis_offsets
from .stability import StabilityResult, analyze_stability, run_stability
from .step_block import StepBlockResult, analyze_step_block
from .uncertainty import UncertaintyMap, depth_uncertainty
from .xy_grid import XYGridResult, xy_grid_sweep

__all__ = ["Artefacts", "Limits", "MeasuringVolume", "run_acceptance", "PlaneFit", "SphereFit",
           "fit_plane", "fit_sphere", "PlaneZResult", "plane_z_sweep", "thesis_offsets",
           "StabilityResult", "analyze_stability", "run_stability", "StepBlockResult",
           "analyze_step_block", "UncertaintyMap", "depth_uncertainty", "XYGridResult",
           "xy_grid_sweep"]
