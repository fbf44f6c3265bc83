"""Pose guidance, wizard state and verification helpers (Qt-free parts of the wizard)."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.calibration import BoardSpec, CalibrationSession
from slgui.core.patterns import IntensityLUT
from slgui.sim import TwinRig, scenes
from slgui.ui.wizard.guidance import advice, region_name
from slgui.ui.wizard.state import WizardState
from slgui.ui.wizard.verify_model import parse_heights, step_names


def test_region_name_points_at_the_emptiest_part():
    c = np.ones((6, 8))
    c[:2, :3] = 0
    assert region_name(c) == "top-left"
    c = np.ones((6, 8))
    c[4:, 3:5] = 0
    assert region_name(c) == "bottom"


def _session_with(poses_xy, size=(320, 240)):
    board = BoardSpec.parse("checker:9x6:8")
    s = CalibrationSession(board, camera_size=size)
    obj = board.object_points()
    for k, (x0, y0, scale) in enumerate(poses_xy):
        pts = obj[:, :2] * scale + [x0, y0]
        img = np.zeros(size[::-1], np.uint8)
        from slgui.core.calibration.detect import Detection

        det = Detection(board=board, ids=np.arange(board.n_points), points=pts, image_size=size)
        from slgui.core.calibration.session import PoseRecord

        s._append(PoseRecord(f"p{k}", det, None, "image"))
        del img
    return s


def test_advice_asks_for_poses_then_for_coverage():
    s = _session_with([(20, 20, 1.5)])
    tips = advice(s)
    assert "capture at least 2 more" in tips[0]
    assert any("camera image" in t and "bottom-right" in t for t in tips)
    s = _session_with([(20, 20, 1.5), (200, 20, 1.5), (20, 160, 1.5), (200, 160, 1.5)])
    tips = advice(s)
    assert tips[-1].startswith("4 poses: enough to solve")
    assert not any("capture at least" in t for t in tips)


def test_state_patterns_lut_and_unsaved():
    st = WizardState(projector_size=(256, 192))
    ps = st.pattern_set()
    assert ps.preset == "multifreq-xy" and {c.name for c in ps.channels} >= {"u", "v"}
    st.lut = IntensityLUT(kind="gamma", gamma=2.2)
    assert st.pattern_set().lut == st.lut.to_dict()
    st.use_lut = False
    assert st.pattern_set().lut is None
    s = st.new_session("checker:7x5:10")
    assert st.session is s and str(s.board) == "checker:7x5:10"
    assert not st.unsaved and st.rig() is None
    with pytest.raises(ValueError, match="projector size"):
        WizardState().pattern_set()


def test_step_height_parsing():
    assert parse_heights("1, 2.5;5") == (1.0, 2.5, 5.0)
    assert step_names((1.0, 2.5)) == {"step_1": 1.0, "step_2.5": 2.5}
    for bad in ("", "1, x", "0, 1"):
        with pytest.raises(ValueError):
            parse_heights(bad)


def test_twin_board_keeps_every_pose_in_view():
    from slgui.ui.wizard.twin_board import TwinBoard

    tw = TwinRig.macro(camera=(320, 240), projector=(256, 192))

    class Bench:
        rig = tw.rig

        def set_scene(self, sc):
            self.scene = sc

        def view(self):
            return None

    board = BoardSpec.parse("checker:9x6:8")
    tb = TwinBoard(Bench(), board, n=12)
    assert len(tb.poses) == 12
    for R, t in tb.poses:
        X = board.object_points() @ np.asarray(R).T + t
        px = tw.rig.camera.project(X)
        assert (px >= 0).all() and (px[:, 0] < 320).all() and (px[:, 1] < 240).all()
    assert tb.place() == 0 and tb.place() == 1
    with pytest.raises(ValueError, match="does not fit"):
        TwinBoard(Bench(), BoardSpec.parse("checker:9x6:40"))
    with pytest.raises(ValueError, match="no charuco board"):
        TwinBoard(Bench(), BoardSpec.parse("charuco:5x7:10:7:DICT_4X4_50"))
    assert scenes.STANDOFF_MM > 0
