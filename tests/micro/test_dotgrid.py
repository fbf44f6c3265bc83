"""Dot-grid detection (thesis 5.4.2/6.2): Fitzgibbon ellipse centres, lattice indexing with
gaps and partial views, perspective (eccentricity) bias, on drawn images with exact truth."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.calibration.dotgrid import (DotNotFoundError, align_indices, detect_dot_grid,
                                            detect_dots, eccentricity_bias, find_dot_grid,
                                            index_grid)

from .synth import perspective_homography, render_dot_grid, rot, true_centres

SHAPE = (240, 320)
P, D = 0.125, 0.0625


def _frontal(R=None, f=2400.0, t=(-0.3, -0.2, 10.0)):
    return perspective_homography(f, rot(0, 0, 3) if R is None else R, np.array(t), (160, 120))


def _match(det, H):
    """Detection indices are relative: find the lattice shift that fits the truth."""
    best = None
    for dj in range(-12, 13):
        for di in range(-12, 13):
            e = np.linalg.norm(det.image_points - true_centres(H, det.indices + (dj, di), P), axis=1)
            if best is None or e.max() < best[0]:
                best = (e.max(), dj, di)
    _, dj, di = best
    return true_centres(H, det.indices + (dj, di), P), (dj, di)


def test_centres_are_sub_pixel_accurate_with_blur_and_noise():
    H = _frontal()
    img = render_dot_grid(H, SHAPE, P, D, blur=1.2, noise=0.01)
    det = detect_dot_grid(img)
    truth, _ = _match(det, H)
    err = np.linalg.norm(det.image_points - truth, axis=1)
    assert det.n >= 20
    assert np.sqrt(np.mean(err ** 2)) < 0.03 and err.max() < 0.08
    assert det.rejected == 0
    assert abs(det.diameter - D) < 1e-12          # given
    det2 = detect_dot_grid(img, diameter=None)    # estimated from the ellipse areas
    assert abs(det2.diameter - D) / D < 0.03


def test_partial_view_and_missing_dots_keep_a_consistent_lattice():
    H = _frontal()
    # three dots missing, one of them in the middle of the view
    img = render_dot_grid(H, SHAPE, P, D, missing=[(2, 1), (3, 2), (5, 4)])
    full = detect_dot_grid(render_dot_grid(H, SHAPE, P, D))
    det = detect_dot_grid(img)
    assert det.n == full.n - 3
    truth, _ = _match(det, H)
    assert np.abs(det.image_points - truth).max() < 0.08
    # indices step by one between neighbours: the lattice is not broken by the gaps
    keys = {tuple(k) for k in det.indices.tolist()}
    assert len(keys) == det.n
    # object points follow the boards convention (j p, i p, 0)
    np.testing.assert_allclose(det.object_points[:, :2], det.indices * P)
    assert (det.object_points[:, 2] == 0).all()


def test_perspective_bias_is_estimated_and_corrected():
    R = rot(28, -18, 5)
    H = perspective_homography(900.0, R, np.array([-0.3, -0.25, 2.6]), (160, 120))
    img = render_dot_grid(H, SHAPE, P, D)
    det = detect_dot_grid(img)
    truth, _ = _match(det, H)
    raw = np.linalg.norm(det.raw_points - truth, axis=1)
    cor = np.linalg.norm(det.image_points - truth, axis=1)
    assert det.bias_corrected and det.max_bias > 0.01
    assert cor.max() < 0.6 * raw.max()
    # the analytic bias matches what the raw centres show
    np.testing.assert_allclose(det.bias, det.raw_points - truth, atol=0.04)
    # a frontal view has no bias worth correcting (< 0.01 px): left alone
    front = detect_dot_grid(render_dot_grid(_frontal(), SHAPE, P, D))
    assert not front.bias_corrected and front.max_bias < 0.01
    np.testing.assert_array_equal(front.image_points, front.raw_points)


def test_eccentricity_bias_vanishes_for_an_affine_view():
    A = np.array([[800.0, 30.0, 100.0], [-20.0, 760.0, 90.0], [0.0, 0.0, 1.0]])
    b = eccentricity_bias(A, np.array([[0.0, 0.0], [0.3, 0.1]]), 0.03)
    assert np.abs(b).max() < 1e-9


def test_bright_dots_and_polarity():
    H = _frontal()
    img = 1.0 - render_dot_grid(H, SHAPE, P, D)
    dots, dark = detect_dots(img)
    assert not dark and len(dots) >= 20
    det = detect_dot_grid(img, polarity="bright")
    truth, _ = _match(det, H)
    assert np.abs(det.image_points - truth).max() < 0.08
    with pytest.raises(ValueError, match="polarity"):
        detect_dots(img, polarity="grey")


def test_no_dots_and_degenerate_layouts_raise():
    with pytest.raises(DotNotFoundError, match="uniform"):
        detect_dot_grid(np.full(SHAPE, 0.5, np.float32))
    rng = np.random.default_rng(0)
    with pytest.raises(DotNotFoundError):
        detect_dot_grid(rng.random(SHAPE).astype(np.float32))
    with pytest.raises(DotNotFoundError, match="at least 4"):
        index_grid(np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]]))
    with pytest.raises(DotNotFoundError):
        index_grid(np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [30.0, 0.0], [40.0, 0.0]]))
    with pytest.raises(ValueError, match="diameter"):
        detect_dot_grid(np.zeros(SHAPE), diameter=0.2)
    with pytest.raises(ValueError, match="grey or colour"):
        detect_dot_grid(np.zeros((4, 4, 2)))
    with pytest.raises(ValueError, match="2-D"):
        detect_dot_grid(np.zeros(5))


def test_align_indices_follows_a_small_move():
    H0 = _frontal()
    H1 = _frontal(t=(-0.3 + 0.004, -0.2 - 0.003, 10.01))   # a few um: a stage step
    a = detect_dot_grid(render_dot_grid(H0, SHAPE, P, D))
    b = detect_dot_grid(render_dot_grid(H1, SHAPE, P, D, missing=[(2, 1)]))
    b_shifted = b.shifted(5, -3)                         # arbitrary origin
    b2 = align_indices(b_shifted, a)
    _, sa = _match(a, H0)
    _, sb = _match(b2, H1)
    assert sa == sb                                      # same dot, same index
    with pytest.raises(DotNotFoundError, match="coincides"):
        far = detect_dot_grid(render_dot_grid(_frontal(t=(-0.3 + 0.05, -0.2, 10.0)), SHAPE, P, D))
        align_indices(far, a)


def test_find_dot_grid_hook_returns_a_row_major_block():
    H = _frontal()
    img = (render_dot_grid(H, SHAPE, P, D) * 255).astype(np.uint8)
    pts = find_dot_grid(img, (3, 2))
    assert pts.shape == (6, 2)
    d = np.diff(pts.reshape(2, 3, 2), axis=1)           # along a row: +u
    assert (d[..., 0] > 0).all()
    assert (pts.reshape(2, 3, 2)[1, :, 1] > pts.reshape(2, 3, 2)[0, :, 1]).all()
    assert find_dot_grid(img, (30, 30)) is None
    assert find_dot_grid(np.zeros(SHAPE, np.uint8), (3, 2)) is None
