"""3D viewer: colour modes, references, decimation budget, picking (through VTK's own
right-click picker and by pixel), distance between two picks, section profile plot."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.patterns import make_preset
from slgui.core.pipeline import reconstruct
from slgui.sim import TwinRig, scenes
from slgui.ui.measurement import Measurement
from slgui.ui.viewer3d import PointCloudViewer, default_budget


@pytest.fixture(scope="module")
def sphere_measurement():
    twin = TwinRig.macro(camera=(200, 150), projector=(320, 240))
    ps = make_preset("multifreq", 320, 240)
    frames = twin.capture_set(twin.view(scenes.make("sphere")), ps, rng=np.random.default_rng(3))
    return Measurement(scan=reconstruct(twin.rig, ps, frames), patterns=ps, rig=twin.rig,
                       frames=frames, settings={"preset": "multifreq"})


@pytest.fixture
def viewer(qtbot, sphere_measurement):
    v = PointCloudViewer()
    qtbot.addWidget(v)
    v.resize(900, 600)
    v.show()
    qtbot.waitExposed(v)
    with qtbot.waitSignal(v.drawn, timeout=30000):
        v.set_measurement(sphere_measurement)
    yield v
    v.close_viewer()


def _scalars(v):
    return np.asarray(v._actor.mapper.dataset.point_data["values"])


def test_colour_modes_and_scalar_bar(viewer, qtbot):
    h = _scalars(viewer)
    assert len(h) == len(viewer.display) and np.isfinite(h).all()
    for mode in ("depth", "texture", "quality", "height"):
        with qtbot.waitSignal(viewer.drawn, timeout=30000):
            viewer.set_color_mode(mode)
        vals = _scalars(viewer)
        expect = viewer.data.scalars(mode, viewer.display.rows, viewer.display.cols)
        np.testing.assert_allclose(vals, expect, rtol=1e-6)
        assert viewer.plotter.scalar_bars, mode


def test_error_colours_need_and_get_a_reference(viewer, qtbot):
    with qtbot.waitSignal(viewer.drawn, timeout=30000):
        viewer.set_color_mode("error")            # no reference yet: a plane is fitted
    assert viewer.ref_combo.currentData() == "plane"
    e = _scalars(viewer)
    assert np.nanmax(np.abs(e)) > 1.0            # a sphere is far from a plane
    with qtbot.waitSignal(viewer.drawn, timeout=30000):
        assert viewer.set_reference("sphere")
    e2 = _scalars(viewer)
    assert np.nanmedian(np.abs(e2)) < np.nanmedian(np.abs(e))
    with qtbot.waitSignal(viewer.drawn, timeout=30000):
        viewer.set_reference("none")
    assert viewer.color_combo.currentData() == "height"


def test_reference_errors_are_reported(viewer, qtbot, tmp_path):
    with qtbot.waitSignal(viewer.errorOccurred, timeout=30000) as sig:
        viewer.set_reference("file", tmp_path / "missing.ply")
    assert "reference" in sig.args[0]
    with qtbot.waitSignal(viewer.errorOccurred, timeout=30000) as sig:
        viewer.set_reference("truth")             # no twin behind a standalone viewer
    assert "ground truth" in sig.args[0]
    assert viewer.ref_combo.currentData() == "none"


def test_display_budget_decimates_but_measures_full_resolution(viewer, qtbot):
    i = viewer.budget_combo.findData(100_000)
    with qtbot.waitSignal(viewer.drawn, timeout=30000):
        viewer.budget_combo.setCurrentIndex(i)
    full = len(viewer.display)
    viewer.budget_combo.setItemData(i, 2000)      # a tiny budget for this test
    with qtbot.waitSignal(viewer.drawn, timeout=30000):
        viewer.refresh()
    assert viewer.display.stride > 1 and len(viewer.display) < full / 3
    assert "1 pixel in" in viewer.info.text()
    p = viewer.pick_index(10)
    r, c = viewer.picks[-1]
    np.testing.assert_allclose(p, viewer.data.points[r, c])
    assert default_budget("llvmpipe (LLVM 15.0.6, 256 bits)") < default_budget("NVIDIA RTX A2000")


def _display_xy(viewer, world):
    import vtk

    c = vtk.vtkCoordinate()
    c.SetCoordinateSystemToWorld()
    c.SetValue(*map(float, world))
    x, y = c.GetComputedDisplayValue(viewer.plotter.renderer)
    return int(x), int(y)


def test_right_click_picks_through_vtk(viewer, qtbot):
    viewer.mode_combo.setCurrentIndex(viewer.mode_combo.findData("pick"))
    dec = viewer.display
    k = len(dec) // 2
    x, y = _display_xy(viewer, dec.points[k])
    with qtbot.waitSignal(viewer.picked, timeout=5000) as sig:
        viewer.plotter.iren._mouse_right_button_press(x, y)
        viewer.plotter.iren._mouse_right_button_release()
    picked = sig.args[0]
    assert np.linalg.norm(picked - dec.points[k]) < 3.0   # a neighbouring point at worst
    assert viewer.pick_table.topLevelItemCount() == 1
    assert viewer.pick_table.topLevelItem(0).text(1) == f"{picked[0]:.4f}"


def test_distance_between_two_picks(viewer):
    viewer.mode_combo.setCurrentIndex(viewer.mode_combo.findData("distance"))
    d = viewer.data
    rows, cols = np.nonzero(d.valid)
    a, b = (rows[0], cols[0]), (rows[-1], cols[-1])
    viewer.pick_pixel(*a)
    viewer.pick_pixel(*b)
    expect = float(np.linalg.norm(d.points[b] - d.points[a]))
    assert viewer.last_distance == pytest.approx(expect)
    assert f"{expect:.4f} mm" in viewer.measure_label.text()
    viewer.pick_pixel(*a)                          # a third pick starts a new pair
    assert len(viewer.picks) == 1 and viewer.last_distance is None


def test_section_profile_plot(viewer):
    viewer.mode_combo.setCurrentIndex(viewer.mode_combo.findData("section"))
    d = viewer.data
    h, w = d.shape
    cols = np.nonzero(d.valid[h // 2])[0]
    viewer.pick_pixel(h // 2, int(cols[0]))
    viewer.pick_pixel(h // 2, int(cols[-1]))
    prof = viewer.section.profile
    assert prof is not None and prof.quantity == "height"
    x, y = viewer.section.curve.getData()
    assert len(x) == len(prof.distance) and np.nanmax(y) - np.nanmin(y) > 5.0   # the sphere's cap
    assert "Section" in viewer.section.caption.text()
    viewer.clear_picks()
    assert viewer.section.profile is None and not viewer.picks


def test_snapshot_for_reports(viewer):
    img = viewer.snapshot()
    assert img.ndim == 3 and img.shape[2] == 3 and img.std() > 5    # not a blank frame
