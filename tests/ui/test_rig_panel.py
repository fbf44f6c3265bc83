"""Rig panel: profiles, connect/disconnect, per-device status, capabilities with the
unsupported ones greyed out, twin scene, stage and focus moves."""
from __future__ import annotations

import dataclasses

from slgui.devices.capabilities import CameraCaps

from .conftest import close_window, open_window, small_profile


def _device_rows(panel):
    t = panel.tree
    return {t.topLevelItem(i).text(0): t.topLevelItem(i) for i in range(t.topLevelItemCount())}


def test_bundled_profiles_listed_with_descriptions(window):
    rp = window.rig_panel
    ids = [rp.profile_combo.itemData(i) for i in range(rp.profile_combo.count())]
    assert {"macro-twin", "micro-twin", "bench-emulated", "example-real-rig"} <= set(ids)
    rp.select_profile("micro-twin")
    assert "Micro twin" in rp.desc_label.text()
    rp.select_profile("macro-twin")


def test_devices_and_capabilities(window):
    rows = _device_rows(window.rig_panel)
    assert rows["Camera"].text(2) == "open" and "twin camera" in rows["Camera"].text(1)
    assert rows["Focus drive"].text(1) == "not fitted"          # the macro rig has no focus
    cam = rows["Camera"]
    caps = {cam.child(i).text(0): cam.child(i) for i in range(cam.childCount())}
    assert set(caps) == {f.name.replace("_", " ").lower() for f in CameraCaps if f.value}
    assert not caps["hardware trigger"].isDisabled()
    assert caps["gain"].isDisabled() and caps["gain"].text(2) == "no"   # twin: no gain control
    mp = window.rig_panel
    assert mp.stage_btn.isEnabled() and not mp.focus_btn.isEnabled()


def test_twin_scene_and_stage_move(window, qtbot):
    rp = window.rig_panel
    rp.scene_combo.setCurrentIndex(rp.scene_combo.findData("sphere"))
    rp.scene_combo.activated.emit(rp.scene_combo.currentIndex())
    assert window.bridge.bench.scene.name.lower().startswith("sphere")
    rp.stage_spin.setValue(1.5)
    rp.stage_btn.click()
    qtbot.waitUntil(lambda: abs(window.bridge.bench.stage_z - 1.5) < 1e-3, timeout=10000)


def test_disconnect_and_reconnect_other_rig(window, qtbot):
    rp = window.rig_panel
    with qtbot.waitSignal(window.bridge.connectedChanged, timeout=10000) as sig:
        assert rp.disconnect()
    assert sig.args == [False]
    assert "Disconnected" in rp.state_label.text()
    assert _device_rows(rp).keys() == {"No rig connected"}
    assert not window.a_scan.isEnabled() and not rp.disconnect_btn.isEnabled()
    micro = small_profile("micro")
    with qtbot.waitSignal(window.bridge.connectedChanged, timeout=30000):
        assert rp.connect_profile(micro)
    rows = _device_rows(rp)
    assert rows["Focus drive"].text(2) == "open"
    assert rp.focus_btn.isEnabled()
    rp.focus_spin.setValue(0.05)
    rp.focus_btn.click()
    qtbot.waitUntil(lambda: abs(window.bridge.bench.focus - 0.05) < 1e-3, timeout=10000)
    assert "micro-twin" in window.windowTitle()


def test_rig_without_stage_greys_motion(qtbot, tmp_path):
    prof = small_profile("macro")
    devices = {k: v for k, v in prof.devices.items() if k != "stage"}
    win = open_window(qtbot, tmp_path, profile=dataclasses.replace(prof, devices=devices))
    try:
        rp = win.rig_panel
        assert not rp.stage_btn.isEnabled() and not rp.focus_btn.isEnabled()
        assert "no stage" in rp.motion_box.toolTip()
        assert _device_rows(rp)["Z stage"].text(1) == "not fitted"
    finally:
        close_window(win)
