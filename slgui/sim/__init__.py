"""Digital twin of the structured-light rig: the default "hardware" and the ground truth.

``TwinRig.macro()`` / ``TwinRig.micro()`` build the thesis set-ups; ``scenes`` holds the
parts and calibration targets with exact ground truth. See ``resources/docs/architecture.md``
("Digital twin") and the module docstrings of :mod:`slgui.sim.profiles` (rig numbers),
:mod:`slgui.sim.view` (geometry, radiometry), :mod:`slgui.sim.sensor` (noise model),
:mod:`slgui.sim.response` (projector response) and :mod:`slgui.sim.optics` (defocus).
The twin never imports the decoder: it is what tests the decoder.
"""
from . import scenes
from .optics import FocusModel
from .response import ProjectorResponse
from .sensor import SensorModel
from .twin import OVERRIDES, TwinRig
from .view import View

__all__ = ["TwinRig", "scenes", "View", "SensorModel", "ProjectorResponse", "FocusModel",
           "OVERRIDES"]
