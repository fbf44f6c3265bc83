"""Decoder behaviour on a synthetic warp (no twin): accuracy per preset, masks, bad input."""
import math

import numpy as np
import pytest

from slgui.core.decode import DecodeOptions, decode
from slgui.core.patterns import make_preset
from slgui.core.phase import phase_noise_bound, wrapped_phase

from .synthetic import capture, warp_maps

U, V = warp_maps()


@pytest.mark.parametrize("preset,tol", [("thesis", 1.5), ("multifreq", 0.15), ("crt", 0.3),
                                        ("graycode-ps", 0.15), ("thesis-xy", 1.5),
                                        ("multifreq-xy", 0.15)])
def test_each_preset_decodes_the_true_projector_coordinate(preset, tol):
    ps = make_preset(preset, 1024, 768)
    c = decode(ps, capture(ps, U, V))
    assert c.coverage > 0.99
    assert np.nanmax(np.abs(c.u - U)) < tol
    if c.v is not None:
        assert np.nanmax(np.abs(c.v - V)) < tol
    assert c.quality[c.valid].min() > 10


def test_pixel_gray_code_decodes_integer_columns():
    ps = make_preset("graycode", 1024, 768)
    Ui, Vi = np.floor(U) + 0.5, np.floor(V) + 0.5        # sample pixel centres: crisp bits
    c = decode(ps, capture(ps, Ui - 0.5, Vi - 0.5, sigma=0.5))
    assert c.coverage > 0.95
    assert np.nanmax(np.abs(c.u - np.floor(U))) <= 0.5


def test_phase_noise_matches_the_n_step_bound():
    rng = np.random.default_rng(3)
    for n, sigma, B in ((3, 2.0, 60.0), (4, 2.0, 60.0), (8, 3.0, 40.0)):
        phi = rng.uniform(0, 2 * math.pi, (200, 200))
        shifts = [2 * math.pi * (k - (n - 1) / 2) / n for k in range(n)]
        frames = [100 + B * np.cos(phi + d) + rng.normal(0, sigma, phi.shape) for d in shifts]
        wp = wrapped_phase([f.astype(np.float32) for f in frames], shifts)
        err = np.angle(np.exp(1j * (wp.phase - phi)))
        bound = phase_noise_bound(sigma, B, n)
        assert err.std() == pytest.approx(bound, rel=0.05)
        assert np.median(wp.modulation) == pytest.approx(B, rel=0.02)


def test_masks_saturation_shadow_and_low_modulation():
    ps = make_preset("multifreq", 1024, 768)
    fr = capture(ps, U, V)
    fr = {k: v.copy() for k, v in fr.items()}
    fr["u2_s1"][10:20, 10:20] = 255               # saturated in one frame
    for k in fr:                                   # a dark, unlit region: shadow
        fr[k][60:70, 60:70] = fr["black"][60:70, 60:70]
    c = decode(ps, fr)
    assert c.masks["saturated"][10:20, 10:20].all() and not c.valid[10:20, 10:20].any()
    assert c.masks["shadow"][60:70, 60:70].all() and not c.valid[60:70, 60:70].any()
    low = {k: (v if k in ("white", "black") else v // 32 + 100).astype(np.uint8) for k, v in fr.items()}
    c2 = decode(ps, low)
    assert c2.masks["low_modulation"].mean() > 0.5


def test_wrong_orders_are_masked_not_emitted():
    ps = make_preset("multifreq", 1024, 768)
    fr = capture(ps, U, V, sigma=0.5)
    fr = {k: v.copy() for k, v in fr.items()}
    # corrupt the middle level (period 128 px) in a patch by ~52 projector px (9 camera px):
    # more than refine_tol of that period from the coarse estimate, so it must be caught
    # there, or the finest level would pick a wrong but self-consistent order
    for k in ("u1_s0", "u1_s1", "u1_s2", "u1_s3"):
        fr[k][40:44, 40:44] = np.roll(fr[k], 9, axis=1)[40:44, 40:44]
    c = decode(ps, fr)
    good = c.valid & (np.abs(c.u - U) < 0.5)
    assert (c.valid == good).all()          # every emitted pixel is right
    assert c.masks["unwrap_failed"].sum() > 0


def test_bad_input_is_reported():
    ps = make_preset("thesis", 1024, 768)
    fr = capture(ps, U, V)
    with pytest.raises(ValueError, match="missing frame"):
        decode(ps, {k: v for k, v in fr.items() if k != "u1_s2"})
    with pytest.raises(ValueError, match="6 frames but 5"):
        decode(ps, list(fr.values())[:5])
    odd = dict(fr)
    odd["u0_s0"] = fr["u0_s0"][:-1]
    with pytest.raises(ValueError, match="others are"):
        decode(ps, odd)
    col = dict(fr)
    col["u0_s0"] = np.dstack([fr["u0_s0"]] * 3)
    with pytest.raises(ValueError, match="2-D grey"):
        decode(ps, col)


def test_sixteen_bit_frames_with_sensor_bits():
    ps = make_preset("multifreq", 1024, 768)
    fr = capture(ps, U, V, dtype=np.uint16, full=4095, offset=80, sigma=4)
    c = decode(ps, fr, DecodeOptions(sensor_bits=12))
    assert c.sensor_max == 4095 and c.coverage > 0.99
    assert np.nanmax(np.abs(c.u - U)) < 0.15


def test_angled_channel_decodes_the_rotated_coordinate():
    ang = 81.0
    ps = make_preset("multifreq", 1024, 768, angle_deg=ang)
    c = decode(ps, capture(ps, U, V))
    a = math.radians(ang)
    s = U * math.cos(a) + V * math.sin(a)
    assert c.angles["u"] == ang
    assert c.coverage > 0.99 and np.nanmax(np.abs(c.u - s)) < 0.2


def test_correspondence_records_each_channels_finest_set():
    ps = make_preset("multifreq-xy", 1024, 768, steps=5)
    c = decode(ps, capture(ps, U, V))
    assert c.periods == {"u": 1024 / 64, "v": 768 / 64}
    assert c.channel_steps == {"u": 5, "v": 5}
