"""Acquisition engine: a worker thread owning the rig's devices, sequences as data.

    from slgui.engine import Engine, ScanSequence
    with Engine() as eng:
        eng.connect("macro-twin").result()
        res = eng.run(ScanSequence(patterns=ps, averages=10)).result()
        res.reason, res.data.result.points

See :mod:`.engine` (API), :mod:`.events` (events, Qt bridging), :mod:`.sequences`,
:mod:`.state` (run states, finish reasons, status snapshot), :mod:`.noise` (thesis 5.3.2).
"""
from .engine import Engine, EngineBusy, EngineClosed
from .events import (AwaitingUser, Decoded, Event, EventBus, FrameAcquired, LogMessage,
                     PointCloudReady, Progress, RunFinished, ScanFramesReady, SequenceData,
                     StateChanged)
from .noise import DarkTable, FlatField, NoiseProfile
from .results import (CalibrationPoses, FocusStackResult, IntensityCurve, ScanOutput,
                      StabilityResult, SweepResult, VibrationResult)
from .sequences import (CalibrationCapture, DarkFrames, FlatFieldCapture, FocusStack,
                        IntensitySweep, ScanSequence, StabilitySeries, StageSweep,
                        VibrationTrials, z_positions)
from .state import EngineStatus, FinishReason, RunResult, RunState

__all__ = ["Engine", "EngineBusy", "EngineClosed", "EngineStatus", "FinishReason", "RunResult",
           "RunState", "ScanSequence", "IntensitySweep", "VibrationTrials", "FocusStack",
           "CalibrationCapture", "StageSweep", "StabilitySeries", "DarkFrames",
           "FlatFieldCapture", "z_positions", "Event", "EventBus", "StateChanged", "Progress",
           "FrameAcquired", "ScanFramesReady", "Decoded", "PointCloudReady", "SequenceData",
           "AwaitingUser", "LogMessage", "RunFinished", "DarkTable", "FlatField", "NoiseProfile",
           "ScanOutput", "IntensityCurve", "VibrationResult", "FocusStackResult",
           "CalibrationPoses", "SweepResult", "StabilityResult"]
