"""Engine test fixtures: small twin profiles, engines that always shut down."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from slgui.engine import Engine
from slgui.io.profiles import parse_profile

CAM = (160, 120)
PROJ = (256, 192)


def profile(**over):
    """A small macro-twin profile (dict overrides are merged one level deep)."""
    d = {"format": "slgui-rig-profile", "version": 1, "name": "test-twin",
         "twin": {"kind": "macro", "seed": 5, "scene": "plane", "exposure_ref_us": 4800.0,
                  "params": {"camera": list(CAM), "projector": list(PROJ)}},
         "sync": {"exposure_us": 4800.0, "illumination_us": 4800.0, "pulse_width_us": 10.0,
                  "period_us": 9800.0},
         "acquisition": {"frame_timeout_s": 2.0},
         "camera": {"driver": "twin"}, "projector": {"driver": "twin"},
         "trigger": {"driver": "twin"}, "stage": {"driver": "twin", "limits": [-5.0, 5.0]}}
    for k, v in over.items():
        if v is None:
            d.pop(k, None)
        elif isinstance(v, dict) and isinstance(d.get(k), dict):
            d[k] = {**d[k], **v}
        else:
            d[k] = v
    return parse_profile(copy.deepcopy(d))


@pytest.fixture
def engine():
    eng = Engine()
    yield eng
    eng.shutdown()


@pytest.fixture
def connected(engine):
    engine.connect(profile()).result(60)
    return engine


@pytest.fixture(scope="session")
def ps():
    from slgui.core.patterns import make_preset

    return make_preset("multifreq", *PROJ)


def direct_frames(ps, seed=5, stage_z=0.0, **twin_kw):
    """The library path the engine must reproduce: a fresh twin, capture_set, reconstruct."""
    from slgui.core.pipeline import reconstruct
    from slgui.sim import TwinRig, scenes

    tw = TwinRig.macro(camera=CAM, projector=PROJ, seed=seed, **twin_kw)
    view = tw.view(scenes.make("plane"), stage_z=stage_z)
    frames = tw.capture_set(view, ps)
    return frames, reconstruct(tw.rig, ps, frames), view


def point_error(result, view) -> np.ndarray:
    ok = result.valid & view.valid
    return np.linalg.norm(result.points[ok] - view.points[ok], axis=-1)
