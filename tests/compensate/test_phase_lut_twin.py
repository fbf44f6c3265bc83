"""Phase-error LUT on the twin (gamma 2.2, and a non-sinusoidal S-shaped response): the
periodic fringe artefact of the thesis' 3-step patterns disappears from a plane."""
import numpy as np
import pytest

from slgui.cli.cmd_compensate import phase_experiment
from slgui.cli.twin_runs import TwinScanner, make_twin
from slgui.core.compensate import compensation_of
from slgui.core.pipeline import reconstruct
from slgui.sim import scenes

S_CURVE = (0.5 - 0.5 * np.cos(np.pi * np.linspace(0, 1, 65))) ** 1.5


@pytest.mark.parametrize("response", [{}, {"response_curve": S_CURVE}], ids=["gamma", "s-curve"])
def test_plane_rms_before_after(response):
    twin = make_twin("macro", camera="160x120", **response)
    sc = TwinScanner(twin, "thesis")
    r = phase_experiment(sc, scenes.plane(point=(0, 0, 356.0), tilt=(5, 8)),
                         scenes.plane(point=(0, 0, 360.0), tilt=(-4, 3)))
    before, after = r["before"], r["after"]
    # the artefact is mm-sized with the thesis' 5-fringe 3-step set and is cut > 5x
    assert before.rms > 1.0
    assert after.rms < 0.2 * before.rms
    assert after.flatness < 0.5 * before.flatness
    assert r["coverage_after"] > 0.95
    # the error is periodic in the phase: the LUT's dominant harmonic is the third
    err = r["lut"].channels["u"].error
    assert int(np.argmax(np.abs(np.fft.rfft(err))[1:])) + 1 == 3


def test_lut_applied_by_the_pipeline_from_the_rig():
    twin = make_twin("macro", camera="160x120")
    sc = TwinScanner(twin, "thesis")
    plane = scenes.plane(point=(0, 0, 356.0), tilt=(5, 8))
    res, _ = sc.scan(plane)
    from slgui.core.compensate import build_phase_lut

    lut = build_phase_lut(sc.ps, res.corr, ideal="plane", rig=sc.rig)
    comp = sc.with_compensation(phase_lut=lut)
    assert compensation_of(comp.rig)[0] is not None
    view = twin.view(plane)
    frames = twin.capture_set(view, sc.ps, rng=7)
    plain = reconstruct(sc.rig, sc.ps, frames)
    fixed = reconstruct(comp.rig, sc.ps, frames)
    ok = plain.valid & fixed.valid & view.valid
    e0 = np.abs(plain.points[..., 2] - view.points[..., 2])[ok]
    e1 = np.abs(fixed.points[..., 2] - view.points[..., 2])[ok]
    assert np.sqrt(np.mean(e1 ** 2)) < 0.2 * np.sqrt(np.mean(e0 ** 2))
