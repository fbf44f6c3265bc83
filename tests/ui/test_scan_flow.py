"""Scan -> view -> export PLY/STL -> report (HTML, PDF) -> session save/open/re-process."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.io.pointcloud import read_ply, read_stl
from slgui.io.rigfile import save_rig
from slgui.ui.measurement import ProcessOptions


@pytest.fixture
def win(scanned_window):
    return scanned_window


def run_op(qtbot, win, start, timeout=120000):
    """Start a file operation and wait for its outcome; returns (what, result) or fails
    with the operation's error message."""
    out = []
    ok = lambda w, r: out.append(("ok", w, r))        # noqa: E731
    bad = lambda w, m: out.append(("failed", w, m))   # noqa: E731
    win.files.finished.connect(ok)
    win.files.failed.connect(bad)
    try:
        assert start()
        qtbot.waitUntil(lambda: bool(out), timeout=timeout)
    finally:
        win.files.finished.disconnect(ok)
        win.files.failed.disconnect(bad)
    status, what, res = out[0]
    assert status == "ok", f"{what} failed: {res}"
    return what, res




def test_scan_becomes_a_measurement_in_every_view(win):
    m = win.measurement
    assert m.scan.count > 0.5 * m.scan.valid.size
    assert win.tabs.currentIndex() == 2                    # the 3D tab came to the front
    v = win.viewer
    assert v.data is m.cloud and len(v.display) > 0
    assert "showing" in v.info.text()
    assert f"{m.scan.count:,} points" == win.points_label.text()
    keys = [win.maps.chooser.itemData(i) for i in range(win.maps.chooser.count())]
    for k in ("coord:u", "phase:u", "modulation", "texture", "depth", "valid"):
        assert k in keys
    win.maps.show_map("phase:u")
    img = win.maps.canvas.image
    assert img.shape == m.scan.valid.shape
    assert np.nanmin(img) >= -np.pi - 1e-6 and np.nanmax(img) <= np.pi + 1e-6
    assert win.a_export.isEnabled() and win.a_report.isEnabled() and win.a_save.isEnabled()
    assert m.settings["preset"] == "multifreq" and m.settings["exposures_us"]


def test_export_ply_and_stl(win, qtbot, tmp_path):
    m = win.measurement
    what, _ = run_op(qtbot, win, lambda: win.files.export_cloud(tmp_path / "scan.ply"))
    assert what == "export"
    d = read_ply(tmp_path / "scan.ply")
    assert len(d["x"]) == m.scan.count
    np.testing.assert_allclose(d["z"], m.scan.points[m.scan.valid][:, 2], rtol=1e-6)
    run_op(qtbot, win, lambda: win.files.export_cloud(tmp_path / "scan.stl"))
    tris, normals = read_stl(tmp_path / "scan.stl")
    assert len(tris) > m.scan.count             # two triangles per grid cell, minus edges
    assert "exported" in win.statusBar().currentMessage()


def test_bad_export_name_is_reported_not_raised(win, qtbot, tmp_path):
    with qtbot.waitSignal(win.files.failed, timeout=5000) as sig:
        assert not win.files.export_cloud(tmp_path / "scan.obj")
    assert ".obj" in sig.args[1]
    assert win.message_box is not None and ".obj" in win.message_box.text()
    win.message_box.close()
    with qtbot.waitSignal(win.files.failed, timeout=30000) as sig:
        win.files.export_cloud(tmp_path / "missing-folder" / "scan.ply")
    assert "folder" in sig.args[1]
    assert not (tmp_path / "missing-folder").exists()
    win.message_box.close()


def test_report_html_and_pdf(win, qtbot, tmp_path):
    v = win.viewer
    v.mode_combo.setCurrentIndex(v.mode_combo.findData("section"))
    d = v.data
    h, w = d.shape
    cols = np.nonzero(d.valid[h // 2])[0]
    v.pick_pixel(h // 2, int(cols[1]))
    v.pick_pixel(h // 2, int(cols[-2]))
    with qtbot.waitSignal(v.drawn, timeout=30000):
        assert v.set_reference("plane")
    assert v.color_combo.currentData() == "error"
    what, paths = run_op(qtbot, win, lambda: win.export_report(tmp_path / "report.html", both=True))
    assert what == "report" and [p.name for p in paths] == ["report.html", "report.pdf"]
    html = (tmp_path / "report.html").read_text()
    for heading in ("Summary", "Rig and calibration", "Scan settings", "Maps", "Plots and tables",
                    "Section profile", "Error against the reference", "Picked points",
                    "3D view of the point cloud"):
        assert heading in html, heading
    assert html.count("data:image/png;base64") >= 6       # snapshot, geometry, maps, plots
    assert "multifreq" in html and "baseline (mm)" in html
    pdf = (tmp_path / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and len(pdf) > 20000
    with qtbot.waitSignal(v.drawn, timeout=30000):
        v.set_reference("none")
    v.clear_picks()


def test_session_save_open_reprocess(win, qtbot, tmp_path):
    m = win.measurement
    run_op(qtbot, win, lambda: win.files.save_session(tmp_path / "sess"))
    assert (tmp_path / "sess" / "session.json").is_file()
    assert (tmp_path / "sess" / "rig.json").is_file()
    _, opened = run_op(qtbot, win, lambda: win.files.open_session(tmp_path / "sess"))
    assert win.measurement is opened and opened.session_path == tmp_path / "sess"
    assert opened.scan.count == m.scan.count
    np.testing.assert_array_equal(opened.scan.valid, m.scan.valid)
    assert "session" in win.windowTitle()
    assert opened.settings["preset"] == "multifreq"
    # re-process with a much stricter modulation threshold: fewer points
    win.scan_panel.min_mod.setValue(25.0)
    _, strict = run_op(qtbot, win, lambda: win.files.reprocess(win.scan_panel.process_options()))
    assert 0 < strict.scan.count < opened.scan.count
    assert strict.settings["processing"]["min_modulation"] == 25.0
    win.scan_panel.min_mod.setValue(4.0)
    # re-process with another calibration file: a shifted rig moves the points
    rig = m.rig.with_(T=np.asarray(m.rig.T) + np.array([1.0, 0.0, 0.0]))
    save_rig(rig, tmp_path / "other_rig.json")
    _, moved = run_op(qtbot, win, lambda: win.reprocess_with_rig(tmp_path / "other_rig.json"))
    both = moved.scan.valid & m.scan.valid
    assert np.nanmedian(np.abs(moved.scan.points[both][:, 2] - m.scan.points[both][:, 2])) > 0.1
    # a re-opened (or re-processed) measurement can be saved again from its own frames
    run_op(qtbot, win, lambda: win.files.save_session(tmp_path / "sess2"))
    again = ProcessOptions()
    from slgui.ui.measurement import Measurement

    assert Measurement.from_session(tmp_path / "sess2", options=again).scan.count > 0


def test_a_scan_without_points_is_shown_not_crashed(win, qtbot):
    import dataclasses

    m = win.measurement
    empty = dataclasses.replace(m, scan=dataclasses.replace(
        m.scan, valid=np.zeros_like(m.scan.valid)), _cloud=None)
    win.set_measurement(empty)
    assert win.tabs.currentIndex() == 1 and win.viewer.data is None
    assert "no valid points" in win.statusBar().currentMessage()
    assert not win.a_export.isEnabled() and win.a_save.isEnabled()
    with qtbot.waitSignal(win.viewer.drawn, timeout=30000):
        win.set_measurement(m)
    assert win.viewer.data is m.cloud


def test_open_a_folder_that_is_not_a_session(win, qtbot, tmp_path):
    with qtbot.waitSignal(win.files.failed, timeout=30000) as sig:
        win.files.open_session(tmp_path)
    assert "session" in sig.args[1]
    assert "session" in win.log_view.text()
    win.message_box.close()


def test_each_map_gets_its_own_levels(win):
    win.maps.show_map("coord:u")
    lo_u, hi_u = win.maps.canvas.view.getLevels()
    win.maps.show_map("modulation")
    lo_m, hi_m = win.maps.canvas.view.getLevels()
    mod = win.measurement.scan.corr.modulation
    assert hi_u > 100 and hi_m <= np.nanmax(mod) + 1e-3 and hi_m < hi_u
    hist_lo, hist_hi = win.maps.canvas.view.getHistogramWidget().item.vb.viewRange()[1]
    assert hist_hi < 2 * np.nanmax(mod)                 # the histogram follows the map
