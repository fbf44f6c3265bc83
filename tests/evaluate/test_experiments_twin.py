"""Evaluation experiments on the twin against its exact ground truth (small resolutions)."""
import argparse

import numpy as np
import pytest

from slgui.cli.cmd_evaluate import step_block_twin
from slgui.cli.twin_runs import TwinScanner, grid_centres_3d, make_twin, perturbed_rig
from slgui.core.evaluate.plane_z import (expected_planes_from_stage, plane_z_sweep,
                                         thesis_offsets)
from slgui.core.evaluate.stability import run_stability
from slgui.core.evaluate.step_block import analyze_step_block
from slgui.core.evaluate.xy_grid import grid_model, xy_grid_sweep
from slgui.sim import scenes


@pytest.fixture(scope="module")
def twin():
    return make_twin("macro", camera="160x120")


def test_thesis_offsets():
    o = thesis_offsets()
    assert len(o) == 61 and o[0] == -3.0 and o[-1] == 3.0 and o[31] == pytest.approx(0.1)


def test_plane_z_sweep_accuracy_and_miscalibration(twin):
    plane = scenes.plane(point=(0.0, 0.0, 356.0))

    def sweep(scanner):
        def measure(o):
            res, view = scanner.scan(plane, o)
            return res.points, res.valid, view.scene.truth("plane")
        return plane_z_sweep(measure, [-1.0, 0.0, 1.0], roi_fraction=0.5)

    good = sweep(TwinScanner(twin))
    s = good.summary()
    assert s["positions"] == 3
    assert s["rms_max"] < 0.08 and s["std_mean"] < 0.08          # true calibration
    assert abs(good.column("mean")).max() < 0.02                # no bias
    bad = sweep(TwinScanner(twin, rig=perturbed_rig(twin.rig)))
    assert bad.summary()["rms_mean"] > 5 * s["rms_mean"]        # calibration error shows
    assert np.all(np.abs(bad.column("mean")) > 0.2)


def test_expected_planes_from_stage():
    rng = np.random.default_rng(0)
    P = np.c_[rng.uniform(-10, 10, (500, 2)), np.full(500, 356.0)]
    planes = expected_planes_from_stage(P, [-1.0, 0.0, 2.0])
    assert planes[0][0][2] == pytest.approx(355.0) and planes[2][0][2] == pytest.approx(358.0)


def test_step_block_heights(twin):
    sc = TwinScanner(twin)
    res, view = sc.scan(scenes.step_block())
    cert = dict(view.scene.truth("step_heights"))
    masks = {n: view.scene.region_mask(view, n) for n in cert}
    base = view.scene.region_mask(view, "base")
    r = analyze_step_block(res.points, res.valid, cert, base_mask=base, step_masks=masks)
    for st in r.steps:
        assert abs(st.error_mm) < 0.03, st
    # automatic segmentation (no masks) finds the same heights
    auto = analyze_step_block(res.points, res.valid, cert)
    for a, b in zip(auto.steps, r.steps):
        assert a.measured_mm == pytest.approx(b.measured_mm, abs=0.01)


def test_hdr_rescues_shiny_step_block():
    args = argparse.Namespace(profile="macro", camera="160x120", seed=0, preset="multifreq",
                              miscalibrate=0.0, rig=None, specular=0.5, shininess=200.0)
    single, s1 = step_block_twin(args)
    hdr, s2 = step_block_twin(args, [0.05, 0.2, 1.0])
    assert s1["saturated"] > 0.15 and s2["saturated"] == 0.0
    assert s2["coverage"] > s1["coverage"] + 0.15
    assert not all(np.isfinite(s.measured_mm) for s in single.steps)   # highlights lost
    for st in hdr.steps:
        assert abs(st.error_mm) < 0.03, st
    assert s2["median_error_mm"] < 1.5 * s1["median_error_mm"]


def test_stability_virtual_clock(twin):
    sc = TwinScanner(twin)
    plane = scenes.plane(point=(0.0, 0.0, 356.0))
    clock = [0.0]
    calls = []

    def scan(t):
        calls.append(t)
        res, view = sc.scan(plane)
        return res.points, res.valid, view.scene.truth("plane")

    r = run_stability(scan, 300.0, 600.0, clock=lambda: clock[0],
                      sleep=lambda dt: clock.__setitem__(0, clock[0] + dt))
    assert calls == [0.0, 300.0, 600.0]
    s = r.summary()
    assert r.samples[0].dev_rms == 0.0
    # independent noise only: deviation ~ sqrt(2) x the per-scan scatter, no drift
    err = r.column("error_rms")
    assert s["dev_rms_mean"] == pytest.approx(np.sqrt(2) * err.mean(), rel=0.3)
    assert s["drift_max"] < 0.2 * s["dev_rms_mean"]


def test_xy_grid_lateral_error():
    twin = make_twin("macro", camera="320x240")
    sc = TwinScanner(twin)
    target = scenes.circle_grid(12, 10, 6.0, 3.0, asymmetric=False)

    def measure(o):
        meas, truth, _ = grid_centres_3d(sc, target, o, 12, 10)
        return meas, truth

    r = xy_grid_sweep(measure, [0.0, 10.0])
    s = r.summary()
    assert s["points"] == 240
    assert s["rms_x"] < 0.03 and s["rms_y"] < 0.03 and s["rms_z"] < 0.03
    # without the truth: the nominal grid rigidly aligned gives the shape error only
    r2 = xy_grid_sweep(lambda o: (measure(o)[0], None), [0.0], model=grid_model(12, 10, 6.0))
    assert r2.summary()["rms_x"] < 0.03 and r2.summary()["points"] == 120
    # a 0.5 % scale error of the nominal pitch is seen as lateral error
    r3 = xy_grid_sweep(lambda o: (measure(o)[0], None), [0.0], model=grid_model(12, 10, 6.03))
    assert r3.summary()["rms_x"] > 3 * r2.summary()["rms_x"]
