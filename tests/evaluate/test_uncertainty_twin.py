"""Per-point depth uncertainty on the twin: predicted 1-sigma vs the scatter of repeats."""
import numpy as np
import pytest

from slgui.cli.twin_runs import TwinScanner, make_twin
from slgui.core.evaluate.uncertainty import depth_uncertainty, fit_noise_model, noise_from_residuals
from slgui.core.evaluate.uncertainty import finest_phase_frames
from slgui.core.pipeline import reconstruct
from slgui.sim import scenes


@pytest.mark.parametrize("profile,camera", [("macro", "160x120"), ("micro", "128x128")])
def test_predicted_scatter_within_20_percent(profile, camera):
    kw = {"defocus": False} if profile == "micro" else {}
    twin = make_twin(profile, camera, **kw)
    sc = TwinScanner(twin, "multifreq")
    z0 = scenes.MICRO_STANDOFF_MM if profile == "micro" else scenes.STANDOFF_MM
    # albedo varies across the plane, so modulation (and the predicted sigma) varies
    plane = scenes.plane(point=(0.0, 0.0, z0), tilt=(4.0, -6.0),
                         texture=lambda x, y, f: 0.25 + 0.6 * (np.tanh(x / (0.2 * z0)) + 1) / 2)
    view = twin.view(plane)
    zs, pred = [], None
    for k in range(12):
        frames = twin.capture_set(view, sc.ps, rng=100 + k)
        res = reconstruct(sc.rig, sc.ps, frames, sc.options)
        zs.append(np.where(res.valid, res.points[..., 2], np.nan))
        if pred is None:
            pred = depth_uncertainty(sc.rig, res.corr, twin.sensor.noise_var_dn, ps=sc.ps,
                                     frames=frames)
    Z = np.stack(zs)
    ok = np.isfinite(Z).all(0) & np.isfinite(pred.sigma_z)
    assert ok.mean() > 0.8
    meas = np.std(Z, axis=0, ddof=1)
    p = pred.sigma_z
    # compare per band of predicted sigma (12 repeats: average the sampling noise per band)
    edges = np.quantile(p[ok], [0, 0.25, 0.5, 0.75, 1.0])
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = ok & (p >= lo) & (p <= hi)
        m = np.sqrt(np.mean(meas[band] ** 2))
        q = np.sqrt(np.mean(p[band] ** 2))
        assert m == pytest.approx(q, rel=0.2), (lo, hi, m, q)
    assert pred.summary()["median_mm"] > 0


def test_noise_model_from_twin_frames():
    """The noise model estimated from an 8-step set matches the twin's sensor model
    (linear projector response: uncorrected gamma harmonics would count as noise)."""
    twin = make_twin("macro", "160x120", gamma=1.0)
    sc = TwinScanner(twin, "multifreq", {"steps": 8})
    view = twin.view(scenes.plane(point=(0.0, 0.0, 356.0)))
    frames = twin.capture_set(view, sc.ps, rng=1)
    names, shifts = finest_phase_frames(sc.ps, "u")
    sig, mean = noise_from_residuals([frames[n] for n in names], shifts)
    var, _ = fit_noise_model(mean, sig, mask=view.valid)
    lv = np.percentile(mean[view.valid], [20, 80])
    np.testing.assert_allclose(var(lv), twin.sensor.noise_var_dn(lv), rtol=0.25)
