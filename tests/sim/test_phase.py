"""Rendering correctness: phase-shift frames rendered on a plane and decoded by a local
atan2 (here, not slgui.core.decode) give the ground-truth projector coordinate to within
the noise the sensor model predicts."""
from __future__ import annotations

import math

import numpy as np
import pytest

from slgui.core.patterns import IntensityLUT, make_preset
from slgui.sim import TwinRig, scenes

from .helpers import decode_phase, phase_set, wrap


@pytest.fixture(scope="module")
def setup():
    twin = TwinRig.macro(camera=(320, 240), seed=17, bit_depth=12)
    scene = scenes.plane(tilt=(12.0, -18.0))
    return twin, scene, twin.view(scene)


@pytest.mark.parametrize("angle,period,steps", [(0.0, 32.0, 4), (90.0, 24.0, 3), (35.0, 40.0, 6)])
def test_noise_free_phase_equals_ground_truth(setup, angle, period, steps):
    twin, scene, _ = setup
    quiet = twin.with_(noise=False, quantize=False)
    view = quiet.view(scene)
    ps, names, shifts = phase_set(1024, 768, period, steps, angle)
    fr = quiet.capture_set(view, ps)
    phi, _ = decode_phase([fr[n] for n in names], shifts)
    a = math.radians(angle)
    s = view.proj_uv[..., 0] * math.cos(a) + view.proj_uv[..., 1] * math.sin(a)
    err_px = wrap(phi - 2 * math.pi * s / period) * period / (2 * math.pi)
    m = view.valid
    # residual: pixel integration of a curved phase field, bilinear DLP pixels, 8-bit
    # pattern quantisation -> a few thousandths of a projector pixel
    assert np.abs(err_px[m]).max() < 0.02
    assert abs(err_px[m].mean()) < 2e-3


def test_noisy_phase_error_matches_the_predicted_noise(setup):
    twin, scene, view = setup
    steps, period = 4, 32.0
    ps, names, shifts = phase_set(1024, 768, period, steps)
    fr = twin.capture_set(view, ps)
    frames = [fr[n] for n in names]
    phi, B = decode_phase(frames, shifts)
    err = wrap(phi - 2 * math.pi * view.proj_uv[..., 0] / period)
    m = view.valid & (B > 50)
    # sensor noise at each pixel's mean level -> sigma_phi = sqrt(2/N) sigma / B
    mean = np.mean([f.astype(float) for f in frames], axis=0)
    sigma = np.sqrt(twin.sensor.noise_var_dn(mean))
    pred = np.sqrt(2.0 / steps) * sigma / B
    ratio = err[m].std() / np.sqrt((pred[m] ** 2).mean())
    assert abs(ratio - 1.0) < 0.1, ratio
    assert abs(err[m].mean()) < 3 * err[m].std() / np.sqrt(m.sum()) + 2e-4


def test_thesis_two_frequency_frames_need_the_gamma_lut(setup):
    # thesis preset: 3-step, 5 fringes and 1 fringe (eq. 7). With the projector's gamma
    # uncorrected the 3-step phase carries the large harmonic error the thesis' LUT
    # linearisation (3.2.1) removes; pre-distorted, both frequencies decode to the truth.
    twin, scene, _ = setup
    twin = twin.with_(noise=False, quantize=False)          # the response error alone
    view = twin.view(scene)
    raw = make_preset("thesis", 1024, 768)
    fixed = raw.with_lut(IntensityLUT(kind="gamma", gamma=2.2).to_dict())
    for ps, ok in ((raw, False), (fixed, True)):
        fr = twin.capture_set(view, ps)
        assert set(fr) == set(ps.names)
        st = ps.channels[0].stages[-1]                     # the 5-fringe set
        phi, _ = decode_phase([fr[n] for n in st.frames], st.shifts)
        err = wrap(phi - 2 * math.pi * view.proj_uv[..., 0] / st.period)
        p99 = np.percentile(np.abs(err[view.valid]), 99)
        if ok:
            assert p99 < 0.005, p99
            st0 = ps.channels[0].stages[0]                 # the single fringe
            phi0, _ = decode_phase([fr[n] for n in st0.frames], st0.shifts)
            e0 = wrap(phi0 - 2 * math.pi * view.proj_uv[..., 0] / st0.period)
            assert np.percentile(np.abs(e0[view.valid]), 99) < 0.005
        else:
            assert p99 > 0.15, p99


def test_capture_set_frames_are_independent_noise_draws(setup):
    twin, scene, view = setup
    ps = make_preset("multifreq", 1024, 768)
    fr = twin.capture_set(view, ps, names=["white", "white", "u0_s0"])
    assert len(fr) == 2                                   # dict: one entry per name
    a = twin.capture_set(view, ps, names=["white"])["white"].astype(float)
    b = twin.capture_set(view, ps, names=["white"])["white"].astype(float)
    m = view.valid
    da, db = a[m] - a[m].mean(), b[m] - b[m].mean()
    diff = a[m] - b[m]
    assert diff.std() > 0.5                               # noise differs between frames
    corr = np.corrcoef(diff[: diff.size // 2], diff[diff.size // 2: 2 * (diff.size // 2)])[0, 1]
    assert abs(corr) < 0.1
    # the difference of two frames has twice the single-frame variance
    pred = twin.sensor.noise_var_dn(0.5 * (a[m] + b[m])).mean()
    assert abs(diff.var() / (2 * pred) - 1.0) < 0.05
    assert da.std() > 0 and db.std() > 0
