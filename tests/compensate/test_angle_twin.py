"""Optimal fringe angle (eq. 19) on the twin with the thesis' 9 degree epipolar tilt."""
import numpy as np
import pytest

from slgui.cli.cmd_compensate import angle_experiment
from slgui.cli.twin_runs import TwinScanner, make_twin, rolled_projector
from slgui.sim import scenes


def test_optimal_angle_and_table6_ordering():
    # linearised projector (the thesis' intensity calibration, 3.2.1)
    twin = rolled_projector(make_twin("macro", camera="160x120", gamma=1.0), 9.0)
    sxy = TwinScanner(twin, "multifreq-xy")
    block = scenes.square_block(center=(0, 0, 356.0), size=30.0, height=5.0)
    plane = scenes.plane(point=(0, 0, 356.0))
    r = angle_experiment(sxy, block, plane,
                         lambda a: TwinScanner(twin, "thesis", {"angle_deg": a}))
    fa = r["angle"]
    # ground truth: the epipolar lines run 9 deg off the projector rows
    assert fa.pattern_angle_deg == pytest.approx(9.0, abs=0.5)
    assert fa.thesis_angle_deg == pytest.approx(81.0, abs=0.5)          # thesis: 81 deg
    assert abs(fa.thesis_pessimal_deg + 9.0) < 0.5                       # thesis: -8 deg
    rows = {x["label"]: x for x in r["rows"]}
    assert rows["optimal"]["sensitivity"] == pytest.approx(1.0, abs=1e-3)
    assert rows["pessimal"]["sensitivity"] < 0.01
    # as in Table 6: vertical and optimal fringes measure the block (vertical keeps
    # cos 9 deg of the sensitivity), pessimal fringes do not (depth undetermined)
    assert rows["vertical"]["sensitivity"] == pytest.approx(np.cos(np.radians(9.0)), abs=0.005)
    assert rows["optimal"]["error_pct"] < 1.0 and rows["vertical"]["error_pct"] < 1.0
    assert rows["pessimal"]["error_pct"] > 50.0                          # thesis: 95 %
    assert rows["pessimal"]["std_mm"] > 5 * rows["optimal"]["std_mm"]
