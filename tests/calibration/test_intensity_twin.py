"""Intensity calibration on the digital twin: gamma 2.2 projector with saturation.

The LUT must linearise the captured response within +-2.5 grey levels (thesis Fig 26)
and cut the phase error of a flat scan with the thesis' 3-step patterns (eqs 3-7),
which are sensitive to the response's harmonics.
"""
import numpy as np
import pytest
from scipy import ndimage

from slgui.core.calibration.intensity import (SweepPlan, analyse_response, linearity_residual,
                                              measure_response)
from slgui.core.decode import decode
from slgui.core.patterns import make_preset
from slgui.sim import TwinRig, scenes

SATURATION = 0.92          # normalised command above which the projector output is flat


@pytest.fixture(scope="module")
def setup():
    twin = TwinRig.macro(camera=(320, 240), seed=3).with_(gamma=2.2, saturation=SATURATION)
    view = twin.view(scenes.make("plane"))
    plan = SweepPlan.make(step=2, roi=(100, 100))

    def sweep(lut=None):
        fr = twin.capture_set(view, plan.pattern_set(1024, 768, lut))
        return measure_response({lv: [fr[plan.frame_name(lv)]] for lv in plan.levels},
                                roi=plan.roi)

    raw = sweep()
    cal = analyse_response(raw)
    return twin, view, plan, sweep, raw, cal


def test_response_analysis_finds_gamma_and_saturation(setup):
    _, _, _, _, raw, cal = setup
    assert cal.gamma == pytest.approx(2.2, abs=0.05)
    assert cal.plateau_level == pytest.approx(SATURATION * 255, abs=4)
    assert cal.usable[1] <= SATURATION * 255 + 2 and cal.camera_saturation_level is None
    assert any("projector saturation" in w for w in cal.warnings)


def test_lut_linearises_within_thesis_tolerance(setup, capsys):
    _, _, _, sweep, raw, cal = setup
    before = linearity_residual(raw, *cal.usable)
    after = linearity_residual(sweep(cal.lut("table").to_dict()))
    with capsys.disabled():
        print(f"\ntwin gamma 2.2: response deviation from linear {before.max_abs:.2f} grey levels "
              f"before the LUT, {after.max_abs:.2f} after (RMS {after.rms:.2f})")
    assert before.max_abs > 10
    assert after.ok and after.max_abs <= 2.5 and after.within == (0.0, 255.0)


def test_phase_error_of_a_flat_scan_drops(setup, capsys):
    twin, view, _, _, _, cal = setup
    ps = make_preset("thesis", 1024, 768)
    pts = view.points.reshape(-1, 3)
    u_true = twin.rig.projector.project(twin.rig.to_projector(pts))[:, 0].reshape(view.valid.shape)
    inner = ndimage.binary_erosion(view.valid, iterations=3)
    rms = {}
    for name, p in (("raw", ps), ("lut", ps.with_lut(cal.lut("table").to_dict()))):
        corr = decode(p, twin.capture_set(view, p))
        m = inner & corr.valid
        assert m.sum() > 0.9 * inner.sum()
        e = (corr.u - u_true)[m]
        rms[name] = float(np.sqrt(np.mean(e ** 2)))
    with capsys.disabled():
        print(f"flat-scan projector-coordinate error (3-step thesis patterns): RMS "
              f"{rms['raw']:.3f} px without LUT, {rms['lut']:.3f} px with LUT")
    assert rms["lut"] < 0.2 * rms["raw"]
