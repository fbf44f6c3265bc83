"""Phase-error LUT (thesis 4.3.1) on synthetic frames with a gamma response."""
import json

import numpy as np
import pytest

from slgui.core.compensate.phase_lut import PhaseErrorLUT, build_phase_lut, channel_period
from slgui.core.decode import decode
from slgui.core.patterns import make_preset


def _frames(ps, U, gamma=2.2, sigma=0.5, seed=0, nonsin=0.0):
    """Camera frames of a flat target: projector coordinate U per pixel, power response."""
    rng = np.random.default_rng(seed)
    out = {}
    for f in ps.frames:
        if f.kind == "phase":
            x = 2 * np.pi * U / f.period + f.shift
            lin = f.offset + f.amplitude * (np.cos(x) + nonsin * np.cos(2 * x)) / (1 + nonsin)
        else:
            lin = np.full(U.shape, 1.0 if f.kind == "white" else 0.0)
        img = 15 + 220 * np.clip(lin, 0, 1) ** gamma + rng.normal(0, sigma, U.shape)
        out[f.name] = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    return out


def _plane_u(h=240, w=320):
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    # a homography-like smooth map (a tilted plane seen in perspective)
    return (60 + 2.9 * xx + 0.15 * yy) / (1 + 2e-4 * xx + 1e-4 * yy)


@pytest.mark.parametrize("preset,kw", [("thesis", {}), ("multifreq", {"steps": 4})])
def test_lut_removes_periodic_error(preset, kw):
    ps = make_preset(preset, 1024, 768, **kw)
    U = _plane_u()
    corr = decode(ps, _frames(ps, U, nonsin=0.08))
    err0 = (corr.u - U)[corr.valid]
    lut = build_phase_lut(ps, corr, ideal="poly")
    fixed = lut.apply_with_pattern_set(corr, ps)
    err1 = (fixed.u - U)[corr.valid]
    rms0 = np.sqrt(np.mean((err0 - err0.mean()) ** 2))
    rms1 = np.sqrt(np.mean((err1 - err1.mean()) ** 2))
    assert rms0 > 3 * rms1, (rms0, rms1)
    # the same table corrects an independent capture of another plane
    U2 = _plane_u() * 0.97 + 11.0
    c2 = decode(ps, _frames(ps, U2, nonsin=0.08, seed=5))
    e_before = (c2.u - U2)[c2.valid]
    e_after = (lut.apply_with_pattern_set(c2, ps).u - U2)[c2.valid]
    assert np.std(e_after) < 0.4 * np.std(e_before)


def test_ground_truth_ideal_and_serialisation():
    ps = make_preset("thesis", 1024, 768)
    U = _plane_u()
    corr = decode(ps, _frames(ps, U))
    lut = build_phase_lut(ps, corr, ideal={"u": U})
    c = lut.channels["u"]
    assert c.period == pytest.approx(1024 / 5) and c.steps == 3 and c.angle_deg == 0.0
    # gamma with 3 steps: the error is dominated by the third harmonic of the phase
    spec = np.abs(np.fft.rfft(c.error))
    assert int(np.argmax(spec[1:])) + 1 == 3
    back = PhaseErrorLUT.from_dict(json.loads(json.dumps(lut.to_dict())))
    np.testing.assert_allclose(back.correct("u", corr.u), lut.correct("u", corr.u), atol=1e-4)
    # the pipeline hook corrects only channels whose period/steps/angle match the scan
    other = make_preset("thesis", 1024, 768, angle_deg=30.0)
    assert lut.apply_with_pattern_set(corr, other).u is not None
    np.testing.assert_array_equal(lut.apply_with_pattern_set(corr, other).u, corr.u)
    hooked = lut.apply_correspondence(corr)
    np.testing.assert_allclose(hooked.u, lut.correct("u", corr.u), atol=1e-4)


def test_bad_inputs():
    ps = make_preset("thesis", 1024, 768)
    U = _plane_u(40, 50)
    corr = decode(ps, _frames(ps, U))
    with pytest.raises(ValueError, match="too few"):
        build_phase_lut(ps, corr)
    with pytest.raises(ValueError, match="ends in a gray"):
        channel_period(make_preset("graycode", 1024, 768), "u")
    with pytest.raises(ValueError, match="needs the rig"):
        build_phase_lut(ps, corr, ideal="plane")
    with pytest.raises(ValueError, match="format"):
        PhaseErrorLUT.from_dict({"format": "nope"})
