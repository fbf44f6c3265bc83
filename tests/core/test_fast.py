"""The fused numba path gives the general decoder's answer (the benchmark's subject)."""
import cv2
import numpy as np
import pytest

from slgui.core.decode import DecodeOptions
from slgui.core.fast import fast_atan2, fast_eligible, fast_scan
from slgui.core.lens import Lens
from slgui.core.patterns import make_preset, render_frame
from slgui.core.pipeline import reconstruct
from slgui.core.rig import Rig


def rig_and_frames(preset, size=200, seed=0):
    cam = Lens(size, size, [[size * 2.0, 0, size / 2], [0, size * 2.0, size / 2], [0, 0, 1]],
               [-0.1, 0.05, 0, 0, 0])
    proj = Lens(1024, 768, [[2600, 0, 512], [0, 2600, 760], [0, 0, 1]])
    R, _ = cv2.Rodrigues(np.array([0.0, -0.12, 0.0]))
    rig = Rig(cam, proj, R, [60.0, 0.0, 5.0])
    rays = cam.pixel_rays
    X = 400 * np.concatenate([rays, np.ones(rays.shape[:2] + (1,))], -1)
    uv = proj.project(rig.to_projector(X)).astype(np.float32)
    ps = make_preset(preset, 1024, 768)
    rng = np.random.default_rng(seed)
    fr = {}
    for f in ps.frames:
        img = cv2.remap(render_frame(ps, f.name).astype(np.float32), uv[..., 0], uv[..., 1],
                        cv2.INTER_LINEAR)
        fr[f.name] = np.clip(20 + 0.7 * img + rng.normal(0, 1, img.shape), 0, 255).astype(np.uint8)
    return rig, ps, fr


@pytest.mark.parametrize("preset", ["thesis", "multifreq"])
def test_fast_path_matches_general_pipeline(preset):
    rig, ps, fr = rig_and_frames(preset)
    fs = fast_scan(rig, ps, fr)
    res = reconstruct(rig, ps, fr, )
    assert fs.valid.mean() > 0.3
    # the general path also removes isolated order outliers; otherwise identical masks
    assert (fs.valid & ~res.valid).sum() <= 0.001 * fs.valid.sum()
    assert (res.valid & ~fs.valid).sum() == 0
    both = fs.valid & res.valid
    assert np.abs(fs.u[both] - res.corr.u[both]).max() < 2e-3
    assert np.abs(fs.points[both] - res.points[both]).max() < 2e-3
    assert np.allclose(fs.modulation, res.corr.modulation, atol=1e-2)


def test_fast_atan2_accuracy():
    import numba as nb

    @nb.njit
    def vec(y, x):
        o = np.empty_like(y)
        for i in range(y.size):
            o[i] = fast_atan2(y[i], x[i])
        return o

    rng = np.random.default_rng(0)
    y = rng.normal(size=200000).astype(np.float32)
    x = rng.normal(size=200000).astype(np.float32)
    assert np.abs(vec(y, x) - np.arctan2(y, x)).max() < 5e-6


def test_fast_path_refuses_what_it_cannot_do():
    rig, ps, fr = rig_and_frames("thesis", size=64)
    assert fast_eligible(rig, make_preset("graycode-ps", 1024, 768))
    assert fast_eligible(rig, make_preset("thesis-xy", 1024, 768))
    dist = rig.with_(projector=rig.projector.with_(dist=[0.01, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match="distortion"):
        fast_scan(dist, ps, fr)
    with pytest.raises(ValueError, match="missing frame"):
        fast_scan(rig, ps, {k: v for k, v in fr.items() if k != "u0_s0"})
    with pytest.raises(ValueError, match="needs 6 frames"):
        fast_scan(rig, ps, np.zeros((5, 64, 64), np.uint8))
    assert fast_scan(rig, ps, fr, DecodeOptions(min_modulation=300)).valid.sum() == 0
