"""The main window joins the panels: an applied intensity LUT pre-distorts the scan's
patterns, and a calibration saved by the wizard becomes the connected rig's."""
import numpy as np
import pytest

from slgui.core.patterns import IntensityLUT
from slgui.io.rigfile import save_rig


def test_applied_lut_reaches_the_scan_patterns(window, qtbot):
    panel = window.optional.get("intensity")
    assert panel is not None, window.optional_errors
    lut = IntensityLUT(kind="gamma", gamma=2.2, lo=20, hi=230)
    panel.lutApplied.emit(lut)
    ps = window.scan_panel.build_patterns()
    assert ps.lut == lut.to_dict()
    assert "gamma 2.20" in window.scan_panel.lut_label.text()
    window.scan_panel.set_lut(None)
    assert window.scan_panel.build_patterns().lut is None


def test_saved_calibration_is_put_into_use(window, qtbot, tmp_path):
    rig = window.bridge.rig
    moved = rig.with_(T=rig.T + np.array([0.5, 0.0, 0.0]))
    path = tmp_path / "rig.json"
    save_rig(moved, path, name="wizard")
    assert window.use_rig_file(path)
    qtbot.waitUntil(lambda: np.allclose(window.bridge.rig.T, moved.T), timeout=10000)
    # a calibration for another projector is refused and reported, the rig stays
    other = moved.with_(projector=moved.projector.with_(width=800, height=600))
    bad = tmp_path / "bad.json"
    save_rig(other, bad)
    with qtbot.waitSignal(window.bridge.error, timeout=10000) as sig:
        assert window.use_rig_file(bad)
    assert sig.args[0] == "calibration" and "projector" in sig.args[1]
    assert np.allclose(window.bridge.rig.T, moved.T)
    assert not window.use_rig_file(tmp_path / "missing.json")
