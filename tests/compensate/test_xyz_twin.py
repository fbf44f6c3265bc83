"""Overall XYZ compensation on the twin (thesis 4.5): a 12 x 10 circle grid on the stage,
a mis-calibrated rig, validation on held-out stage positions, storage in the rig file and
application by the reconstruction pipeline."""
import numpy as np
import pytest

from slgui.cli.cmd_compensate import xyz_experiment
from slgui.cli.twin_runs import TwinScanner, make_twin, perturbed_rig
from slgui.core.compensate import attach_compensation, compensation_of
from slgui.core.pipeline import reconstruct
from slgui.io.rigfile import load_rig, save_rig
from slgui.sim import scenes


@pytest.fixture(scope="module")
def experiment():
    twin = make_twin("macro", camera="320x240")
    sc = TwinScanner(twin, "multifreq", rig=perturbed_rig(twin.rig))
    r = xyz_experiment(sc, 12, 10, 6.0, ref_offsets=[-20.0, -10.0, 0.0, 10.0, 20.0],
                       val_offsets=[-6.0, 6.0])
    return twin, sc, r


def test_held_out_improvement_per_axis(experiment):
    _, _, r = experiment
    assert r["reference_points"] == 600 and r["validation_points"] == 240
    idw = r["methods"]["idw"]["improvement"]["improvement_pct"]
    tps = r["methods"]["tps"]["improvement"]["improvement_pct"]
    assert np.all(idw > 40), idw        # thesis Table 11: 87 / 55 / 28 %
    assert np.all(tps > 70), tps
    assert r["methods"]["tps"]["covered"] == 1.0


def test_table_in_rig_file_applied_by_pipeline(experiment, tmp_path):
    twin, sc, r = experiment
    table = r["methods"]["tps"]["table"]
    table.outside = "nan"
    rig = attach_compensation(sc.rig, xyz=table)
    save_rig(rig, tmp_path / "rig.json")
    back = load_rig(tmp_path / "rig.json")
    assert compensation_of(back)[1] is not None
    # a plane inside the reference volume, reconstructed with and without the table
    plane = scenes.plane(point=(0, 0, 360.0), extent=(-25, 25, -20, 20))
    view = twin.view(plane)
    frames = twin.capture_set(view, sc.ps, rng=3)
    plain = reconstruct(sc.rig, sc.ps, frames)
    fixed = reconstruct(back, sc.ps, frames)
    ok = plain.valid & fixed.valid & view.valid
    assert ok.sum() > 2000
    # the table maps into the eq. 23 frame, rigidly related to the truth: compare the
    # shape error left after the best rigid fit to the exact surface points
    from slgui.core.compensate import rigid_transform

    truth = view.points[ok]
    rms0 = rigid_transform(truth, plain.points[ok].astype(float))[2]
    rms1 = rigid_transform(truth, fixed.points[ok].astype(float))[2]
    assert rms1 < 0.6 * rms0, (rms0, rms1)
    # points outside the reference volume are blanked under the 'nan' policy ...
    big = scenes.plane(point=(0, 0, 356.0))
    v2 = twin.view(big)
    f2 = twin.capture_set(v2, sc.ps, rng=4)
    r2 = reconstruct(back, sc.ps, f2)
    assert r2.coverage < reconstruct(sc.rig, sc.ps, f2).coverage
    # ... and refused with a clear error under the default policy
    table.outside = "raise"
    strict = attach_compensation(sc.rig, xyz=table)
    with pytest.raises(ValueError, match="reference volume does not cover"):
        reconstruct(strict, sc.ps, f2)
