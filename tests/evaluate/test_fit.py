"""Plane and sphere fits with the VDI/VDE 2634-2 outlier allowance and robust losses."""
import numpy as np
import pytest

from slgui.core.evaluate.fit import fit_plane, fit_sphere


def _cap(center, r, n, rng, half_angle=60.0):
    """Points on the camera-facing cap of a sphere (as a scanner sees it)."""
    th = np.radians(rng.uniform(0, half_angle, n))
    ph = rng.uniform(0, 2 * np.pi, n)
    d = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), -np.cos(th)], axis=1)
    return np.asarray(center) + r * d, d


def test_plane_fit_recovers_tilted_plane_and_flatness():
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-50, 50, (2, 5000))
    z = 350 + 0.1 * x - 0.05 * y
    noise = rng.normal(0, 0.01, x.size)
    n_true = np.array([0.1, -0.05, -1.0])
    n_true /= np.linalg.norm(n_true)
    P = np.stack([x, y, z], 1) + noise[:, None] * n_true
    f = fit_plane(P)
    assert abs(abs(f.normal @ n_true) - 1) < 1e-6 and f.normal[2] < 0
    assert f.rms == pytest.approx(0.01, rel=0.05)
    assert f.flatness == pytest.approx(np.ptp(noise), rel=0.05)
    assert f.z_at(0.0, 0.0) == pytest.approx(350.0, abs=1e-3)


def test_plane_outlier_allowance_drops_spikes():
    rng = np.random.default_rng(1)
    P = np.c_[rng.uniform(-10, 10, (2000, 2)), rng.normal(0, 0.002, 2000)]
    P[:5, 2] += 1.0                                        # 0.25 % spikes
    assert fit_plane(P).flatness > 0.9
    f = fit_plane(P, exclude_fraction=0.003)
    assert f.n_excluded == 6 and f.flatness < 0.03


def test_sphere_free_and_fixed_radius_on_cap():
    rng = np.random.default_rng(2)
    c, r = np.array([5.0, -3.0, 360.0]), 12.5
    P, d = _cap(c, r, 4000, rng)
    P = P + rng.normal(0, 0.005, len(P))[:, None] * d
    f = fit_sphere(P)
    np.testing.assert_allclose(f.center, c, atol=0.003)
    assert f.radius == pytest.approx(r, abs=0.003)
    assert f.rms == pytest.approx(0.005, rel=0.1)
    g = fit_sphere(P, radius=r)
    assert g.radius_fixed and g.radius == r
    np.testing.assert_allclose(g.center, c, atol=0.003)


def test_sphere_robust_loss_and_allowance_with_outliers():
    rng = np.random.default_rng(3)
    c, r = np.array([0.0, 0.0, 300.0]), 10.0
    P, d = _cap(c, r, 3000, rng)
    P = P + rng.normal(0, 0.003, len(P))[:, None] * d
    P[:60] += d[:60] * rng.uniform(0.5, 2.0, 60)[:, None]   # 2 % gross outliers
    plain = fit_sphere(P)
    robust = fit_sphere(P, loss="soft_l1")
    assert abs(plain.radius - r) > 5 * abs(robust.radius - r)
    assert robust.radius == pytest.approx(r, abs=0.005)
    # the 0.3 % allowance alone cannot remove 2 % outliers, but keeps the count honest
    allowed = fit_sphere(P, loss="soft_l1", exclude_fraction=0.003)
    assert allowed.n_excluded == 9 and allowed.n_points == 3000 - 9


@pytest.mark.parametrize("call,msg", [
    (lambda: fit_plane(np.zeros((2, 3))), "at least 3"),
    (lambda: fit_plane(np.c_[np.arange(5.0), np.arange(5.0), np.arange(5.0)]), "collinear"),
    (lambda: fit_sphere(np.zeros((10, 2))), r"shape \(\.\.\., 3\)"),
    (lambda: fit_sphere(np.random.default_rng(0).normal(size=(20, 3)), loss="l7"), "loss"),
    (lambda: fit_plane(np.random.default_rng(0).normal(size=(20, 3)), exclude_fraction=0.7),
     "exclude_fraction"),
])
def test_bad_input(call, msg):
    with pytest.raises(ValueError, match=msg):
        call()
