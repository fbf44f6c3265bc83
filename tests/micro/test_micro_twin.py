"""The micro system end to end on the micro digital twin (thesis 6.2-6.3): stage-moved
dot-grid calibration checked against the twin's true rig, then the three experiments.
Figures are printed next to the thesis' hardware values."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.cli.cmd_micro import TwinStackSource, _decode_options, _pattern_set
from slgui.core.calibration.dotgrid import DotNotFoundError
from slgui.core.micro import collect_reference, focus_offsets, fuse_and_decode, microscope_from_rig
from slgui.core.micro.experiments import (THESIS, coin_experiment, dot_xy_experiment,
                                          plane_experiment)
from slgui.core.rig import rotation_angle_deg
from slgui.io.rigfile import load_rig
from slgui.sim import scenes

OFFS = focus_offsets(3, 0.004)


@pytest.fixture(scope="module")
def rig(micro_rig_file):
    return load_rig(micro_rig_file)


def test_calibration_matches_the_twin(rig, micro_twin):
    cam, proj = microscope_from_rig(rig)
    mic = rig.extra["microscope"]
    true = micro_twin.rig.extra["microscope"]
    print(f"\ncamera M {cam.M:.4f} (twin {true['camera']['M']}), projector M {proj.M:.4f} "
          f"(twin {true['projector']['M']}); rms camera {mic['rms_px']['camera']:.4f} px, "
          f"projector {mic['rms_px']['projector']:.4f} px; {mic['reference_points']} points")
    assert cam.M == pytest.approx(true["camera"]["M"], rel=0.01)
    assert proj.M == pytest.approx(true["projector"]["M"], rel=0.01)
    assert mic["rms_px"]["camera"] < 0.1 and mic["rms_px"]["projector"] < 0.15
    assert mic["reference_points"] >= 14 * 20 and mic["planes"] == 20
    # the stage axis was refined, not assumed: it matches the twin's tilted axis (grid
    # frame; the twin's grid is square to the camera, so its frame is the camera's)
    grid_R = scenes.make("dot-grid", micro=True).truth("board_pose")[0]
    b = grid_R.T @ np.asarray(micro_twin.stage_axis)
    a = np.asarray(mic["stage_axis_grid"])
    ang = np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
    print(f"stage axis error {ang:.3f} deg (the axis is {np.degrees(np.arccos(b[2])):.3f} deg "
          f"off the grid normal)")
    assert ang < 0.05
    # the principal point prior keeps the camera frame physical: it is the twin's to ~1 deg
    assert rotation_angle_deg(cam.R, grid_R.T) < 1.0
    # camera -> projector geometry (frame-free figures) close to the true rig
    print(f"baseline {rig.baseline_mm:.4f} mm (twin {micro_twin.rig.baseline_mm:.4f}); "
          f"camera-projector angle {rotation_angle_deg(np.eye(3), rig.R):.3f} deg "
          f"(twin {rotation_angle_deg(np.eye(3), micro_twin.rig.R):.3f})")
    # distances along the narrow-field axes (f vs t_z) are the weakest figures: a few %
    assert rig.baseline_mm == pytest.approx(micro_twin.rig.baseline_mm, rel=0.05)
    assert rotation_angle_deg(np.eye(3), rig.R) == pytest.approx(
        rotation_angle_deg(np.eye(3), micro_twin.rig.R), abs=0.2)


def test_plane_z_error_is_within_a_micron(rig, micro_twin):
    src = TwinStackSource(micro_twin, scenes.make("dot-grid", micro=True))
    tab = plane_experiment(src, rig, _pattern_set("multifreq", micro_twin), [0.0, 0.1, 0.2],
                           OFFS, _decode_options(micro_twin))
    print("\n" + tab.format())
    assert tab.summary["mean_rms_z_um"] <= 1.0
    assert (tab.column("rms_z_um") <= 1.0).all()
    assert (tab.column("points") > 0.5 * 160 * 160).all()
    assert tab.summary["thesis_mean_rms_z_um"] == THESIS["plane_mean_rms_um"]


def test_fusion_is_needed_with_a_tilted_focal_plane(rig, micro_twin):
    """With the 2 deg tilted focal plane no single focus level has the whole field sharp;
    the fused stack measures better than its middle level alone."""
    src = TwinStackSource(micro_twin, scenes.make("dot-grid", micro=True))
    ps = _pattern_set("multifreq", micro_twin)
    opts = _decode_options(micro_twin)
    fused = plane_experiment(src, rig, ps, [0.05], focus_offsets(5, 0.004), opts)
    single = plane_experiment(src, rig, ps, [0.05], [0.0], opts)
    print(f"\nz RMS single level {single.rows[0][2]:.3f} um, fused 5 levels {fused.rows[0][2]:.3f} um")
    assert fused.rows[0][2] < single.rows[0][2]


def test_dot_grid_xy_error(rig, micro_twin):
    src = TwinStackSource(micro_twin, scenes.make("dot-grid", micro=True))
    tab = dot_xy_experiment(src, rig, _pattern_set("multifreq-xy", micro_twin), [0.0, 0.19],
                            OFFS, _decode_options(micro_twin))
    print("\n" + tab.format())
    assert tab.summary["mean_rms_x_um"] < 0.5 and tab.summary["mean_rms_y_um"] < 0.5
    assert (tab.column("dots") >= 9).all()


def test_coin_segments_register_and_merge(rig, micro_twin):
    grid = scenes.make("dot-grid", micro=True)
    src = TwinStackSource(micro_twin, scenes.make("coin", micro=True), world_pose=grid.truth("board_pose"))
    tab = coin_experiment(src, rig, _pattern_set("multifreq", micro_twin), offsets=OFFS,
                          options=_decode_options(micro_twin))
    print("\n" + tab.format())
    assert len(tab.rows) == 3
    # told the moves to +-30 um; camera pixels are 3.4 um at this reduced resolution
    assert tab.summary["max_reg_err_um"] < 4.0
    assert tab.summary["merged_rms_z_um"] < 2.0
    assert tab.summary["merged_points"] == sum(r[-1] for r in tab.rows)
    # the three segments extend the measured area along y
    W = tab.extras["world"]
    assert np.ptp(W[:, 1]) > 2.0 * np.ptp(W[:, 0]) * 0.9


def test_no_dots_in_view_is_a_clear_error(micro_twin):
    src = TwinStackSource(micro_twin, scenes.make("plane", micro=True))
    ps = _pattern_set("multifreq-xy", micro_twin)
    with pytest.raises(DotNotFoundError, match="stage position 0.0000 mm"):
        collect_reference(src, ps, [0.0, 0.01], [0.0], options=_decode_options(micro_twin))
    with pytest.raises(ValueError, match="both projector axes"):
        collect_reference(src, _pattern_set("multifreq", micro_twin), [0.0, 0.01], [0.0])
    stack = src.capture_stack(_pattern_set("multifreq", micro_twin), 0.0, [0.0, 0.004])
    scan = fuse_and_decode(stack, _pattern_set("multifreq", micro_twin), _decode_options(micro_twin))
    assert scan.selection is not None and scan.corr.coverage > 0.5
