"""Capability flags: what a driver can do, so the engine adapts and the UI greys out the rest.

Each role has its own :class:`enum.Flag`; ``device.capabilities()`` returns one value
(a set of flags). Example: a camera without ``HARDWARE_TRIGGER`` makes the engine fall
back to software-timed acquisition (show pattern, confirm, trigger, grab).
"""
from __future__ import annotations

import enum

__all__ = ["CameraCaps", "ProjectorCaps", "TriggerCaps", "AxisCaps"]


class CameraCaps(enum.Flag):
    NONE = 0
    FREE_RUN = enum.auto()          # continuous acquisition
    SOFTWARE_TRIGGER = enum.auto()  # one frame per trigger() call
    HARDWARE_TRIGGER = enum.auto()  # one frame per pulse on a trigger line
    EXPOSURE = enum.auto()          # settable exposure time
    GAIN = enum.auto()              # settable analogue gain
    ROI = enum.auto()               # settable region of interest
    PIXEL_FORMAT = enum.auto()      # settable pixel format / bit depth
    TIMESTAMPS = enum.auto()        # device timestamps on frames


class ProjectorCaps(enum.Flag):
    NONE = 0
    SHOW_IMAGE = enum.auto()        # show an arbitrary image now
    PRESENT_CONFIRM = enum.auto()   # show() returns only after the frame is on screen
    PRELOAD = enum.auto()           # images can be stored and shown by index
    SEQUENCE = enum.auto()          # a preloaded sequence can run by itself
    TRIGGER_INPUT = enum.auto()     # the sequence advances on an external trigger
    TRIGGER_OUTPUT = enum.auto()    # the projector emits a trigger per pattern
    ILLUMINATION_TIME = enum.auto() # settable exposure (illumination) time per pattern
    POWER = enum.auto()             # settable LED/lamp power


class TriggerCaps(enum.Flag):
    NONE = 0
    PULSE_TRAIN = enum.auto()       # width/period/count pulse train
    DELAY = enum.auto()             # projector channel delayed against the camera channel
    ARM = enum.auto()               # arm, then start on command or external edge
    STATUS = enum.auto()            # pulses sent / state readback


class AxisCaps(enum.Flag):
    NONE = 0
    HOME = enum.auto()              # reference move
    VELOCITY = enum.auto()          # settable velocity
    LIMITS = enum.auto()            # soft limits read from the controller
    STOP = enum.auto()              # immediate stop
