"""System design panel: Table 1 -> Table 2 (eqs 8-16), microscope eqs 27/32-34,
camera selection eqs 28-31, bad inputs shown in the banner."""
from __future__ import annotations

import pytest
from PySide6.QtCore import Qt

from slgui.core.design import THESIS_TABLE2
from slgui.ui.diagnostics import DesignPanel
from slgui.ui.diagnostics.design_layout import OUTPUT_ROWS


@pytest.fixture
def panel(qtbot):
    p = DesignPanel()
    qtbot.addWidget(p)
    p.resize(1100, 700)
    p.show()
    return p


def _cell(view, key, col):
    row = [r[0] for r in OUTPUT_ROWS].index(key)
    return view.table.item(row, col)


def test_table2_outputs_from_table1_inputs(qtbot, panel):
    v = panel.triangulation
    assert v.matches == (6, 6)
    c = v.config
    assert c.camera.dof_mm == pytest.approx(THESIS_TABLE2["camera_dof"], abs=0.05)
    assert c.projector.fov_h_mm == pytest.approx(THESIS_TABLE2["projector_fov"][0], abs=1.0)
    assert _cell(v, "dof", 2).text() == "30.3 mm" and _cell(v, "dof", 3).text() == "19.9 mm"
    assert _cell(v, "fov_h", 2).text() == "109.5 mm"
    assert "30.3 / 19.9" in _cell(v, "dof", 4).text()
    assert v.layout_table.item(0, 2).text() == "369.8 mm"            # M, eq. 8
    # reconstructed inputs are marked
    labels = [w.text() for w in v.findChildren(type(v.volume))]
    assert "W †" in labels and "Zp" in labels
    assert "109 × 82 × 19.9 mm" in v.volume.text()


def test_changing_an_input_recomputes_and_flags_disagreement(qtbot, panel):
    v = panel.triangulation
    seen = []
    v.configured.connect(seen.append)
    v.optics["camera"]["aperture"].setValue(8.0)                      # stop down
    assert seen and seen[-1].camera.dof_mm > 50
    assert v.matches == (5, 6)
    assert _cell(v, "dof", 2).background().color().name() == "#fbe3e0"
    assert "thesis Table 2: 30.3" in _cell(v, "dof", 2).toolTip()
    v.reset()
    assert v.matches == (6, 6)
    v.alpha.setValue(0.5)                                             # far beyond hyperfocal
    assert panel.banner.kind == "error" and "hyperfocal" in panel.banner.text()
    assert not v.table.isEnabled()
    v.reset_button.click()
    assert panel.banner.text() == "" and v.table.isEnabled()


def test_microscope_formulas_reproduce_the_thesis(qtbot, panel):
    m = panel.microscope
    r = m.results
    assert r["m_p"] == pytest.approx(16.6, abs=0.05) and r["axis"] == "v"
    assert r["label_um"] == pytest.approx(0.65, abs=0.005)
    assert r["coc_um"] == pytest.approx(0.536, abs=0.001)
    assert r["m_c"] == pytest.approx(20.5, abs=0.05)
    assert r["m_rev"] == pytest.approx(1.6, abs=0.01) and r["f_b"] == pytest.approx(22.5)
    assert "16.6 ×" in m.out27.text() and "(thesis 16.6)" in m.out27.text()
    m.na.setValue(0.84)                                               # twice the NA
    assert m.results["coc_um"] == pytest.approx(0.268, abs=0.001)
    m.target.setValue(1.8)
    assert m.results["f_b"] == pytest.approx(25.0)
    m.reset_button.click()
    assert m.results["coc_um"] == pytest.approx(0.536, abs=0.001)


def test_camera_selection_ranks_candidates(qtbot, panel):
    cs = panel.cameras
    e = cs.ranked[0]
    assert e.name.startswith("Adimec")
    assert e.eps_max == pytest.approx(13 / (13487 / 256))
    assert cs.out.item(0, 5).text() == f"{100 * e.eps_max_lambda:.1f} %"
    cs.specs.setCurrentCell(0, 0)
    cs.add_camera()
    assert cs.specs.rowCount() == 2
    cs.specs.item(1, 3).setText("3")                                  # a quieter camera
    assert [x.name for x in cs.ranked] == ["camera 2", e.name]
    assert cs.out.item(0, 1).text() == "camera 2"
    cs.specs.item(1, 1).setText("lots")
    assert panel.banner.kind == "error" and "must hold a number" in panel.banner.text()
    cs.specs.item(1, 1).setText("2")                                  # full well < noise
    assert "full well" in panel.banner.text()
    cs.specs.setCurrentCell(1, 0)
    cs.remove_camera()
    assert cs.specs.rowCount() == 1 and panel.banner.text() == ""


def test_tab_shortcuts(qtbot, panel):
    with qtbot.waitActive(panel, timeout=5000):
        panel.activateWindow()
    panel.tabs.setFocus()
    qtbot.keyClick(panel.tabs, Qt.Key.Key_3, Qt.KeyboardModifier.AltModifier)
    assert panel.tabs.currentIndex() == 2
    qtbot.keyClick(panel.tabs, Qt.Key.Key_2, Qt.KeyboardModifier.AltModifier)
    assert panel.tabs.currentIndex() == 1
