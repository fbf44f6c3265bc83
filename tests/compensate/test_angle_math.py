"""Eq. 19: optimal/pessimal fringe angle from correspondence shifts."""
import math

import numpy as np
import pytest

from slgui.core.compensate.angle import angle_sensitivity, optimal_fringe_angle, wrap_angle


@pytest.mark.parametrize("true_deg", [0.0, -9.0, 9.0, 35.0, 89.0])
def test_recovers_epipolar_direction(true_deg):
    rng = np.random.default_rng(0)
    h, w = 60, 80
    shift = np.zeros((h, w))
    shift[15:45, 20:60] = 6.0 + rng.normal(0, 0.05, (30, 40))     # the raised block
    a = math.radians(true_deg)
    du = shift * math.cos(a) + rng.normal(0, 0.05, (h, w))
    dv = shift * math.sin(a) + rng.normal(0, 0.05, (h, w))
    r = optimal_fringe_angle(du, dv)
    assert abs(wrap_angle(r.pattern_angle_deg - true_deg)) < 0.3
    assert abs(wrap_angle(r.pessimal_pattern_angle_deg - true_deg - 90)) < 0.3
    assert r.n_pixels == pytest.approx(30 * 40, abs=20)
    assert angle_sensitivity(r.pattern_angle_deg, r.du, r.dv) == pytest.approx(1, abs=1e-4)
    assert angle_sensitivity(r.pessimal_pattern_angle_deg, r.du, r.dv) < 1e-3


def test_thesis_convention():
    # thesis: optimal 81 deg from the horizontal (vertical fringes = 90 deg)
    a = math.radians(9.0)
    du = np.full((10, 10), 5 * math.cos(a))
    dv = np.full((10, 10), 5 * math.sin(a))
    r = optimal_fringe_angle(du, dv)
    assert r.thesis_angle_deg == pytest.approx(81.0, abs=1e-6)
    assert r.thesis_pessimal_deg == pytest.approx(-9.0, abs=1e-6)
    # vertical fringes keep cos(9 deg) of the optimal sensitivity
    assert r.vertical_sensitivity == pytest.approx(math.cos(a), abs=1e-9)
    # sign of the shifts does not matter (block higher or lower than the plane)
    assert optimal_fringe_angle(-du, -dv).pattern_angle_deg == pytest.approx(9.0)


def test_no_block_raises():
    z = np.zeros((20, 20))
    with pytest.raises(ValueError, match="raised block must be visible"):
        optimal_fringe_angle(z, z)
    with pytest.raises(ValueError, match="differ in shape"):
        optimal_fringe_angle(z, z[:3])
