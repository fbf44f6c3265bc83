"""Calibration (thesis 3.2): intensity response, camera, projector as inverse camera, rig.

Qt-free; the CLI (``slgui calibrate``, ``slgui calibrate-intensity``) and the GUI wizard
both drive :class:`CalibrationSession`.
"""
from .boards import BOARD_KINDS, BoardSpec
from .bundle import BundleResult, Observations, bundle_adjust
from .camera import DeviceCalibration, calibrate_device, flag_outlier_views
from .coverage import Coverage, coverage, hull_fraction
from .detect import BoardNotFoundError, Detection, detect_board
from .intensity import (IntensityCalibration, LinearityCheck, ResponseCurve, SweepPlan,
                        analyse_response, drift_analysis, linearity_residual, measure_response)
from .model import LensModel
from .projector import CORNER_METHODS, ProjectorPoints, projector_points
from .session import CalibrationOptions, CalibrationSession, PoseRecord, SessionResult
from .stereo import PoseData, RigCalibration, calibrate_rig

__all__ = ["BOARD_KINDS", "BoardSpec", "BundleResult", "Observations", "bundle_adjust",
           "DeviceCalibration", "calibrate_device", "flag_outlier_views", "Coverage",
           "coverage", "hull_fraction", "BoardNotFoundError", "Detection", "detect_board",
           "IntensityCalibration", "LinearityCheck", "ResponseCurve", "SweepPlan",
           "analyse_response", "drift_analysis", "linearity_residual", "measure_response",
           "LensModel", "CORNER_METHODS", "ProjectorPoints", "projector_points",
           "CalibrationOptions", "CalibrationSession", "PoseRecord", "SessionResult",
           "PoseData", "RigCalibration", "calibrate_rig"]
