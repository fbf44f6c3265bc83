"""Sensor model: temporal noise matches shot + read + quantisation, saturation at the
sensor maximum, 8/10/12-bit quantisation, exposure scaling, PRNU fixed pattern."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.sim import SensorModel, TwinRig, scenes

from .helpers import uniform


@pytest.fixture(scope="module")
def flat():
    twin = TwinRig.macro(camera=(96, 72), seed=21, ambient=0.0, bit_depth=12)
    view = twin.view(scenes.plane())
    return twin, view


@pytest.mark.parametrize("level,exposure", [(1.0, 1.0), (0.6, 0.5), (0.0, 1.0)])
def test_temporal_variance_matches_shot_plus_read_noise(flat, level, exposure):
    twin, view = flat
    frames = np.stack([twin.capture(view, uniform(twin, level), exposure=exposure)
                       for _ in range(120)]).astype(np.float64)
    mean = frames.mean(axis=0)
    var = frames.var(axis=0, ddof=1)
    pred = twin.sensor.noise_var_dn(mean)
    ratio = var.mean() / pred.mean()
    # 120 frames x 6912 pixels: the estimate of the mean variance is good to ~0.2 %
    assert abs(ratio - 1.0) < 0.03, ratio
    if level == 0.0:
        # projector black + dark current: read noise dominates
        sens = twin.sensor
        assert pred.mean() < 2.0 * (sens.read_noise_e / sens.gain) ** 2 + 0.1


def test_exact_poisson_mode_has_poisson_moments():
    # unquantised, no read noise, ~30 e-: variance = mean and skewness = 1 / sqrt(mean)
    twin = TwinRig.macro(camera=(64, 48), seed=2, ambient=0.0, bit_depth=12, shot="poisson",
                         read_noise_e=0.0, signal_e=40.0, dark_current_e=0.0, quantize=False)
    view = twin.view(scenes.plane())
    frames = np.stack([twin.capture(view, uniform(twin, 1.0)) for _ in range(200)]).astype(float)
    e = twin.sensor.electrons_of_dn(frames)
    lam = e.mean(0)
    assert 15 < lam.mean() < 40
    assert abs(e.var(0, ddof=1).mean() / lam.mean() - 1.0) < 0.03
    z = (e - lam) / e.std(0)
    skew = (z ** 3).mean(0)
    assert abs(skew.mean() * np.sqrt(lam.mean()) - 1.0) < 0.2
    # the electron counts are integers: Poisson, not a normal approximation
    np.testing.assert_allclose(e, np.rint(e), atol=1e-2)


def test_saturation_at_sensor_max(flat):
    twin, view = flat
    img = twin.capture(view, uniform(twin, 1.0), exposure=5.0)
    assert img.dtype == np.uint16
    assert img.max() == 4095
    assert (img == 4095).mean() > 0.99
    assert twin.max_level == 4095


@pytest.mark.parametrize("bits,dtype", [(8, np.uint8), (10, np.uint16), (12, np.uint16)])
def test_quantisation_levels(bits, dtype):
    s = SensorModel(bit_depth=bits, shot="off", read_noise_e=0.0, dark_current_e=0.0,
                    black_level=0.0, signal_e=1.0, full_well_e=1.0)
    ramp = np.linspace(0, 1.2, 40001, dtype=np.float32).reshape(1, -1)
    img = s.expose(ramp, 1.0, np.random.default_rng(0))
    assert img.dtype == dtype
    mx = (1 << bits) - 1
    assert img.max() == mx and img.min() == 0
    # every level 0..max appears and is the rounded, clipped irradiance
    np.testing.assert_array_equal(np.unique(img), np.arange(mx + 1))
    np.testing.assert_array_equal(img[0], np.clip(np.rint(ramp[0].astype(np.float64) * mx), 0, mx))


def test_exposure_scales_the_signal_linearly():
    twin = TwinRig.macro(camera=(64, 48), seed=1, noise=False, quantize=False, bit_depth=12)
    view = twin.view(scenes.plane())
    black = twin.sensor.black_dn
    m = [twin.capture(view, uniform(twin, 1.0), exposure=e)[view.valid].mean() - black
         for e in (0.2, 0.4, 0.8)]
    # signal and dark current both integrate over the exposure time
    np.testing.assert_allclose(m[1:], 2 * np.array(m[:2]), rtol=1e-5)
    assert m[0] > 100


def test_prnu_is_a_fixed_pattern():
    twin = TwinRig.macro(camera=(64, 48), seed=9, prnu=0.02, ambient=0.0, bit_depth=12)
    flat = twin.with_(prnu=0.0, noise=False, quantize=False)
    view = twin.view(scenes.plane())
    ref = flat.capture(flat.view(scenes.plane()), uniform(twin, 1.0)) - twin.sensor.black_dn

    def gain_map():
        a = np.stack([twin.capture(view, uniform(twin, 1.0)) for _ in range(40)]).astype(float)
        return (a.mean(0) - twin.sensor.black_dn) / ref

    g1, g2 = gain_map(), gain_map()
    assert abs(g1.std() / 0.02 - 1.0) < 0.2          # the pixel gains scatter by 2 %
    d1, d2 = g1 - g1.mean(), g2 - g2.mean()
    corr = (d1 * d2).sum() / np.sqrt((d1 * d1).sum() * (d2 * d2).sum())
    assert corr > 0.8                                # and the same gains every frame


def test_noise_off_is_deterministic(flat):
    twin, view = flat
    quiet = twin.with_(noise=False)
    v = quiet.view(scenes.plane())
    a = quiet.capture(v, uniform(quiet, 0.7))
    b = quiet.capture(v, uniform(quiet, 0.7))
    np.testing.assert_array_equal(a, b)
