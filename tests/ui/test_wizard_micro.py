"""Calibration wizard, micro path, on the micro twin: stage + focus check -> dot-grid z
sweep with focus stacks -> microscope model -> verify -> saved rig file."""
from __future__ import annotations

import dataclasses

import pytest

from slgui.io.rigfile import load_rig
from slgui.ui.bridge import EngineBridge
from slgui.ui.wizard import MICRO_PAGES, CalibrationWizard, Page



def _twin_profile(kind: str, camera, projector=(256, 192), **params):
    """A bundled twin profile shrunk for fast tests (same optics, fewer pixels)."""
    from slgui.io.profiles import load_profile

    prof = load_profile(f"{kind}-twin")
    tw = dict(prof.twin)
    tw.pop("camera", None)
    tw["params"] = dict(tw.get("params", {}), camera=list(camera), projector=list(projector),
                        **params)
    return dataclasses.replace(prof, twin=tw)


@pytest.fixture
def micro_bridge(qtbot):
    b = EngineBridge()
    with qtbot.waitSignal(b.connectedChanged, timeout=20000):
        assert b.connect_profile(_twin_profile("micro", (256, 256)))
    yield b
    b.shutdown()


def _idle(qtbot, page, timeout=120000):
    qtbot.waitUntil(lambda: not page.busy, timeout=timeout)


def test_full_micro_run_to_a_saved_rig_file(qtbot, micro_bridge, tmp_path):
    w = CalibrationWizard(micro_bridge)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    assert w.state.path == "micro" and w.page_for(Page.START).micro.isChecked()
    w.next()
    assert w.currentId() == Page.MICRO_CHECK
    chk = w.page_for(Page.MICRO_CHECK)
    _idle(qtbot, chk)                                  # twin: the dot grid goes in
    chk.stage_to.setValue(0.05)
    assert chk.move_stage()
    _idle(qtbot, chk)
    assert micro_bridge.devices.stage.position == pytest.approx(0.05, abs=1e-4)
    chk.stage_to.setValue(0.0)
    assert chk.move_stage()
    _idle(qtbot, chk)
    assert not w.button(w.WizardButton.NextButton).isEnabled()   # focus not found yet
    chk.centre.setValue(0.004)                          # off focus on purpose
    assert chk.sweep()
    qtbot.waitUntil(lambda: chk.measured, timeout=60000)
    assert w.state.focus0 == pytest.approx(0.0, abs=0.002)        # the twin's focal plane
    assert chk.curve.getData()[0].size == 9
    w.next()
    sweep = w.page_for(Page.MICRO_SWEEP)
    sweep.positions.setValue(4)
    sweep.levels.setValue(3)
    assert sweep.sweep()
    _idle(qtbot, sweep)
    vol = w.state.reference
    assert vol is not None, sweep.banner.text()
    assert vol.table.n_planes == 4 and vol.table.n >= 4 * 14
    assert sweep.table.rowCount() == 4
    w.next()
    solve = w.page_for(Page.MICRO_SOLVE)               # solves on entry
    qtbot.waitUntil(lambda: w.state.micro is not None or solve.banner.kind == "error",
                    timeout=60000)
    cal = w.state.micro
    assert cal is not None, solve.banner.text()
    assert cal.camera_rms < 0.2 and cal.projector_rms < 0.2
    assert cal.camera.M == pytest.approx(20.5, rel=0.02)          # thesis: 20.5 X
    assert cal.projector.M == pytest.approx(16.6, rel=0.02)       # thesis: 16.6 X
    w.next()
    ver = w.page_for(Page.MICRO_VERIFY)
    assert ver.scan()
    qtbot.waitUntil(lambda: w.state.verify is not None or ver.banner.kind == "error",
                    timeout=60000)
    assert w.state.verify["rms_mm"] < 0.002, ver.banner.text()    # µm level on the twin
    w.next()
    save = w.page_for(Page.SAVE)
    path = tmp_path / "micro-rig.json"
    save.path.setText(str(tmp_path / "micro-rig"))                # .json is added
    assert save.save()
    rig = load_rig(path)
    assert rig.extra["microscope"]["planes"] == 4
    assert rig.extra["calibration"]["wizard"]["path"] == "micro"
    assert rig.extra["calibration"]["verify"]["target"] == "plane"


def test_micro_sweep_refuses_positions_outside_the_stage(qtbot, micro_bridge):
    w = CalibrationWizard(micro_bridge)
    qtbot.addWidget(w)
    w.show()
    sweep = w.page_for(Page.MICRO_SWEEP)
    sweep.initializePage()
    sweep.positions.setValue(200)                      # 2 mm of travel on a +-0.5 mm stage
    assert not sweep.sweep()
    assert sweep.banner.kind == "error" and "stage limits" in sweep.banner.text()
    assert [int(p) for p in MICRO_PAGES] == [0, 7, 8, 9, 10, 6]
