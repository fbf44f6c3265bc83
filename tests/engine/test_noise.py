"""Noise handling of thesis 5.3.2 and HDR fusion, on synthetic data with known answers."""
import numpy as np
import pytest

from slgui.engine.noise import (DarkTable, FlatField, NoiseProfile, average_frames, fuse_hdr,
                                noisy_pixels, read_noise_map)


def test_averaging_n_frames_reduces_shot_noise_by_sqrt_n():
    rng = np.random.default_rng(0)
    truth = np.full((64, 64), 100.0)
    frames = [rng.poisson(truth).astype(np.uint16) for _ in range(10)]
    single = np.std(frames[0] - truth)
    avg = np.std(average_frames(frames) - truth)
    assert avg == pytest.approx(single / np.sqrt(10), rel=0.15)
    with pytest.raises(ValueError):
        average_frames([])


def test_read_noise_map_is_first_minus_mean_and_flags_hot_pixels():
    rng = np.random.default_rng(1)
    frames = [rng.normal(50, 1, (40, 40)).astype(np.float32) for _ in range(10)]
    frames[0][5, 7] += 40
    m = read_noise_map(frames)
    assert m[5, 7] == pytest.approx(abs(frames[0][5, 7] - np.mean([f[5, 7] for f in frames])))
    mask = noisy_pixels(m)
    assert mask[5, 7] and mask.sum() < 10
    with pytest.raises(ValueError, match="at least two"):
        read_noise_map(frames[:1])


def test_dark_table_interpolates_linearly_in_exposure():
    t = DarkTable()
    t.add(1000, np.full((2, 2), 2.0))
    t.add(3000, np.full((2, 2), 6.0))
    assert t.dark_for(2000)[0, 0] == pytest.approx(4.0)
    assert t.dark_for(4000)[0, 0] == pytest.approx(8.0)          # extrapolated
    assert t.subtract(np.full((2, 2), 5, np.uint8), 2000)[0, 0] == pytest.approx(1.0)
    assert t.subtract(np.zeros((2, 2)), 3000).min() == 0.0        # clipped at zero
    assert DarkTable.from_arrays(t.to_arrays()).exposures_us == (1000.0, 3000.0)
    with pytest.raises(ValueError, match="empty"):
        DarkTable().dark_for(1)
    with pytest.raises(ValueError, match="differs"):
        t.add(5000, np.zeros((3, 3)))


def test_flat_field_equalises_a_vignetted_field():
    y, x = np.mgrid[0:50, 0:60]
    shade = 1 - 0.3 * (((x - 30) / 30) ** 2 + ((y - 25) / 25) ** 2)
    dark = np.full(shade.shape, 4.0)
    bright = 200 * shade + dark
    ff = FlatField.from_frames(bright, dark)
    corrected = ff.apply(120 * shade)
    assert np.std(corrected) / np.mean(corrected) < 1e-5
    prof = NoiseProfile(flat=ff)
    assert prof.correct(120 * shade + 0, 1000).std() < 1e-3 * 120
    with pytest.raises(ValueError, match="too dark"):
        FlatField.from_frames(np.zeros((4, 4)), 0.0)


def test_hdr_takes_the_longest_unsaturated_exposure():
    scene = np.array([[10.0, 100.0, 1000.0]])             # radiance per 1000 us
    sets = []
    for e in (1000.0, 10000.0):
        raw = np.clip(scene * e / 1000, 0, 255)
        sets.append((e, {"a": raw.astype(np.float32)}, raw))
    fused, choice = fuse_hdr(sets, saturation_dn=250)
    assert choice.tolist() == [[1, 0, 0]]                   # 100 saturates in the long one
    assert fused["a"][0].tolist() == pytest.approx([100.0, 1000.0, 2550.0])
    with pytest.raises(ValueError):
        fuse_hdr([], 250)
