"""Segment registration (relief matching + point-to-plane ICP) and the reference-table
plumbing (projector points through local homographies, plane-to-plane index alignment)."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.calibration.dotgrid import detect_dot_grid
from slgui.core.micro import build_reference_table, projector_points
from slgui.core.micro.register import (apply_transform, icp_point_to_plane, match_offset,
                                       phase_correlation_offset, register_segments, relief_image)

from .synth import perspective_homography, render_dot_grid, rot, texture

FP = 0.002      # mm per pixel


def _relief(x, y):
    """A coin-like relief: bumps and a ring of beads, tens of um high (mm)."""
    rng = np.random.default_rng(11)
    h = np.zeros_like(x)
    for cx, cy, s, a in zip(rng.uniform(-0.6, 0.6, 12), rng.uniform(-0.6, 0.6, 12),
                            rng.uniform(0.03, 0.08, 12), rng.uniform(0.005, 0.02, 12)):
        h += a * np.exp(-0.5 * ((x - cx) ** 2 + (y - cy) ** 2) / s ** 2)
    th = np.arctan2(y, x)
    r = np.hypot(x, y)
    h += 0.01 * np.exp(-0.5 * ((r - 0.5) / 0.03) ** 2) * 0.5 * (1 + np.cos(30 * th))
    return h


def _segment(offset, shape=(150, 150), noise=0.0002, seed=0):
    """Organised scan of the relief after the part moved by ``offset`` (camera x, y)."""
    h, w = shape
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    x = (u - w / 2) * FP
    y = (v - h / 2) * FP
    z = 20.0 + _relief(x - offset[0], y - offset[1])
    rng = np.random.default_rng(seed)
    P = np.stack([x, y, z + rng.normal(0, noise, z.shape)], axis=-1)
    V = np.ones(shape, bool)
    V[:3] = False
    return P, V


def test_phase_correlation_sign_and_scale():
    big = texture((160, 160), seed=3)
    a = big[20:116, 20:116]
    b = big[16:112, 26:122]                               # content moved down 4, left 6
    off, resp = phase_correlation_offset(a, b, 0.5)
    np.testing.assert_allclose(off, [-3.0, 2.0], atol=0.1)
    assert resp > 0.5


def test_segments_register_to_sub_micron_from_rough_nominal_offsets():
    positions = [(0.0, -0.16), (0.0, 0.0), (0.0, 0.16)]        # 150 px fields, ~50 % overlap
    clouds = [_segment(p, seed=k) for k, p in enumerate(positions)]
    told = [np.array(p) + d for p, d in zip(positions, [(0, 0), (0.02, -0.015), (-0.01, 0.02)])]
    regs = register_segments(clouds, FP, nominal=told, search=0.04)
    for k, (reg, p) in enumerate(zip(regs, positions)):
        c = clouds[k][0][clouds[k][1]].mean(axis=0)
        moved = apply_transform(reg.transform, c[None])[0] - c
        true = -(np.array(p) - np.array(positions[0]))
        assert np.linalg.norm(moved[:2] - true) < 1e-3, (k, moved, true)   # < 1 um (0.5 px)
        if k:
            assert reg.rms < 0.001 and reg.pairs > 1000
    with pytest.raises(ValueError, match="init"):
        register_segments(clouds, FP, init="magic")


def test_relief_matching_and_icp_errors():
    P0, V0 = _segment((0.0, 0.0))
    P1, V1 = _segment((0.0, 0.1))
    a, b = relief_image(P0, V0), relief_image(P1, V1)
    shift, score = match_offset(a, b, (0.0, 0.1 / FP + 7), 12)
    np.testing.assert_allclose(shift, [0.0, 0.1 / FP], atol=0.3)
    assert score > 0.9
    with pytest.raises(ValueError, match="overlap too little"):
        match_offset(a, b, (0.0, 148.0), 5)
    with pytest.raises(ValueError, match="at least 50"):
        icp_point_to_plane(P0[V0][:10], P0[V0], np.zeros((V0.sum(), 3)) + (0, 0, -1))
    with pytest.raises(ValueError, match="at least 2 segments"):
        register_segments([(P0, V0)], FP)


def test_projector_points_through_the_local_homography():
    H = perspective_homography(2400.0, rot(0, 0, 3), np.array([-0.3, -0.2, 10.0]), (160, 120))
    img = render_dot_grid(H, (240, 320), 0.125, 0.0625, blur=0.8)
    det = detect_dot_grid(img)
    # a plane seen by camera and projector: camera px -> projector px is a homography
    G = np.array([[1.7, 0.08, 40.0], [-0.05, 1.65, 22.0], [2e-5, -1e-5, 1.0]])
    v, u = np.mgrid[0:240, 0:320].astype(np.float64)
    q = np.stack([u, v, np.ones_like(u)], -1) @ G.T
    um, vm = q[..., 0] / q[..., 2], q[..., 1] / q[..., 2]
    dark = img < 0.5                                         # decoding fails on the dots
    um[dark] = np.nan
    vm[dark] = np.nan
    pp = projector_points(det, um, vm)
    p = np.c_[det.image_points, np.ones(det.n)] @ G.T
    np.testing.assert_allclose(pp, p[:, :2] / p[:, 2:3], atol=1e-6)
    # no decoded ring: no projector point
    none = projector_points(det, np.full_like(um, np.nan), vm)
    assert np.isnan(none).all()
    with pytest.raises(ValueError, match="one shape"):
        projector_points(det, um, vm[:-1])


def test_reference_table_aligns_indices_from_plane_to_plane():
    dets = []
    for k in range(3):   # the grid drifts a few um per plane (stage axis not along the optics)
        H = perspective_homography(2400.0, rot(0, 0, 3), np.array([-0.3 + 0.003 * k, -0.2, 10.0 + 0.01 * k]),
                                   (160, 120))
        d = detect_dot_grid(render_dot_grid(H, (240, 320), 0.125, 0.0625))
        dets.append(d.shifted(3 * k, -2 * k))               # arbitrary per-image origins
    tab = build_reference_table(dets, [0.0, 0.01, 0.02])
    assert tab.n_planes == 3 and tab.n == sum(d.n for d in dets)
    # a dot keeps its index: the same index is found at nearly the same pixel on every plane
    for key in map(tuple, tab.index[tab.plane == 0].tolist()):
        rows = [(tab.plane == k) & (tab.index == key).all(axis=1) for k in range(3)]
        pts = np.array([tab.cam_uv[r][0] for r in rows if r.any()])
        assert len(pts) >= 2 and np.ptp(pts, axis=0).max() < 3.0
    small = build_reference_table(dets, [0.0, 0.01, 0.02], max_dots=6)
    assert small.n == 18 and len({tuple(k) for k in small.index.tolist()}) == 6
    with pytest.raises(ValueError, match="at least 2 stage"):
        build_reference_table(dets[:1], [0.0])
    with pytest.raises(ValueError, match="detections for"):
        build_reference_table(dets, [0.0, 0.01])
