"""Focus measures, selective fusion, depth from focus and slice alignment on synthetic
stacks with exact ground truth (thesis 5.4-5.5, Appendix A)."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from numpy.lib.stride_tricks import sliding_window_view

from slgui.core.focus import (align_stack, apply_warp, depth_from_focus, estimate_warp,
                              focus_measure, fuse_frames, fuse_stack, index_to_position,
                              normalized_variance, select_focus)
from slgui.core.focus.align import match_photometry
from slgui.core.focus.fuse import noise_reliability, push_pull_fill
from slgui.core.focus.pyramid import fuse_pyramid, select_pyramid

from .synth import blur_stack, slope_depth, texture

SHAPE = (96, 128)
K = 7


@pytest.fixture(scope="module")
def sloped():
    tex = texture(SHAPE, seed=1, scale=1.2)
    depth = slope_depth(SHAPE, K)
    stack = blur_stack(tex, depth, K)
    return tex, depth, stack


def _rms(a, b, m=8):
    d = (a - b)[m:-m, m:-m]
    return float(np.sqrt(np.mean(d * d)))


# --------------------------------------------------------------------------- measures
@pytest.mark.parametrize("measure", ["nglv", "tenengrad", "laplacian"])
def test_measure_peaks_at_the_sharp_slice(measure):
    tex = texture(SHAPE, seed=2, scale=1.0)
    depth = np.full(SHAPE, 3.0, np.float32)
    stack = blur_stack(tex, depth, K)
    F = np.stack([focus_measure(s, measure, 9) for s in stack])
    assert (F.argmax(axis=0)[10:-10, 10:-10] == 3).mean() > 0.99


def test_normalized_variance_is_the_windowed_variance_over_mean():
    rng = np.random.default_rng(0)
    img = rng.uniform(10, 200, (40, 50)).astype(np.float32)
    w = 7
    got = normalized_variance(img, w)
    win = sliding_window_view(img.astype(np.float64), (w, w))
    ref = win.var(axis=(2, 3)) / win.mean(axis=(2, 3))
    h = w // 2
    np.testing.assert_allclose(got[h:-h, h:-h], ref, rtol=2e-4, atol=1e-3)


def test_measure_rejects_bad_arguments():
    img = np.zeros((20, 20), np.float32)
    for bad in (4, 1, 2.5):
        with pytest.raises(ValueError, match="odd integer"):
            focus_measure(img, "nglv", bad)
    with pytest.raises(ValueError, match="unknown focus measure"):
        focus_measure(img, "sharpness", 9)


# --------------------------------------------------------------------------- fusion
def test_fusion_recovers_the_all_in_focus_image(sloped):
    tex, depth, stack = sloped
    best_single = min(_rms(s, tex) for s in stack)
    fused, sel = fuse_stack(stack, window=9)
    fused_p, _ = fuse_pyramid(stack, window=5)
    assert _rms(fused, tex) < 0.3 * best_single
    assert _rms(fused_p, tex) < 0.3 * best_single
    # the selection follows the slope
    assert np.median(np.abs(sel.index - depth)[8:-8, 8:-8]) < 0.35


def test_fusion_keeps_integer_dtypes_and_colour(sloped):
    tex, depth, stack = sloped
    colour = np.stack([np.clip(np.rint(np.dstack([s, s * 0.8, s * 0.6]) * 255), 0, 255)
                       .astype(np.uint8) for s in stack])
    fused, sel = fuse_stack(colour)
    assert fused.dtype == np.uint8 and fused.shape == colour.shape[1:]
    fp, _ = fuse_pyramid(colour)
    assert fp.dtype == np.uint8 and fp.shape == colour.shape[1:]
    ref = np.clip(np.rint(tex * 255), 0, 255)
    assert _rms(fused[..., 0].astype(float), ref) < 0.3 * min(
        _rms(c[..., 0].astype(float), ref) for c in colour)


def test_depth_from_focus_has_sub_slice_precision(sloped):
    tex, depth, stack = sloped
    dff = depth_from_focus(stack, window=9)
    err = (dff.index - depth)[8:-8, 8:-8]
    assert np.median(np.abs(err)) < 0.2            # sub-slice (interpolated), not integer
    assert not np.allclose(dff.index, np.rint(dff.index))
    # with focus positions the index becomes a height
    pos = np.linspace(0.0, 0.012, K)
    dz = depth_from_focus(stack, positions=pos, window=9)
    np.testing.assert_allclose(dz.depth, index_to_position(dz.index, pos))
    assert np.median(np.abs(dz.depth - depth * 0.002)[8:-8, 8:-8]) < 0.0004
    with pytest.raises(ValueError, match="monotonic"):
        index_to_position(dz.index, [0, 1, 1, 2, 3, 4, 5])
    with pytest.raises(ValueError, match="focus positions"):
        depth_from_focus(stack, positions=pos[:3])


def test_selection_is_noise_robust_on_textureless_areas():
    """A flat, textureless region carries no focus information: the per-pixel selection
    must not pick noise maxima (reliability fill), and the pyramid fusion averages the
    slices there, lowering the noise."""
    rng = np.random.default_rng(3)
    K2 = 9
    clean = np.full(SHAPE, 0.5, np.float32)
    stack = clean[None] + rng.normal(0, 0.02, (K2,) + SHAPE).astype(np.float32)
    single = float(stack[0].std())
    fused_px, sel = fuse_stack(stack)
    fused_py, psel = fuse_pyramid(stack)
    assert float(fused_px.std()) <= 1.05 * single
    assert float(fused_py.std()) < 0.6 * single
    # noise-level reliability: the index is filled smoothly instead of following noise
    assert (sel.reliability < noise_reliability(9)).mean() > 0.5
    raw_rough = np.abs(np.diff(sel.raw_index.astype(float), axis=1)).mean()
    assert np.abs(np.diff(sel.index, axis=1)).mean() < 0.25 * raw_rough
    assert psel.average[0].mean() > 0.5


def test_halo_rejection_and_push_pull_fill():
    v = np.zeros((32, 32), np.float32)
    w = np.zeros_like(v)
    v[4, 4], w[4, 4] = 2.0, 1.0
    v[27, 27], w[27, 27] = 6.0, 1.0
    f = push_pull_fill(v, w)
    assert f[4, 4] == 2.0 and f[27, 27] == 6.0
    assert 2.0 < f[16, 16] < 6.0 and np.isfinite(f).all()


def test_valid_masks_keep_slices_out_of_their_uncovered_border(sloped):
    tex, depth, stack = sloped
    valid = np.ones(stack.shape, bool)
    valid[2, :, :40] = False                       # slice 2 has no data on the left
    sel = select_focus(stack, valid=valid)
    assert not (sel.raw_index[:, :30] == 2).any()


# --------------------------------------------------------------------------- measurement
def _fringe_stacks(rng):
    """Three phase-shifted fringe frames on a tilted flat plane (uniform albedo, as the
    thesis' flat-plane experiment), 7 focus levels: each level loses fringe modulation
    with its defocus (projector and camera), has its own gain (illumination drift) and
    its own vibration shift of the fringes (thesis 5.3.3), plus camera noise."""
    h, w = SHAPE
    depth = slope_depth(SHAPE, K)
    x = np.arange(w, dtype=np.float32)[None, :].repeat(h, 0)
    phi = 2 * np.pi * x / 32.0
    shifts = (-2 * np.pi / 3, 0.0, 2 * np.pi / 3)
    jit = rng.uniform(-0.5, 0.5, K)                 # fringe shift per level, rad
    gain = rng.uniform(0.8, 1.2, K)
    frames = {f"s{j}": [] for j in range(3)}
    for k in range(K):
        mod = np.exp(-0.5 * ((depth - k) / 1.0) ** 2)
        for j, d in enumerate(shifts):
            img = gain[k] * 0.7 * (0.5 + 0.45 * mod * np.cos(phi + d + jit[k]))
            frames[f"s{j}"].append((img + rng.normal(0, 0.004, SHAPE)).astype(np.float32))
    return frames, phi, jit


def _phase(f0, f1, f2):
    # 3-step, shifts -2pi/3, 0, 2pi/3 (thesis eqs 3-6)
    return np.arctan2(np.sqrt(3.0) * (f0 - f2), 2 * f1 - f0 - f2)


def test_shared_selection_preserves_the_phase_and_independent_fusion_corrupts_it():
    """Thesis 5.5: all pattern frames of a focus level must be fused with one selection.
    Fusing every frame with its own selection picks, where a frame's fringe is at a crest
    (no local contrast), whichever level the noise favours: the phase-shifted frames then
    come from levels of different gain and vibration shift and the phase breaks."""
    rng = np.random.default_rng(5)
    frames, phi, jit = _fringe_stacks(rng)
    m = (slice(10, -10), slice(10, -10))

    def err(f, k_map):
        p = _phase(f["s0"], f["s1"], f["s2"])
        target = phi + jit[k_map]
        return np.abs(np.angle(np.exp(1j * (p - target))))[m]

    shared, sel = fuse_frames(frames, blend="nearest")
    k_shared = np.rint(sel.index).astype(int)
    indep = {n: fuse_stack(np.stack(v), blend="nearest")[0] for n, v in frames.items()}
    e_shared = err(shared, k_shared)
    e_indep = err(indep, k_shared)
    assert np.median(e_shared) < 0.05
    assert np.percentile(e_indep, 95) > 5 * np.percentile(e_shared, 95)
    # with the default seamless blend the shared phase stays within the level jitter
    blended, _ = fuse_frames(frames, selection=sel)
    assert np.percentile(err(blended, k_shared), 95) < 0.6 * np.percentile(e_indep, 95)
    # one selection object applied again gives identical frames
    again, _ = fuse_frames(frames, selection=sel, blend="nearest")
    for n in frames:
        np.testing.assert_array_equal(again[n], shared[n])


def test_fuse_frames_checks_its_input():
    a = [np.zeros((8, 8), np.float32)] * 3
    with pytest.raises(ValueError, match="no pattern frames"):
        fuse_frames({})
    with pytest.raises(ValueError, match="differ in slice count"):
        fuse_frames({"a": a, "b": a[:2]})


# --------------------------------------------------------------------------- bad input
def test_bad_stacks_raise_clear_errors():
    img = np.zeros((16, 16), np.uint8)
    with pytest.raises(ValueError, match="at least 2 slices"):
        fuse_stack([img])
    with pytest.raises(ValueError, match="mixed sizes"):
        fuse_stack([img, np.zeros((16, 17), np.uint8)])
    with pytest.raises(ValueError, match="mixed sizes"):
        select_focus([img, np.zeros((15, 16), np.uint8)])
    with pytest.raises(ValueError, match="empty"):
        fuse_stack([])
    with pytest.raises(ValueError, match="NaN"):
        fuse_stack(np.full((3, 16, 16), np.nan, np.float32))
    with pytest.raises(ValueError, match="at least 2 slices"):
        select_pyramid([img])
    sel = select_focus(np.zeros((3, 16, 16), np.float32))
    with pytest.raises(ValueError, match="slices"):
        sel.fuse(np.zeros((4, 16, 16), np.float32))


# --------------------------------------------------------------------------- alignment
def _scale_warp(s, tx, ty, shape):
    c = np.array([(shape[1] - 1) / 2.0, (shape[0] - 1) / 2.0])
    W = np.eye(3)
    W[0, 0] = W[1, 1] = s
    W[:2, 2] = c + np.array([tx, ty]) - s * c
    return W


@pytest.mark.parametrize("motion", ["scale", "affine"])
def test_alignment_recovers_shift_and_scale(motion):
    shape = (160, 200)
    base = texture(shape, seed=6, scale=2.0)
    truths = [_scale_warp(1.0 + 0.004 * (k - 2), 1.5 * (k - 2), -0.8 * (k - 2), shape) for k in range(5)]
    slices = [apply_warp(base, np.linalg.inv(W)) for W in truths]
    # a little defocus difference between slices, as in a real stack
    slices = [cv2.GaussianBlur(s, (0, 0), 0.5 + 0.2 * abs(k - 2)) for k, s in enumerate(slices)]
    al = align_stack(np.stack(slices), motion=motion)
    pts = np.array([[20.0, 20.0, 1], [180, 30, 1], [100, 80, 1], [30, 140, 1]]).T
    for k in range(5):
        # warps map reference coords -> slice coords; the truth maps base -> slice
        rel = np.linalg.inv(truths[k]) @ truths[2]
        got = al.warps[k] @ pts
        exp = np.linalg.inv(rel) @ pts
        d = got[:2] / got[2] - exp[:2] / exp[2]
        assert np.abs(d).max() < 0.15, (k, d)
    assert al.valid.shape == (5,) + shape and al.common_valid.mean() > 0.9


def test_alignment_errors_and_photometry():
    a = np.zeros((30, 30), np.float32)
    with pytest.raises(ValueError, match="different sizes"):
        estimate_warp(a, np.zeros((30, 31), np.float32))
    with pytest.raises(ValueError, match="unknown motion"):
        estimate_warp(a, a, motion="warp")
    base = texture((64, 64), seed=7)
    st = np.stack([base, 1.3 * base + 0.05, 0.7 * base - 0.02])
    out = match_photometry(st, np.ones(st.shape, bool), 0)
    np.testing.assert_allclose(out[1], base, atol=2e-3)
    np.testing.assert_allclose(out[2], base, atol=2e-3)
