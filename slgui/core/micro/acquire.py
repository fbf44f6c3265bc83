"""Focus-stack acquisition contract of the micro system (thesis 5.4.2, 5.5, 6.2).

At every stage position the thesis refocuses the camera and projector microscopes on the
part and captures K focus levels (28 on the hardware) of every pattern frame, both
focus drives stepping together. The library code here never talks to hardware or the
twin directly: it takes a :class:`StackSource` (the twin adapter in the CLI, later the
engine with real stage/focus devices) that returns a :class:`FocusStack`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from ..patterns import PatternSet

__all__ = ["FocusStack", "StackSource", "focus_offsets", "stage_positions"]


def focus_offsets(levels: int = 28, step: float = 0.001) -> np.ndarray:
    """``levels`` focus offsets (mm) centred on the in-focus position, ``step`` apart."""
    n = int(levels)
    if n < 1:
        raise ValueError(f"need at least 1 focus level, got {levels!r}")
    if not step > 0:
        raise ValueError(f"focus step must be > 0 mm, got {step!r}")
    return (np.arange(n) - (n - 1) / 2.0) * float(step)


def stage_positions(count: int = 20, step: float = 0.01, start: float = 0.0) -> np.ndarray:
    """Stage positions (mm): thesis 6.2 default 20 positions 0.01 mm apart."""
    n = int(count)
    if n < 1:
        raise ValueError(f"need at least 1 stage position, got {count!r}")
    if not step > 0:
        raise ValueError(f"stage step must be > 0 mm, got {step!r}")
    return float(start) + np.arange(n) * float(step)


@dataclass(frozen=True, eq=False)
class FocusStack:
    """The K focus levels of one stage position: ``levels[k]`` maps frame name -> image.

    ``truth`` (twin only, optional): ``points`` (H, W, 3) and ``valid`` (H, W) ground
    truth in the camera frame, ``features`` (N, 3) target feature centres, ``offset``
    (3,) the part's displacement in the camera frame.
    """

    stage_z: float
    offsets: np.ndarray
    levels: tuple
    position: tuple = (0.0, 0.0)
    truth: dict = field(default_factory=dict)

    def __post_init__(self):
        if len(self.levels) < 1:
            raise ValueError("focus stack has no levels")
        if len(self.levels) != len(self.offsets):
            raise ValueError(f"{len(self.levels)} focus levels for {len(self.offsets)} offsets")
        names = set(self.levels[0])
        for k, lv in enumerate(self.levels):
            if set(lv) != names:
                raise ValueError(f"focus level {k} holds other frames than level 0")

    @property
    def names(self) -> list[str]:
        return list(self.levels[0])

    def frame_stack(self, name: str) -> list[np.ndarray]:
        """The K slices of one frame."""
        return [lv[name] for lv in self.levels]


@runtime_checkable
class StackSource(Protocol):
    """Anything that moves the stage/part and captures focus stacks of a pattern set."""

    camera_shape: tuple        # (H, W)
    projector_shape: tuple     # (H, W)

    def capture_stack(self, ps: PatternSet, stage_z: float, offsets: Sequence[float],
                      position: tuple = (0.0, 0.0)) -> FocusStack: ...
