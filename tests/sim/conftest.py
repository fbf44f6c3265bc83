"""Small twins shared by the sim tests (fast: 160x120 .. 320x240 cameras)."""
from __future__ import annotations

import pytest

from slgui.sim import TwinRig


@pytest.fixture(scope="session")
def macro_small() -> TwinRig:
    return TwinRig.macro(camera=(160, 120), seed=3)


@pytest.fixture(scope="session")
def macro_qvga() -> TwinRig:
    return TwinRig.macro(camera=(320, 240), seed=5)


@pytest.fixture(scope="session")
def micro_small() -> TwinRig:
    return TwinRig.micro(camera=(128, 128), projector=(256, 192), seed=7)
