"""The engine as a :class:`~slgui.core.micro.StackSource` (Qt-free).

``capture_stack(ps, z, offsets)`` moves the stage to ``z``, refocuses (the focus drive
follows the stage by ``follow`` x the stage move from the in-focus position ``focus0`` at
``z0``, thesis 6.2: both microscopes refocused on the part after every stage move) and runs
a :class:`~slgui.engine.sequences.FocusStack` of the pattern set at ``focus + offsets``.
It blocks, so call it off the GUI thread (the calibration wizard runs
:func:`~slgui.core.micro.collect_reference` on a background thread with it).
"""
from __future__ import annotations

import threading

import numpy as np

from ...core.micro.acquire import FocusStack
from ...engine.sequences import FocusStack as FocusStackSequence

__all__ = ["EngineStackSource", "Canceled"]


class Canceled(RuntimeError):
    """The user stopped the sweep."""


class EngineStackSource:
    def __init__(self, engine, focus0: float = 0.0, z0: float = 0.0, follow: float = 1.0,
                 timeout_s: float = 600.0):
        devs = engine.devices
        if devs is None:
            raise ValueError("engine is not connected")
        if devs.stage is None or devs.focus is None:
            raise ValueError("the micro calibration needs a stage and a focus drive")
        self.engine = engine
        self.focus0, self.z0, self.follow = float(focus0), float(z0), float(follow)
        self.timeout_s = float(timeout_s)
        h, w = devs.camera.sensor_shape
        pw, ph = devs.projector.resolution
        self.camera_shape = (int(h), int(w))
        self.projector_shape = (int(ph), int(pw))
        self.stop = threading.Event()

    def focus_at(self, stage_z: float) -> float:
        return self.focus0 + self.follow * (float(stage_z) - self.z0)

    def capture_stack(self, ps, stage_z, offsets, position=(0.0, 0.0)) -> FocusStack:
        if self.stop.is_set():
            raise Canceled("sweep canceled")
        if tuple(position) != (0.0, 0.0):
            raise ValueError("lateral positions need an x-y stage, which this rig has not")
        eng = self.engine
        eng.move_stage(float(stage_z)).result(self.timeout_s)
        offs = np.asarray(offsets, np.float64).ravel()
        fc = self.focus_at(stage_z)
        seq = FocusStackSequence(positions=tuple(float(fc + o) for o in offs), patterns=ps,
                                 label=f"focus stack at z = {float(stage_z):.4f} mm")
        res = eng.run(seq).result(self.timeout_s)
        if not res.ok:
            if res.reason.value == "canceled" or self.stop.is_set():
                raise Canceled("sweep canceled")
            raise ValueError(f"focus stack at z = {float(stage_z):.4f} mm: {res.message}")
        return FocusStack(stage_z=float(stage_z), offsets=offs, levels=tuple(res.data.slices))
