"""Bad input raises ValueError naming the problem."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.patterns import make_preset
from slgui.sim import ProjectorResponse, SensorModel, TwinRig, scenes


@pytest.fixture(scope="module")
def tv():
    twin = TwinRig.macro(camera=(48, 36), seed=0)
    return twin, twin.view(scenes.plane())


def test_pattern_image_problems(tv):
    twin, view = tv
    with pytest.raises(ValueError, match="1024x768"):
        twin.capture(view, np.zeros((100, 200), np.uint8))
    with pytest.raises(ValueError, match="2-D"):
        twin.capture(view, np.zeros((768, 1024, 3), np.uint8))
    with pytest.raises(ValueError, match="NaN"):
        twin.capture(view, np.full((768, 1024), np.nan))
    with pytest.raises(ValueError, match="integer or float"):
        twin.capture(view, np.zeros((768, 1024), bool))
    with pytest.raises(ValueError, match="exposure"):
        twin.capture(view, np.zeros((768, 1024)), exposure=-1)
    with pytest.raises(ValueError, match="rng"):
        twin.capture(view, np.zeros((768, 1024)), rng="seed")
    with pytest.raises(ValueError, match="jitter"):
        twin.capture(view, np.zeros((768, 1024)), jitter=(1.0,))


def test_capture_set_problems(tv):
    twin, view = tv
    with pytest.raises(ValueError, match="512x384 projector"):
        twin.capture_set(view, make_preset("thesis", 512, 384))
    with pytest.raises(ValueError, match="not in the pattern set"):
        twin.capture_set(view, make_preset("thesis", 1024, 768), names=["nope"])
    with pytest.raises(ValueError, match="PatternSet"):
        twin.capture_set(view, {"white": None})


def test_view_from_another_twin_is_rejected(tv):
    twin, view = tv
    other = TwinRig.macro(camera=(48, 36), seed=0, supersample=1)
    with pytest.raises(ValueError, match="twin.view"):
        other.capture(view, np.zeros((768, 1024)))
    with pytest.raises(ValueError, match="View"):
        twin.capture("not a view", np.zeros((768, 1024)))


def test_bad_twin_settings():
    with pytest.raises(ValueError, match="unknown twin override 'gama'"):
        TwinRig.macro(camera=(48, 36)).with_(gama=2.0)
    with pytest.raises(ValueError, match="640x480"):
        TwinRig.macro(camera="640by480")
    with pytest.raises(ValueError, match="out of range"):
        TwinRig.macro(camera=(4, 3))
    with pytest.raises(ValueError, match="bit depth"):
        SensorModel(bit_depth=9)
    with pytest.raises(ValueError, match="shot noise mode"):
        TwinRig.macro(camera=(48, 36), shot="loud")
    with pytest.raises(ValueError, match="gamma"):
        ProjectorResponse(gamma=0)
    with pytest.raises(ValueError, match="non-decreasing"):
        ProjectorResponse(curve=[0.0, 0.5, 0.4, 1.0])
    with pytest.raises(ValueError, match="supersample"):
        TwinRig.macro(camera=(48, 36), supersample=0)
    with pytest.raises(ValueError, match="fill factor"):
        TwinRig.macro(camera=(48, 36), fill_factor=0)


def test_bad_scenes():
    with pytest.raises(ValueError, match="unknown scene 'teapot'"):
        scenes.make("teapot")
    with pytest.raises(ValueError, match="no micro version"):
        scenes.make("charuco", micro=True)
    with pytest.raises(ValueError, match="radius"):
        scenes.sphere(radius=-1)
    with pytest.raises(ValueError, match="step heights"):
        scenes.step_block(steps=(1.0, -2.0))
    with pytest.raises(ValueError, match="dictionary"):
        scenes.charuco(dictionary="DICT_NOPE")
    with pytest.raises(ValueError, match="overlaps"):
        scenes.circle_grid(4, 5, 5.0, diameter=6.0, asymmetric=False)
    with pytest.raises(ValueError, match="rotation"):
        scenes.checkerboard(pose=(np.diag([1.0, 1.0, -1.0]), (0, 0, 300)))
    with pytest.raises(ValueError, match="albedo"):
        scenes.plane(albedo=1.5)
    with pytest.raises(ValueError, match="teeth"):
        scenes.gear(teeth=3)
    with pytest.raises(KeyError, match="region"):
        sc = scenes.plane()
        sc.region_mask(TwinRig.macro(camera=(16, 12)).view(sc), "nope")
