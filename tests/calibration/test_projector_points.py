"""Board corners carried into the projector image from decoded maps (inverse camera)."""
import numpy as np
import pytest

from slgui.core.calibration.projector import patch_half_size, projector_points

H_TRUE = np.array([[1.6, 0.05, 30.0], [-0.03, 1.55, 12.0], [2e-5, -1e-5, 1.0]])


def _maps(shape=(240, 320), H=H_TRUE):
    y, x = np.mgrid[0:shape[0], 0:shape[1]].astype(np.float64)
    w = H[2, 0] * x + H[2, 1] * y + H[2, 2]
    u = (H[0, 0] * x + H[0, 1] * y + H[0, 2]) / w
    v = (H[1, 0] * x + H[1, 1] * y + H[1, 2]) / w
    return u, v


def _truth(c, H=H_TRUE):
    q = np.c_[c, np.ones(len(c))] @ H.T
    return q[:, :2] / q[:, 2:]


@pytest.fixture
def corners():
    rng = np.random.default_rng(3)
    return rng.uniform([40, 40], [280, 200], (30, 2))


def test_direct_sampling_is_exact_on_smooth_maps(corners):
    u, v = _maps()
    pp = projector_points(u, v, corners, method="direct")
    assert pp.ok.all() and pp.method == "direct"
    assert np.abs(pp.points - _truth(corners)).max() < 2e-3     # bilinear of a smooth map


def test_local_homography_exact_noisy_quantised_and_robust(corners):
    u, v = _maps()
    exact = projector_points(u, v, corners, half_size=7)
    assert np.abs(exact.points - _truth(corners)).max() < 1e-4
    assert (exact.n_used == 15 * 15).all()
    rng = np.random.default_rng(0)
    noisy = projector_points(u + rng.normal(0, 0.3, u.shape), v + rng.normal(0, 0.3, u.shape),
                             corners, half_size=7)
    assert np.sqrt(np.mean((noisy.points - _truth(corners)) ** 2)) < 0.05
    # pixel-level Gray code: integer projector coordinates (decoder's cell centres)
    q = projector_points(np.floor(u + 0.5), np.floor(v + 0.5), corners, half_size=7)
    assert np.sqrt(np.mean((q.points - _truth(corners)) ** 2)) < 0.06
    direct_q = projector_points(np.floor(u + 0.5), np.floor(v + 0.5), corners, method="direct")
    assert (np.sqrt(np.mean((direct_q.points - _truth(corners)) ** 2))
            > 2 * np.sqrt(np.mean((q.points - _truth(corners)) ** 2)))
    # 10 % of pixels decoded to wrong codes: rejected by the robust refit
    uu, vv = u.copy(), v.copy()
    bad = rng.random(u.shape) < 0.10
    uu[bad] += rng.uniform(-200, 200, bad.sum())
    vv[bad] += rng.uniform(-200, 200, bad.sum())
    rob = projector_points(uu, vv, corners, half_size=7)
    assert rob.ok.all()
    assert np.abs(rob.points - _truth(corners)).max() < 0.05
    assert (rob.n_used < 15 * 15).all()


def test_invalid_pixels_and_projector_bounds(corners):
    u, v = _maps()
    u[:, :160] = np.nan                                    # left half undecoded
    pp = projector_points(u, v, corners, half_size=5)
    left = corners[:, 0] < 160 - 6
    right = corners[:, 0] > 160 + 6
    assert not pp.ok[left].any() and pp.ok[right].all()
    assert np.isnan(pp.points[~pp.ok]).all()
    # a partly decoded patch (>= min_fraction) still gives a point
    near = np.array([[159.0, 120.0]])         # 5 of 11 patch columns decoded
    assert projector_points(u, v, near, half_size=5, min_fraction=0.4).ok.all()
    assert not projector_points(u, v, near, half_size=5, min_fraction=0.6).ok.any()
    u2, v2 = _maps()
    inb = projector_points(u2, v2, corners, projector_size=(400, 300))
    t = _truth(corners)
    assert np.array_equal(inb.ok, (t[:, 0] < 399.5) & (t[:, 1] < 299.5))


def test_bad_arguments():
    u, v = _maps()
    with pytest.raises(ValueError, match="unknown projector-corner method"):
        projector_points(u, v, [[10, 10]], method="nearest")
    with pytest.raises(ValueError, match="one shape"):
        projector_points(u, v[:-1], [[10, 10]])
    assert patch_half_size(8) == 4 and patch_half_size(400) == 15 and patch_half_size(40) == 10
