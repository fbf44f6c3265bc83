"""Per-point depth uncertainty: predicted sigma_z vs the scatter of repeated synthetic scans."""
import numpy as np
import pytest

from slgui.core.decode import decode
from slgui.core.evaluate.uncertainty import (depth_uncertainty, fit_noise_model,
                                             noise_from_residuals, phase_sigma)
from slgui.core.lens import Lens
from slgui.core.patterns import make_preset
from slgui.core.rig import Rig
from slgui.core.triangulate import triangulate


def _rig(w=160, h=120):
    K = [[240, 0, (w - 1) / 2], [0, 240, (h - 1) / 2], [0, 0, 1]]
    Kp = [[1400, 0, 512], [0, 1400, 384], [0, 0, 1]]
    a = np.radians(15.5)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    C = np.array([100.0, 0.0, 0.0])               # projector centre in the camera frame
    return Rig(Lens(w, h, K), Lens(1024, 768, Kp), R, -R @ C)


def _plane_proj(rig, z0=360.0, tilt=0.15):
    d = np.concatenate([rig.camera.pixel_rays, np.ones(rig.camera.shape + (1,))], -1)
    n = np.array([tilt, 0.0, -1.0])
    n /= np.linalg.norm(n)
    t = -(-n @ [0, 0, z0]) / (d @ n)
    X = t[..., None] * d
    return rig.projector.project(rig.to_projector(X)), X


def _frames(ps, uv, refl, sigma, rng):
    out = {}
    for f in ps.frames:
        s = uv[..., 0] * np.cos(np.radians(f.angle_deg)) + uv[..., 1] * np.sin(np.radians(f.angle_deg))
        if f.kind == "phase":
            lin = f.offset + f.amplitude * np.cos(2 * np.pi * s / f.period + f.shift)
        else:
            lin = np.full(s.shape, 1.0 if f.kind == "white" else 0.0)
        out[f.name] = (10 + 180 * refl * lin + rng.normal(0, sigma, s.shape)).astype(np.float32)
    return out


def test_phase_sigma_formula():
    assert phase_sigma(50.0, 2.0, 3) == pytest.approx(np.sqrt(2 / 3) * 2 / 50)
    with pytest.raises(ValueError, match="N >= 3"):
        phase_sigma(1.0, 1.0, 2)


def test_predicted_depth_scatter_matches_repeats():
    rig = _rig()
    ps = make_preset("multifreq", 1024, 768, fringes=(1, 4, 16, 64))
    uv, _ = _plane_proj(rig)
    yy, xx = np.mgrid[0:120, 0:160]
    refl = 0.3 + 0.6 * xx / 159.0                  # modulation varies across the image
    sigma = 1.5
    rng = np.random.default_rng(0)
    zs, preds = [], None
    from slgui.core.decode import DecodeOptions
    opts = DecodeOptions(sensor_bits=8)
    for k in range(16):
        fr = _frames(ps, uv, refl, sigma, rng)
        corr = decode(ps, fr, opts)
        zs.append(np.where(corr.valid, triangulate(rig, corr).points[..., 2], np.nan))
        if preds is None:
            preds = depth_uncertainty(rig, corr, sigma, ps=ps)
    Z = np.stack(zs)
    ok = np.isfinite(Z).all(0) & np.isfinite(preds.sigma_z)
    assert ok.mean() > 0.9
    meas = np.nanstd(Z, axis=0, ddof=1)
    # compare in columns (modulation bands) to average the sampling noise of 16 repeats
    for c0 in range(0, 160, 40):
        sl = (slice(None), slice(c0, c0 + 40))
        m = np.sqrt(np.mean(meas[sl][ok[sl]] ** 2))
        p = np.sqrt(np.mean(preds.sigma_z[sl][ok[sl]] ** 2))
        assert m == pytest.approx(p, rel=0.2), (c0, m, p)
    s = preds.summary()
    assert s["n"] > 0 and s["median_mm"] > 0


def test_noise_from_residuals_and_noise_model():
    rng = np.random.default_rng(2)
    h, w, n = 60, 80, 8
    d = 2 * np.pi * (np.arange(n) - (n - 1) / 2) / n
    A = np.linspace(20, 200, w)[None, :].repeat(h, 0)
    phi = rng.uniform(0, 2 * np.pi, (h, w))
    true_var = 0.5 + 0.05 * A                       # read + shot noise in DN^2
    frames = [A + 0.4 * A * np.cos(phi + dk) + rng.normal(0, 1, (h, w)) * np.sqrt(true_var)
              for dk in d]
    sig, mean = noise_from_residuals(frames, d)
    assert np.sqrt(np.mean(sig ** 2)) == pytest.approx(np.sqrt(true_var.mean()), rel=0.05)
    var, (c0, c1) = fit_noise_model(mean, sig)
    assert c1 == pytest.approx(0.05, rel=0.15)
    assert var(100.0) == pytest.approx(0.5 + 5.0, rel=0.1)
    with pytest.raises(ValueError, match="N >= 4"):
        noise_from_residuals(frames[:3], d[:3])
