"""Hardware layer: one protocol per role, twin devices, real drivers and their wire fakes.

Roles (``slgui.devices.<module>``): :class:`~.camera.Camera`, :class:`~.projector.Projector`,
:class:`~.trigger.TriggerController`, :class:`~.stage.LinearStage` and
:class:`~.stage.FocusDrive`. Public methods validate, lock (one lock per device) and log
over small ``_do_*`` hooks; ``capabilities()`` returns the role's flags
(:mod:`.capabilities`); every wait has a timeout; devices are context managers.

=================  =========================================================================
twin               :mod:`.twin` (TwinBench + a twin device per role, rendering via slgui.sim)
camera             :mod:`.gentl_camera` (harvesters GenTL)
projector          :mod:`.presenter` (HDMI window, Qt side in slgui.ui.projector_window),
                   :mod:`.dlpc350` (LightCrafter 4500 USB-HID)
trigger            :mod:`.serial_trigger` (resources/firmware/slgui_trigger)
stage / focus      :mod:`.gcs_stage` (PI GCS subset)
emulators          :mod:`.emulators` (firmware on a pty, GCS on a pty, DLPC350 HID fake)
timing             :mod:`.sync` (thesis Tables 16/19 planner)
profiles -> devices :mod:`.registry`
=================  =========================================================================
"""
from .base import Device, DeviceInfo
from .camera import Camera, Frame, Roi, TriggerMode
from .capabilities import AxisCaps, CameraCaps, ProjectorCaps, TriggerCaps
from .errors import (DeviceDisconnected, DeviceError, DeviceNotFound, DeviceStateError,
                     DeviceTimeout, ProtocolError, StageError)
from .projector import Projector, SequenceTrigger
from .stage import FocusDrive, LinearAxis, LinearStage
from .sync import SyncPlan, fastest_plan, plan_sync
from .trigger import TriggerConfig, TriggerController, TriggerState, TriggerStatus

__all__ = ["Device", "DeviceInfo", "Camera", "Frame", "Roi", "TriggerMode", "Projector",
           "SequenceTrigger", "TriggerController", "TriggerConfig", "TriggerState",
           "TriggerStatus", "LinearAxis", "LinearStage", "FocusDrive", "CameraCaps",
           "ProjectorCaps", "TriggerCaps", "AxisCaps", "DeviceError", "DeviceTimeout",
           "DeviceNotFound", "DeviceDisconnected", "ProtocolError", "DeviceStateError",
           "StageError", "SyncPlan", "plan_sync", "fastest_plan"]
