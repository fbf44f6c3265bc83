"""Calibration wizard, macro path, on the twin: rig check -> LUT -> board poses (live
detection, coverage, guidance) -> solve (drop views) -> verify -> saved rig file; Back
keeps state, closing with an unsaved calibration asks."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication, QMessageBox

from slgui.io.rigfile import load_rig
from slgui.sim import scenes
from slgui.ui.bridge import EngineBridge
from slgui.ui.wizard import MACRO_PAGES, CalibrationWizard, Page



def _twin_profile(kind: str, camera, projector=(256, 192), **params):
    """A bundled twin profile shrunk for fast tests (same optics, fewer pixels)."""
    from slgui.io.profiles import load_profile

    prof = load_profile(f"{kind}-twin")
    tw = dict(prof.twin)
    tw.pop("camera", None)
    tw["params"] = dict(tw.get("params", {}), camera=list(camera), projector=list(projector),
                        **params)
    return dataclasses.replace(prof, twin=tw)


def _profile():
    # 320x240 and 2x supersampling: corners good enough for a 0.1 % focal length
    return _twin_profile("macro", (320, 240), supersample=2)


@pytest.fixture
def cal_bridge(qtbot):
    b = EngineBridge()
    with qtbot.waitSignal(b.connectedChanged, timeout=20000):
        assert b.connect_profile(_profile())
    yield b
    b.shutdown()


@pytest.fixture
def wizard(qtbot, cal_bridge):
    w = CalibrationWizard(cal_bridge)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    return w


def _idle(qtbot, page, timeout=60000):
    qtbot.waitUntil(lambda: not page.busy, timeout=timeout)


def _answer(button):
    """Click ``button`` of the next modal question box (returns a list that records it)."""
    seen = []

    def click():
        box = QApplication.activeModalWidget()
        if isinstance(box, QMessageBox):
            seen.append(box.text())
            box.button(button).click()
        else:
            QTimer.singleShot(50, click)
    QTimer.singleShot(50, click)
    return seen


def _to_poses(qtbot, w):
    w.next()
    rig = w.page_for(Page.RIG)
    assert w.currentId() == Page.RIG and not w.button(w.WizardButton.NextButton).isEnabled()
    assert rig.check()
    qtbot.waitUntil(lambda: rig.result is not None, timeout=30000)
    assert rig.banner.kind == "ok", rig.banner.text()
    w.next()
    assert w.currentId() == Page.LUT
    return rig


def _capture(qtbot, poses, n):
    for _ in range(n):
        assert poses.capture()
        qtbot.waitUntil(lambda: poses.busy, timeout=2000)
        _idle(qtbot, poses)
        assert poses.last_error is None, poses.last_error


def test_full_macro_run_to_a_saved_rig_file(qtbot, wizard, cal_bridge, tmp_path):
    w = wizard
    assert w.currentId() == Page.START and w.state.path == "macro"
    _to_poses(qtbot, w)
    lut = w.page_for(Page.LUT)
    _idle(qtbot, lut)                                  # twin: a white plane goes in
    lut.panel.step.setValue(5)
    lut.panel.roi.setValue(60)
    assert lut.panel.measure()
    qtbot.waitUntil(lambda: lut.panel.state.lut is not None, timeout=60000)
    _idle(qtbot, lut)
    w.next()
    assert w.currentId() == Page.POSES and w.state.lut is lut.panel.state.lut
    poses = w.page_for(Page.POSES)
    assert w.state.session.pattern_set.lut == w.state.lut.to_dict()   # LUT pre-distorts
    assert not w.button(w.WizardButton.NextButton).isEnabled()
    _capture(qtbot, poses, 2)
    assert "at least 1 more" in poses.guide.text()
    _capture(qtbot, poses, 3)
    s = w.state.session
    assert len(s.poses) == 5 and all(p.n_camera == 54 and p.n_projector == 54 for p in s.poses)
    assert poses.table.rowCount() == 5
    cov = s.coverage()
    assert cov["camera"].cell_fraction > 0.4 and cov["projector"].cell_fraction > 0.3
    assert len(poses.coverage.camera.scatters) == 5
    assert "enough to solve" in poses.guide.text()
    assert w.button(w.WizardButton.NextButton).isEnabled()
    w.next()
    solve = w.page_for(Page.SOLVE)                     # solves on entry
    qtbot.waitUntil(lambda: w.state.result is not None, timeout=60000)
    res = w.state.result
    truth = cal_bridge.bench.rig
    assert res.stereo_rms < 0.15
    assert solve.truth["camera_f_pct"] == pytest.approx(0.0, abs=0.5)
    assert solve.truth["projector_f_pct"] == pytest.approx(0.0, abs=0.5)
    assert solve.truth["T_mm"] < 0.5
    assert len(solve._bars) == 2 and "stereo RMS" in solve.summary.text()
    w.next()
    ver = w.page_for(Page.VERIFY)
    assert ver.scan()
    qtbot.waitUntil(lambda: w.state.verify is not None or ver.banner.kind == "error",
                    timeout=60000)
    v = w.state.verify
    assert v["target"] == "plane" and v["points"] > 20000
    assert v["rms_mm"] < 0.3                           # twin noise floor ~0.14 mm here
    assert "RMS" in ver.result_label.text()
    w.next()
    assert w.currentId() == Page.SAVE
    save = w.page_for(Page.SAVE)
    assert not w.button(w.WizardButton.FinishButton).isEnabled()   # not saved yet
    path = tmp_path / "rig.json"
    save.path.setText(str(path))
    saved = []
    w.rigSaved.connect(saved.append)
    assert save.save()
    assert saved == [str(path)] and not w.state.unsaved
    rig = load_rig(path)
    assert rig.camera.fx == pytest.approx(truth.camera.fx, rel=5e-3)
    assert rig.projector.fx == pytest.approx(truth.projector.fx, rel=5e-3)
    assert np.linalg.norm(rig.T - truth.T) < 0.5
    meta = rig.extra["calibration"]
    assert meta["n_poses"] == 5 and meta["wizard"]["path"] == "macro"
    assert meta["verify"]["target"] == "plane" and "_map" not in meta["verify"]
    assert rig.extra["intensity_lut"]["kind"] == "table"
    assert w.button(w.WizardButton.FinishButton).isEnabled()
    w.button(w.WizardButton.FinishButton).click()      # saved: closes without asking
    qtbot.waitUntil(lambda: not w.isVisible(), timeout=5000)


def test_back_keeps_state_drop_views_and_close_asks(qtbot, wizard, cal_bridge):
    w = wizard
    _to_poses(qtbot, w)
    w.next()                                           # skip the LUT
    assert w.state.lut is None
    poses = w.page_for(Page.POSES)
    _capture(qtbot, poses, 4)
    w.next()
    solve = w.page_for(Page.SOLVE)
    qtbot.waitUntil(lambda: w.state.result is not None, timeout=60000)
    first = w.state.result
    # drop a view: the result is stale until solved again
    solve.table.item(0, 0).setCheckState(solve.table.item(0, 0).checkState().Unchecked)
    assert w.state.result is None and not w.button(w.WizardButton.NextButton).isEnabled()
    assert solve.solve()
    qtbot.waitUntil(lambda: w.state.result is not None, timeout=60000)
    assert len(w.state.result.names) == 3 and w.state.result is not first
    # Back keeps the poses; forward again keeps the result
    w.back()
    assert w.currentId() == Page.POSES and poses.table.rowCount() == 4
    w.next()
    assert w.currentId() == Page.SOLVE and len(w.state.result.names) == 3
    # unsaved: Cancel asks; "No" keeps the wizard open, "Yes" closes it
    seen = _answer(QMessageBox.StandardButton.No)
    w.button(w.WizardButton.CancelButton).click()
    qtbot.waitUntil(lambda: bool(seen), timeout=5000)
    assert "not been saved" in seen[0] and w.isVisible()
    seen = _answer(QMessageBox.StandardButton.Yes)
    w.close()                                          # the window's close button too
    qtbot.waitUntil(lambda: not w.isVisible(), timeout=5000)
    assert seen and w.state.session is not None        # state kept for a reopen


def test_live_detection_and_a_missed_board(qtbot, wizard, cal_bridge):
    w = wizard
    _to_poses(qtbot, w)
    w.next()
    poses = w.page_for(Page.POSES)
    _idle(qtbot, poses)
    # live preview with the board found in the frames (the twin's first pose)
    cal_bridge.bench.set_scene(scenes.checkerboard(9, 6, 8.0, pose=poses.twin_board.poses[0]))
    poses.live.setChecked(True)
    qtbot.waitUntil(lambda: cal_bridge.status().previewing, timeout=10000)
    qtbot.waitUntil(lambda: poses.view_label.toPlainText() == "live: 54 corners", timeout=30000)
    assert len(poses.corners.data) == 54
    # a capture while live: preview stops for the run and comes back
    _capture(qtbot, poses, 1)
    qtbot.waitUntil(lambda: cal_bridge.status().previewing, timeout=10000)
    poses.live.setChecked(False)
    qtbot.waitUntil(lambda: not cal_bridge.status().previewing, timeout=10000)
    # the twin "operator" places nothing recognisable: the pose is refused with advice
    poses.twin_board.place = lambda index=None: cal_bridge.bench.set_scene(scenes.make("plane"))
    assert poses.capture()
    qtbot.waitUntil(lambda: poses.last_error is not None, timeout=60000)
    assert "board not found" in poses.last_error and "move the board" in poses.banner.text()
    assert len(w.state.session.poses) == 1
    # removing a pose and a new session
    poses.table.selectRow(0)
    poses.remove_selected()
    assert not w.state.session.poses
    poses.cols.setValue(8)
    assert poses.new_session()
    assert str(w.state.session.board) == "checker:8x6:8"


def test_rig_check_warns_about_saturation(qtbot, wizard, cal_bridge):
    w = wizard
    w.next()
    rig = w.page_for(Page.RIG)
    assert rig.table.rowCount() == 4 and "software trigger" in rig.table.item(0, 2).text()
    cal_bridge.engine.devices.camera.set_exposure(60000.0)
    assert rig.check()
    qtbot.waitUntil(lambda: rig.result is not None, timeout=30000)
    assert rig.result["saturated"] > 0.5
    assert rig.banner.kind == "warn" and "saturate" in rig.banner.text()


def test_pages_and_ids_for_the_screenshot_script(qtbot, wizard):
    assert [int(p) for p in MACRO_PAGES] == [0, 1, 2, 3, 4, 5, 6]
    for pid in Page:                                   # every page opens without data
        wizard.setCurrentId(int(pid))
        assert wizard.currentId() == pid and wizard.currentPage() is wizard.page_for(pid)
        assert wizard.currentPage().title()
    assert wizard.page_for(Page.SAVE).banner.kind == "error"           # nothing solved
    assert not wizard.button(wizard.WizardButton.FinishButton).isEnabled()
    qtbot.waitUntil(lambda: not wizard.busy, timeout=30000)   # (closing while busy asks)


def test_not_connected_blocks_the_start(qtbot):
    b = EngineBridge()
    try:
        w = CalibrationWizard(b)
        qtbot.addWidget(w)
        w.show()
        start = w.page_for(Page.START)
        assert not start.isComplete() and start.banner.kind == "error"
        assert "connect a rig" in start.banner.text()
        assert not w.button(w.WizardButton.NextButton).isEnabled()
    finally:
        b.shutdown()
