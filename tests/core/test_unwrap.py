"""Unwrapping paths on exhaustive ranges (CRT, Gray code) and their failure detection."""
import math

import numpy as np
import pytest

from slgui.core.patterns.graycode import gray_bit
from slgui.core.phase import TWO_PI
from slgui.core.unwrap import (absolute_single, crt_coefficients, crt_unwrap, decode_gray,
                               order_outliers, refine, two_frequency)


def test_crt_coefficients_satisfy_eqs_20_21():
    for l1, l2 in ((23, 27), (3, 5), (7, 11)):
        e1, e2 = crt_coefficients(l1, l2)
        assert e1 % l1 == 1 and e1 % l2 == 0
        assert e2 % l2 == 1 and e2 % l1 == 0
    with pytest.raises(ValueError):
        crt_coefficients(9, 27)


@pytest.mark.parametrize("l1,l2,unit", [(23, 27, 1.0), (3, 5, 68.0), (23, 27, 1024 / 621)])
def test_crt_exhaustive_range_with_fractions(l1, l2, unit):
    L = l1 * l2
    x = np.arange(0, L, 0.05)                      # every integer and 20 fractions each
    ph1 = np.mod(x / l1, 1.0) * TWO_PI
    ph2 = np.mod(x / l2, 1.0) * TWO_PI
    s, failed = crt_unwrap(ph1.astype(np.float32), ph2.astype(np.float32), l1, l2, unit)
    assert not failed.any()
    err = np.abs(s - x * unit)
    err = np.minimum(err, np.abs(err - L * unit))  # x ~ L-eps may wrap to -eps
    assert err.max() < 1e-3 * unit


def test_crt_fractional_correction_has_no_rounding_jump_under_noise():
    rng = np.random.default_rng(1)
    l1, l2 = 23, 27
    x = rng.uniform(0, l1 * l2, 200000)
    noise = 0.07   # units: well inside the +-0.5 the method tolerates
    r1 = np.mod(x + rng.normal(0, noise, x.size), l1)
    r2 = np.mod(x + rng.normal(0, noise, x.size), l2)
    s, failed = crt_unwrap((r1 / l1 * TWO_PI).astype(np.float32), (r2 / l2 * TWO_PI).astype(np.float32), l1, l2)
    err = np.abs(s - x)
    err = np.minimum(err, np.abs(err - l1 * l2))
    ok = ~failed
    assert ok.mean() > 0.999
    assert err[ok].max() < 1.0                      # no jump by an integer unit or a whole range


def test_crt_flags_inconsistent_fractions():
    ph1 = np.array([0.0], np.float32)
    ph2 = np.array([math.pi / 27 * 27], np.float32)   # half a unit off
    _, failed = crt_unwrap(ph1, ph2, 23, 27)
    assert failed.all()


def test_gray_decode_exhaustive_with_inverse_frames():
    nbits = 11
    codes = np.arange(1 << nbits)
    frames = []
    for b in range(nbits - 1, -1, -1):
        bit = gray_bit(codes, b)
        frames += [np.where(bit, 200, 20).astype(np.uint8)[None], np.where(bit, 20, 200).astype(np.uint8)[None]]
    code, failed, contrast = decode_gray(frames, nbits)
    assert (code[0] == codes).all() and not failed.any() and (contrast == 180).all()


def test_gray_decode_flags_unreliable_bits_and_needs_threshold_without_inverse():
    a = np.full((1, 4), 100, np.uint8)
    b = np.array([[100, 102, 150, 40]], np.uint8)
    _, failed, _ = decode_gray([a, b], 1, min_contrast=5, max_unreliable=0)
    assert failed.tolist() == [[True, True, False, False]]
    # a boundary pixel has one ambiguous bit (tolerated: +-1 cell); two mean noise
    hi, lo = np.full((1, 3), 200, np.uint8), np.full((1, 3), 20, np.uint8)
    mid = np.array([[101, 101, 200]], np.uint8)
    code, failed, contrast = decode_gray([hi, lo, mid, np.full((1, 3), 100, np.uint8)], 2)
    assert not failed.any() and contrast.tolist() == [[180, 180, 100]]
    _, failed, _ = decode_gray([mid, np.full((1, 3), 100, np.uint8)] * 2, 2)
    assert failed.tolist() == [[True, True, False]]
    with pytest.raises(ValueError, match="white and black"):
        decode_gray([a], 1, inverse=False)
    with pytest.raises(ValueError, match="needs 4 frames"):
        decode_gray([a, b], 2)


def test_two_frequency_eq7_round_vs_floor():
    n = 5
    s = np.linspace(0.01, 0.99, 10001)       # position across the projector (away from the unit wrap)
    unit = (s * TWO_PI + np.random.default_rng(0).normal(0, 0.01, s.size)) % TWO_PI
    fine = (s * n * TWO_PI) % TWO_PI
    truth = s * n * TWO_PI
    r = two_frequency(fine.astype(np.float32), unit.astype(np.float32), n, "round")
    f = two_frequency(fine.astype(np.float32), unit.astype(np.float32), n, "floor")
    bad_round = np.abs(r - truth) > 1
    bad_floor = np.abs(f - truth) > 1
    assert bad_round.sum() == 0
    assert bad_floor.sum() > 0          # the literal eq. 7 mislabels pixels near fringe wraps


def test_refine_detects_coarse_errors_beyond_tolerance():
    P = 16.0
    s_true = np.array([100.3, 100.3, 100.3])
    coarse = s_true + np.array([2.0, 7.0, 11.0])  # ok, suspicious, wrong order
    phase = np.full(3, (100.3 % P) / P * TWO_PI, np.float32)
    s, failed = refine(coarse.astype(np.float32), phase, P, tol=0.35)
    assert s[0] == pytest.approx(100.3, abs=1e-4)
    assert failed.tolist() == [False, True, False]    # 11 px off wraps to the wrong order
    assert abs(s[2] - 100.3 - P) < 1e-3               # ... which the spatial check catches


def test_absolute_single_keeps_noise_at_zero_near_zero():
    ph = np.array([TWO_PI - 0.001, 0.001, math.pi], np.float32)
    s = absolute_single(ph, 1024.0, 1024.0)
    assert s[0] == pytest.approx(-0.163, abs=0.01) and s[1] > 0 and s[2] == pytest.approx(512, abs=0.1)


def test_order_outliers_finds_isolated_wrong_orders_but_not_edges():
    s = np.tile(np.arange(20, dtype=np.float32), (20, 1))
    s[:, 10:] += 40           # a true discontinuity (depth edge) along a column
    s[5, 5] += 16             # an isolated order error
    valid = np.ones_like(s, bool)
    out = order_outliers(s, valid, 16.0)
    assert out[5, 5] and out.sum() == 1
