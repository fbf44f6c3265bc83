"""Projector intensity response measured through the camera, as the thesis' intensity
calibration does (uniform command sweep, 3.2.1): gamma, arbitrary curves, saturation,
dead zone, and LUT pre-distortion giving a linear response."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.patterns import IntensityLUT
from slgui.sim import ProjectorResponse, TwinRig, scenes


@pytest.fixture(scope="module")
def quiet():
    twin = TwinRig.macro(camera=(64, 48), seed=0, noise=False, quantize=False, ambient=0.0,
                         bit_depth=12, dark_current_e=0.0)
    return twin


def _sweep(twin, levels):
    view = twin.view(scenes.plane())
    m = view.valid
    out = []
    for c in levels:
        img = twin.capture(view, np.full(twin.projector_shape, c, np.uint8))
        out.append(img[m].mean() - twin.sensor.black_dn)
    return np.array(out)


def test_gamma_measured_through_a_uniform_sweep(quiet):
    levels = np.arange(0, 256, 15)
    y = _sweep(quiet, levels)
    black = quiet.response.black
    x = levels / 255.0
    # normalise: y = k * (black + (1 - black) x^g)
    k = y[-1]
    f = (y / k - black) / (1 - black)
    good = x > 0.05
    g = np.polyfit(np.log(x[good]), np.log(f[good]), 1)[0]
    assert abs(g - 2.2) < 0.01, g
    np.testing.assert_allclose(y / k, quiet.response(x), rtol=1e-5, atol=1e-7)
    assert abs(y[0] / k - black) < 1e-6          # DLP black level (1 / contrast)


def test_other_gamma_and_saturation(quiet):
    twin = quiet.with_(gamma=1.8, saturation=0.8, dead_zone=0.1, projector_black=0.0)
    levels = np.arange(0, 256, 5)
    y = _sweep(twin, levels)
    x = levels / 255.0
    expect = np.clip((x - 0.1) / 0.7, 0, 1) ** 1.8
    np.testing.assert_allclose(y / y.max(), expect, atol=1e-6)
    np.testing.assert_allclose(y[x >= 0.8], y[-1], rtol=1e-6)     # saturated plateau
    np.testing.assert_allclose(y[x <= 0.1], 0.0, atol=1e-4)        # dead zone


def test_arbitrary_response_curve(quiet):
    # an S-shaped curve like the thesis' measured camera-projector response (Fig 24)
    xs = np.linspace(0, 1, 33)
    curve = 0.5 * (1 + np.tanh(6 * (xs - 0.5)))
    curve = (curve - curve[0]) / (curve[-1] - curve[0])
    twin = quiet.with_(response=ProjectorResponse(curve=curve, black=0.0))
    levels = np.arange(0, 256, 17)
    y = _sweep(twin, levels)
    np.testing.assert_allclose(y / y[-1], np.interp(levels / 255.0, xs, curve), atol=1e-6)
    f = lambda x: np.sqrt(x)                                        # callable form
    twin2 = quiet.with_(response=ProjectorResponse(curve=f, black=0.0))
    y2 = _sweep(twin2, levels)
    np.testing.assert_allclose(y2 / y2[-1], np.sqrt(levels / 255.0), atol=1e-6)


def test_gamma_lut_predistortion_linearises_the_response(quiet):
    lut = IntensityLUT(kind="gamma", gamma=2.2)
    desired = np.linspace(0, 1, 18)
    view = quiet.view(scenes.plane())
    y = []
    for d in desired:
        cmd = np.full(quiet.projector_shape, lut.encode_float(d) / 255.0)     # float command
        y.append(quiet.capture(view, cmd)[view.valid].mean() - quiet.sensor.black_dn)
    y = np.array(y)
    lin = (y - y[0]) / (y[-1] - y[0])
    np.testing.assert_allclose(lin, desired, atol=1e-6)


def test_uint16_commands_use_the_projector_bit_depth(quiet):
    twin = quiet.with_(projector_bits=10)
    view = twin.view(scenes.plane())
    a = twin.capture(view, np.full(twin.projector_shape, 1023, np.uint16))
    b = twin.capture(view, np.full(twin.projector_shape, 1.0))
    np.testing.assert_allclose(a, b, rtol=1e-6)
    with pytest.raises(ValueError, match="0..1023"):
        twin.capture(view, np.full(twin.projector_shape, 2000, np.uint16))
