"""One-pixel line trials (thesis figs. 76/83): sub-pixel position per trial, +-px summary."""
import numpy as np
import pytest

from slgui.core.diagnostics import analyze_line_trials, line_profile_positions


def _line_image(pos, h=40, w=64, sigma=1.0, amp=120.0, bg=20.0, noise=1.0, rng=None,
                horizontal=False):
    x = np.arange(w if not horizontal else h)
    prof = bg + amp * np.exp(-0.5 * ((x - pos) / sigma) ** 2)
    img = np.tile(prof, (h if not horizontal else w, 1))
    if rng is not None:
        img = img + rng.normal(0, noise, img.shape)
    return img.T if horizontal else img


def test_subpixel_position_single_image():
    pos = line_profile_positions(_line_image(30.3))
    assert np.nanmedian(pos) == pytest.approx(30.3, abs=0.02)
    pos_h = line_profile_positions(_line_image(17.6, horizontal=True), "horizontal")
    assert np.nanmedian(pos_h) == pytest.approx(17.6, abs=0.02)


def test_trials_recover_injected_vibration():
    rng = np.random.default_rng(3)
    shifts = rng.uniform(-2.0, 2.0, 50)                       # +-2 px, as thesis fig. 76a
    imgs = [_line_image(30 + s, rng=rng) for s in shifts]
    r = analyze_line_trials(imgs)
    np.testing.assert_allclose(r.deviations, shifts - shifts.mean(), atol=0.05)
    assert r.plus_minus == pytest.approx(np.abs(shifts - shifts.mean()).max(), abs=0.05)
    assert r.peak_to_peak == pytest.approx(np.ptp(shifts), abs=0.08)
    # projector pixels: 2 camera px per projector px
    assert analyze_line_trials(imgs, px_scale=0.5).plus_minus == pytest.approx(
        r.plus_minus / 2, rel=1e-9)


def test_bad_trials_raise():
    with pytest.raises(ValueError, match="at least 2"):
        analyze_line_trials([_line_image(3.0)])
    with pytest.raises(ValueError, match="no line"):
        analyze_line_trials([np.zeros((10, 10)), np.zeros((10, 10))])
    with pytest.raises(ValueError, match="orientation"):
        line_profile_positions(np.zeros((5, 5)), "diagonal")


def test_twin_with_injected_vibration():
    """The one-pixel line test on the twin: the spread over trials follows the vibration
    (pattern jitter) injected into the twin, +-2 projector pixels, and vanishes without."""
    from slgui.core.patterns import FrameSpec, PatternSet, render_frame
    from slgui.sim import TwinRig, scenes

    ps = PatternSet(1024, 768, (FrameSpec(name="vline", kind="line", position=511.0),))
    line = render_frame(ps, "vline")
    plane = scenes.plane(point=(0.0, 0.0, 356.0))
    still = TwinRig.macro(camera="320x240", seed=1)
    view = still.view(plane)
    # camera pixels per projector pixel of shift, from two explicit shifts
    a = analyze_line_trials([still.capture(view, line, jitter=(0.0, 0.0), rng=1),
                             still.capture(view, line, jitter=(4.0, 0.0), rng=2)])
    scale = abs(a.positions[1] - a.positions[0]) / 4.0
    assert 0.2 < scale < 0.6
    quiet = analyze_line_trials([still.capture(view, line, rng=10 + k) for k in range(12)],
                                px_scale=1 / scale)
    assert quiet.plus_minus < 0.2                       # projector px
    shaky = still.with_(jitter_px=2.0)
    sview = shaky.view(plane)
    r = analyze_line_trials([shaky.capture(sview, line, rng=30 + k) for k in range(30)],
                            px_scale=1 / scale)
    assert 1.3 < r.plus_minus < 2.3                     # +-2 px injected (uniform)
    assert r.std == pytest.approx(2.0 / np.sqrt(3), rel=0.35)
