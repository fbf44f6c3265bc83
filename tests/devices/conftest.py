"""Fixtures of the device tests: GenTL producers, a small digital twin, emulators."""
from __future__ import annotations

import numpy as np
import pytest

from . import gentl_producers

SMALL_CAMERA = (160, 120)
SMALL_PROJECTOR = (256, 192)


@pytest.fixture(scope="session")
def viky_cti() -> str:
    return gentl_producers.viky_cti()


@pytest.fixture(scope="session")
def tlsimu_cti() -> str:
    try:
        return gentl_producers.tlsimu_cti()
    except RuntimeError as e:
        pytest.fail(str(e))


@pytest.fixture(scope="session")
def small_twin():
    from slgui.sim import TwinRig

    return TwinRig.macro(camera=SMALL_CAMERA, projector=SMALL_PROJECTOR, seed=0)


@pytest.fixture(scope="session")
def plane_scene():
    from slgui.sim import scenes

    return scenes.make("plane")


@pytest.fixture
def bench(small_twin, plane_scene):
    from slgui.devices.twin import TwinBench

    return TwinBench(small_twin, scene=plane_scene, exposure_ref_us=4800.0, seed=1)


@pytest.fixture
def trigger_emulator():
    from slgui.devices.emulators.trigger_firmware import TriggerFirmwareEmulator

    emu = TriggerFirmwareEmulator(time_scale=0.05).start()
    yield emu
    emu.stop()


@pytest.fixture
def gcs_emulator():
    from slgui.devices.emulators.gcs_stage import GCSStageEmulator

    emu = GCSStageEmulator(time_scale=0.01).start()
    yield emu
    emu.stop()


def patterns(n: int, shape=(12, 16), seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.integers(0, 256, shape, dtype=np.uint8) for _ in range(n)]
