"""Twin reconstructions against exact ground truth: phase noise vs the N-step bound,
unwrapping error rate, plane RMS, sphere radius/centre, step-block heights (issue 2)."""
import math

import numpy as np
import pytest
from scipy import ndimage

from slgui.core.decode import decode
from slgui.core.evaluate.fit import fit_plane, fit_sphere
from slgui.core.patterns import IntensityLUT, make_preset
from slgui.core.phase import wrapped_phase
from slgui.core.pipeline import reconstruct
from slgui.sim import TwinRig, scenes

CAM = (320, 240)


@pytest.fixture(scope="module")
def twin():
    return TwinRig.macro(camera=CAM, seed=11)


def interior(mask, px=2):
    return ndimage.binary_erosion(mask, iterations=px)


def test_phase_noise_within_15_percent_of_the_n_step_bound(twin):
    """sigma_phi = sqrt(2/N) sigma / B, with sigma from the twin's sensor noise at each pixel
    and B the decoded modulation; the measured noise is the difference of two independent
    captures (so systematic phase errors cancel)."""
    view = twin.view(scenes.make("plane"))
    ps = make_preset("multifreq", 1024, 768)
    st = ps.channels[0].stages[-1]
    a = twin.capture_set(view, ps)
    b = twin.capture_set(view, ps)
    wa = wrapped_phase([a[n] for n in st.frames], st.shifts)
    wb = wrapped_phase([b[n] for n in st.frames], st.shifts)
    d = np.angle(np.exp(1j * (wa.phase.astype(np.float64) - wb.phase))) / math.sqrt(2)
    A, B = (wa.mean + wb.mean) / 2, (wa.modulation + wb.modulation) / 2
    var_i = twin.sensor.noise_var_dn(A) + 1 / 12.0          # shot + read + quantisation
    bound = np.sqrt(2.0 / len(st.frames)) * np.sqrt(var_i) / B
    ok = interior(view.valid) & (B > 20) & (A + B < 0.9 * twin.max_level)
    assert ok.sum() > 20000
    ratio = d[ok].std() / np.sqrt(np.mean(bound[ok] ** 2))
    assert ratio == pytest.approx(1.0, abs=0.15), ratio


@pytest.mark.parametrize("scene,preset", [("plane", "multifreq"), ("sphere", "multifreq"),
                                          ("plane", "thesis"), ("sphere", "graycode-ps"),
                                          ("plane", "crt")])
def test_unwrapping_error_rate_below_1e4(twin, scene, preset):
    view = twin.view(scenes.make(scene))
    ps = make_preset(preset, 1024, 768)
    if preset == "crt":
        # CRT residues tolerate +-0.35 unit of phase error: the projector's gamma must be
        # linearised first (intensity calibration), as on the real rig
        ps = ps.with_lut(IntensityLUT(kind="gamma", gamma=twin.response.gamma).to_dict())
    corr = decode(ps, twin.capture_set(view, ps))
    st = ps.channels[0].stages[-1]
    P = st.period if st.kind == "phase" else min(st.periods)
    truth = view.proj_uv[..., 0]
    v = corr.valid & view.valid
    wrong = np.abs(corr.u[v] - truth[v]) > P / 2
    assert v.sum() > 0.9 * view.valid.sum() * (0.97 if scene == "sphere" else 1.0)
    assert wrong.sum() <= 1e-4 * v.sum(), (wrong.sum(), v.sum())
    # nothing decoded where no light falls (limb pixels whose centre ray just misses the
    # part but whose footprint is partly on it are fine)
    assert not (corr.valid & ~ndimage.binary_dilation(view.valid)).any()


def test_plane_rms_against_truth(twin):
    view = twin.view(scenes.make("plane"))
    ps = make_preset("multifreq", 1024, 768)
    res = reconstruct(twin.rig, ps, twin.capture_set(view, ps))
    (p0, n0) = view.scene.truth("plane")
    ok = res.valid & view.valid
    d = (res.points[ok] - p0) @ n0
    fit = fit_plane(res.points[ok])
    print(f"plane: coverage {ok.sum() / view.valid.sum():.4f}, RMS to truth {1000 * np.sqrt(np.mean(d**2)):.1f} um, "
          f"flatness RMS {1000 * fit.rms:.1f} um")
    assert ok.sum() / view.valid.sum() > 0.99
    assert np.sqrt(np.mean(d ** 2)) < 0.05            # mm, 356 mm stand-off, 320x240 camera
    assert abs(np.degrees(np.arccos(abs(fit.normal @ n0)))) < 0.05


def test_sphere_radius_and_centre(twin):
    scene = scenes.make("sphere")
    view = twin.view(scene)
    ps = make_preset("multifreq", 1024, 768)
    res = reconstruct(twin.rig, ps, twin.capture_set(view, ps))
    on = interior(view.region("sphere")) & res.valid
    fit = fit_sphere(res.points[on])
    c_true, r_true = scene.truth("center"), scene.truth("radius")
    print(f"sphere: r {fit.radius:.4f} vs {r_true} mm, centre error "
          f"{1000 * np.linalg.norm(fit.center - c_true):.1f} um, coverage {on.sum() / view.region('sphere').sum():.3f}")
    assert abs(fit.radius - r_true) < 0.02
    assert np.linalg.norm(fit.center - c_true) < 0.05


def test_step_block_heights(twin):
    scene = scenes.make("step-block")
    view = twin.view(scene)
    ps = make_preset("multifreq", 1024, 768)
    res = reconstruct(twin.rig, ps, twin.capture_set(view, ps))
    base = interior(view.region("base"), 3) & res.valid
    fit = fit_plane(res.points[base])
    sign = 1.0 if fit.normal @ scene.truth("up") > 0 else -1.0
    for name, h in scene.truth("step_heights").items():
        top = interior(view.region(name), 3) & res.valid
        assert top.sum() > 200, name
        height = float(np.mean(sign * fit.distance(res.points[top])))
        print(f"step {h} mm: measured {height:.4f} mm (error {1000 * (height - h):+.1f} um, "
              f"{top.sum()} points)")
        assert abs(height - h) < 0.02
