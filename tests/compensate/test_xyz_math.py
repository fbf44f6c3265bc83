"""XYZ compensation math (eqs. 23-26) on a synthetic smooth error field."""
import json

import numpy as np
import pytest

from slgui.core.compensate.xyz import (XYZCompensation, axis_improvement,
                                       build_xyz_compensation, error_vectors, rigid_transform)


def _rot(ax, ay, az):
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


R_TRUE = _rot(0.02, -0.03, 0.5)
T_TRUE = np.array([-40.0, -30.0, 310.0])


def field(p):
    """A smooth, non-rigid sensor error field (mm)."""
    x, y, z = (p - [0, 0, 360]).T / 50.0
    return np.stack([0.08 * x * z + 0.03 * np.sin(2 * y),
                     0.05 * x * y - 0.02 * z ** 2,
                     0.06 * (x ** 2 + y ** 2) - 0.04 * z], axis=1)


def grid_world(zs, nx=12, ny=10, pitch=8.0):
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return np.concatenate([np.stack([i.ravel() * pitch, j.ravel() * pitch,
                                     np.full(i.size, z)], 1) for z in zs])


def measure(world, rng, noise=0.002):
    true = world @ R_TRUE.T + T_TRUE
    return true, true + field(true) + rng.normal(0, noise, true.shape)


def test_rigid_transform_eq23_recovers_pose():
    rng = np.random.default_rng(0)
    W = grid_world(np.arange(0, 101, 10.0))
    S = W @ R_TRUE.T + T_TRUE + rng.normal(0, 0.001, W.shape)
    R, T, rms = rigid_transform(W, S)
    np.testing.assert_allclose(R, R_TRUE, atol=1e-5)
    np.testing.assert_allclose(T, T_TRUE, atol=1e-3)
    assert rms < 0.003
    np.testing.assert_allclose(error_vectors(W, S, R, T), S - (W @ R.T + T))


@pytest.mark.parametrize("method", ["idw", "tps"])
def test_held_out_positions_improve_every_axis(method):
    rng = np.random.default_rng(1)
    W = grid_world(np.arange(0, 101, 10.0))          # thesis: 10 mm steps over 100 mm
    _, M = measure(W, rng)
    comp = build_xyz_compensation(W, M, method=method, transform=(R_TRUE, T_TRUE))
    Wv = grid_world(np.arange(40, 51, 2.0)) + [4.0, 4.0, 0.0]   # held out: 2 mm over 10 mm
    Tv, Mv = measure(Wv, rng)
    Cv = comp.apply(Mv, outside="nan")
    ok = np.isfinite(Cv).all(1)
    assert ok.mean() > 0.8
    r = axis_improvement(Tv[ok], Mv[ok], Cv[ok])
    assert np.all(r["improvement_pct"] > (60 if method == "idw" else 85)), r


def test_tps_is_continuous_where_idw_jumps():
    rng = np.random.default_rng(2)
    W = grid_world(np.arange(0, 101, 10.0))
    _, M = measure(W, rng, noise=0.0)
    idw = build_xyz_compensation(W, M, "idw", transform=(R_TRUE, T_TRUE))
    tps = build_xyz_compensation(W, M, "tps", transform=(R_TRUE, T_TRUE))
    # a fine line through the volume: a continuous correction has tiny steps
    t = np.linspace(0, 1, 4001)[:, None]
    a = M.min(0) + 0.1 * np.ptp(M, 0)
    b = M.max(0) - 0.1 * np.ptp(M, 0)
    line = a + t * (b - a)
    step_idw = np.abs(np.diff(idw.correction(line), axis=0)).max()
    step_tps = np.abs(np.diff(tps.correction(line), axis=0)).max()
    assert step_tps < 2e-4
    assert step_idw > 10 * step_tps


def test_roundtrip_json_and_rigid_transform_fitted():
    rng = np.random.default_rng(3)
    W = grid_world(np.arange(0, 31, 10.0), nx=5, ny=4)
    _, M = measure(W, rng)
    comp = build_xyz_compensation(W, M, "idw")         # eq. 23 fitted
    back = XYZCompensation.from_dict(json.loads(json.dumps(comp.to_dict())))
    P = M[:7] + 0.3
    np.testing.assert_allclose(back.correction(P), comp.correction(P), atol=1e-6)
    assert back.transform_rms == pytest.approx(comp.transform_rms)


def test_errors_on_bad_reference_and_uncovered_measurement():
    rng = np.random.default_rng(4)
    W = grid_world([0.0], nx=3, ny=2)
    _, M = measure(W, rng)
    with pytest.raises(ValueError, match="too few reference points"):
        build_xyz_compensation(W, M, "idw")
    W1 = grid_world([0.0])
    _, M1 = measure(W1, rng)
    with pytest.raises(ValueError, match="do not span a volume"):
        build_xyz_compensation(W1, M1, "tps")
    W2 = grid_world([0.0, 10.0])
    _, M2 = measure(W2, rng)
    comp = build_xyz_compensation(W2, M2, "idw")
    far = M2.max(0) + [0, 0, 50.0]
    with pytest.raises(ValueError, match="reference volume does not cover"):
        comp.apply(np.vstack([M2[:3], far]))
    kept = comp.apply(np.vstack([M2[:3], far]), outside="keep")
    np.testing.assert_array_equal(kept[-1], far)
    with pytest.raises(ValueError, match="format"):
        XYZCompensation.from_dict({"format": "other"})
