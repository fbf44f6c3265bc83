"""Intensity calibration (thesis 3.2.1-3.2.2) on synthetic response curves.

(The digital-twin sweep with gamma 2.2 and saturation, and the phase error of a flat scan
before/after the LUT, are in test_intensity_twin.py.)
"""
import numpy as np
import pytest

from slgui.core.calibration.intensity import (SweepPlan, analyse_response, drift_analysis,
                                              linearity_residual, measure_response)
from slgui.core.patterns import IntensityLUT, render_frame


def _capture(response, rng, shape=(40, 50), noise=0.8, smax=255):
    """A camera: ROI grey level = response(command) + noise, 8-bit, clipped."""
    def cap(cmd):
        img = response(np.full(shape, float(cmd))) + rng.normal(0, noise, shape)
        return np.clip(np.rint(img), 0, smax).astype(np.uint8)
    return cap


def _sweep(cap, plan, lut=None, reps=2):
    ps = plan.pattern_set(8, 6, None if lut is None else lut.to_dict())
    out = {}
    for lv in plan.levels:
        cmd = render_frame(ps, plan.frame_name(lv))[0, 0]
        out[lv] = [cap(cmd) for _ in range(reps)]
    return measure_response(out, roi=(30, 30))


def s_curve(x):
    """Dead zone below 30, linear 30..200 (slope 1.2), soft knee, flat from 220."""
    x = np.asarray(x, float)
    d = np.clip(x - 200, 0, 20)
    return 5 + 1.2 * np.clip(np.minimum(x, 200) - 30, 0, None) + 1.2 * d - 0.03 * d ** 2


def test_sweep_plan_renders_exact_levels():
    plan = SweepPlan.make(lo=0, hi=255, step=10, roi=(200, 200), frames_per_level=3)
    assert plan.levels[-1] == 255 and plan.levels[:3] == (0, 10, 20)
    ps = plan.pattern_set(64, 48)
    for lv in plan.levels:
        assert (render_frame(ps, plan.frame_name(lv)) == lv).all()
    lut = IntensityLUT(kind="linear", lo=40, hi=210)
    ps2 = plan.pattern_set(64, 48, lut.to_dict())
    assert render_frame(ps2, "lvl000")[0, 0] == 40 and render_frame(ps2, "lvl255")[0, 0] == 210
    sy, sx = plan.roi_slices((480, 640))
    assert (sy.stop - sy.start, sx.stop - sx.start) == (200, 200) and sx.start == 220
    for bad in (dict(step=0), dict(lo=10, hi=11)):
        with pytest.raises(ValueError):
            SweepPlan.make(**bad)
    with pytest.raises(ValueError, match="increasing"):
        SweepPlan(levels=(5, 3, 9))


def test_linear_segment_dark_zone_and_undersampling():
    rng = np.random.default_rng(0)
    cal = analyse_response(_sweep(_capture(s_curve, rng, noise=0.5), SweepPlan.make(step=2)))
    lo, hi = cal.linear
    assert 26 <= lo <= 36 and 188 <= hi <= 206, cal.linear
    assert cal.slope == pytest.approx(1.2, abs=0.02)
    assert cal.dark_level is not None and 24 <= cal.dark_level <= 34
    assert cal.plateau_level is not None and 210 <= cal.plateau_level <= 222
    assert cal.camera_saturation_level is None
    text = " ".join(cal.warnings)
    assert "dark zone" in text and "under-sampled" in text and "projector saturation" in text


def test_camera_saturation_is_detected():
    rng = np.random.default_rng(1)
    bright = lambda x: 2.0 * np.asarray(x, float) + 3          # noqa: E731  clips at 255
    cal = analyse_response(_sweep(_capture(bright, rng), SweepPlan.make(step=3)))
    assert cal.camera_saturation_level is not None and 120 <= cal.camera_saturation_level <= 130
    assert cal.usable[1] < cal.camera_saturation_level
    assert any("camera saturates" in w for w in cal.warnings)


def test_gamma_fit_and_luts_linearise_within_thesis_tolerance():
    rng = np.random.default_rng(2)
    gamma = lambda x: 8 + 235 * (np.asarray(x, float) / 255) ** 2.2   # noqa: E731
    cap = _capture(gamma, rng, noise=0.8)
    plan = SweepPlan.make(step=1)
    raw = _sweep(cap, plan)
    cal = analyse_response(raw)
    assert cal.gamma == pytest.approx(2.2, abs=0.05) and cal.gamma_rms < 1.0
    before = linearity_residual(raw, *cal.usable)
    assert before.max_abs > 20                          # far from linear without a LUT
    for kind in ("table", "gamma"):
        after = linearity_residual(_sweep(cap, plan, cal.lut(kind)))
        assert after.ok and after.max_abs <= 2.5, (kind, after.max_abs)
        assert after.within == (0.0, 255.0)
    lin = cal.lut("linear")
    assert (lin.lo, lin.hi) == cal.linear and lin.kind == "linear"
    with pytest.raises(ValueError, match="unknown LUT kind"):
        cal.lut("spline")
    d = cal.to_dict()
    assert d["gamma"]["gamma"] == pytest.approx(cal.gamma, abs=1e-3) and len(d["curve"]["levels"]) == 256


def test_response_must_rise_and_inputs_are_checked():
    rng = np.random.default_rng(3)
    flat = _capture(lambda x: np.full(np.shape(x), 80.0), rng)
    with pytest.raises(ValueError, match="does not rise"):
        analyse_response(_sweep(flat, SweepPlan.make(step=32)))
    with pytest.raises(ValueError, match="at least 3"):
        measure_response({0: np.zeros((4, 4)), 1: np.zeros((4, 4))})
    with pytest.raises(ValueError, match="others are"):
        measure_response({0: np.zeros((4, 4)), 1: np.zeros((4, 4)), 2: np.zeros((5, 4))})
    # ROI larger than the image: the whole image is used
    c = measure_response({k: np.full((10, 12), k, np.uint8) for k in (0, 50, 100)}, roi=(200, 200))
    assert np.allclose(c.mean, [0, 50, 100]) and np.isnan(c.temporal_std).all()


def test_drift_separates_random_noise_from_accumulating_drift():
    rng = np.random.default_rng(4)
    times = np.arange(0, 130, 10.0)                        # every ten minutes (thesis)
    plan = SweepPlan(levels=(40, 125, 210), roi=(30, 30))

    def curves(drift_per_min):
        out = []
        for t in times:
            lvl = {40: 40 + rng.normal(0, 0.5), 125: 125.0,
                   210: 210 + rng.normal(0, 1.0) + drift_per_min * t}
            cap = lambda x, lvl=lvl: np.full((40, 50), lvl[int(x)])  # noqa: E731
            out.append(measure_response({lv: [cap(lv)] for lv in plan.levels}, roi=plan.roi))
        return out

    calm = drift_analysis(times, curves(0.0))
    assert not calm.accumulating.any()
    assert calm.peak[0] < 2 and calm.peak[1] < 4 and calm.random_std[1] > calm.random_std[0]
    hot = drift_analysis(times, curves(0.05))              # 6 grey levels over two hours
    assert list(hot.accumulating) == [False, True]
    assert hot.slope_per_min[1] == pytest.approx(0.05, abs=0.02)
    assert "accumulating drift" in hot.verdicts()[1] and "random noise only" in hot.verdicts()[0]
    assert hot.levels == (40.0, 210.0)
    with pytest.raises(ValueError, match="at least 3 sweeps"):
        drift_analysis(times[:2], curves(0.0)[:2])
    with pytest.raises(ValueError, match="increase"):
        drift_analysis(times[::-1], curves(0.0))
