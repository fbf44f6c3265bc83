"""Viewer data (Qt-free): decimation, colour modes, references, picks, section profiles."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.patterns import make_preset
from slgui.core.pipeline import reconstruct
from slgui.io.export import export_scan
from slgui.sim import TwinRig, scenes
from slgui.ui.cloud_data import (CloudData, CloudReference, GroundTruthReference,
                                 PlaneReference, SphereReference, stride_for)


@pytest.fixture(scope="module")
def sphere_scan():
    twin = TwinRig.macro(camera=(200, 150), projector=(320, 240))
    scene = scenes.make("sphere")
    view = twin.view(scene)
    ps = make_preset("multifreq", 320, 240)
    res = reconstruct(twin.rig, ps, twin.capture_set(view, ps, rng=np.random.default_rng(1)))
    return res, view


def test_decimation_keeps_budget_and_full_grid(sphere_scan):
    res, _ = sphere_scan
    d = CloudData.from_scan(res)
    dec = d.decimate(2000)
    assert dec.stride == stride_for(d.count, 2000) > 1
    assert len(dec) <= 2000 * 1.5
    assert np.array_equal(dec.points, d.points[dec.rows, dec.cols])
    assert d.valid[dec.rows, dec.cols].all()
    assert d.decimate(10**9).stride == 1 and len(d.decimate(10**9)) == d.count


def test_colour_modes(sphere_scan):
    res, _ = sphere_scan
    d = CloudData.from_scan(res)
    dec = d.decimate(5000)
    h = d.scalars("height", dec.rows, dec.cols)
    z = d.scalars("depth", dec.rows, dec.cols)
    # the sphere bulges towards the camera: the nearest point is the highest
    assert np.argmax(h) == np.argmin(z)
    assert np.ptp(d.scalars("texture", dec.rows, dec.cols)) > 10
    assert np.nanmin(d.scalars("quality", dec.rows, dec.cols)) >= 0
    with pytest.raises(ValueError, match="reference"):
        d.scalars("error", dec.rows, dec.cols)
    with pytest.raises(ValueError, match="colour mode"):
        d.scalars("rainbow", dec.rows, dec.cols)


def test_error_references(sphere_scan, tmp_path):
    res, view = sphere_scan
    d = CloudData.from_scan(res)
    dec = d.decimate(5000)
    d.reference = GroundTruthReference(view.points, view.valid)
    e = d.scalars("error", dec.rows, dec.cols)
    assert np.nanmedian(np.abs(e)) < 0.2            # twin macro rig: well under 0.2 mm
    d.reference = PlaneReference.fit_to(d)
    assert np.nanmax(np.abs(d.scalars("error", dec.rows, dec.cols))) > 2.0   # a sphere is not flat
    # a saved scan as reference cloud: deviation from itself ~ 0
    export_scan(tmp_path / "ref.ply", res.points, res.valid, texture=res.texture)
    d.reference = CloudReference.from_file(tmp_path / "ref.ply")
    assert d.reference.normals is not None
    assert np.nanmax(np.abs(d.scalars("error", dec.rows, dec.cols))) < 1e-3
    export_scan(tmp_path / "ref.stl", res.points, res.valid)
    d.reference = CloudReference.from_file(tmp_path / "ref.stl")
    assert np.nanmedian(np.abs(d.scalars("error", dec.rows, dec.cols))) < 0.2
    with pytest.raises(ValueError, match="ply"):
        CloudReference.from_file(tmp_path / "ref.xyz")


def test_sphere_reference_diameter(sphere_scan):
    res, view = sphere_scan
    d = CloudData.from_scan(res)
    sphere_px = view.valid & (np.linalg.norm(view.points - np.array([0, 0, 346.0]), axis=-1) < 30)
    part = CloudData(np.where(sphere_px[..., None], res.points, np.nan), res.valid & sphere_px)
    ref = SphereReference.fit_to(part)
    assert abs(ref.fit.radius - 25.0) < 0.5
    assert "diameter (mm)" in ref.describe()
    assert d.stats()["points"] == d.count


def test_section_profile_through_the_apex(sphere_scan):
    res, _ = sphere_scan
    d = CloudData.from_scan(res)
    h, w = d.shape
    rows, cols = np.nonzero(d.valid[h // 2:h // 2 + 1])
    row = h // 2
    a, b = (row, int(cols.min())), (row, int(cols.max()))
    prof = d.section(a, b)
    ok = np.isfinite(prof.height)
    assert ok.sum() > 0.8 * len(ok)
    assert prof.distance[ok][0] == pytest.approx(0.0, abs=1e-6)
    assert prof.length == pytest.approx(np.linalg.norm(d.point_at(*b) - d.point_at(*a)), rel=0.05)
    apex = np.nanargmax(prof.height)
    assert 0.3 * len(ok) < apex < 0.7 * len(ok)       # highest in the middle of the line
    with pytest.raises(ValueError, match="coincide"):
        d.section(a, a)
    with pytest.raises(ValueError, match="no 3D point|outside"):
        d.point_at(0, 10**6)


def test_height_is_measured_from_the_plate_not_tilted_by_the_steps():
    """Step block 1 / 2.5 / 5 mm on a plate: heights along a row read the step heights."""
    twin = TwinRig.macro(camera=(200, 150), projector=(320, 240))
    ps = make_preset("multifreq", 320, 240)
    res = reconstruct(twin.rig, ps, twin.capture_set(twin.view(scenes.make("step-block")), ps,
                                                     rng=np.random.default_rng(2)))
    d = CloudData.from_scan(res)
    rows, cols = np.nonzero(d.valid)
    h = d.scalars("height", rows, cols)
    levels = np.sort(np.unique(np.round(h[np.abs(h) < 8] * 2) / 2))   # 0.5 mm bins
    counts = {lv: int(np.sum(np.abs(h - lv) < 0.25)) for lv in (0.0, 1.0, 2.5, 5.0)}
    assert counts[0.0] > 0.4 * len(h)                       # the plate sits at zero
    for lv in (1.0, 2.5, 5.0):                              # each step at its height
        assert counts[lv] > 0.03 * len(h), (lv, counts, levels)


def test_report_distortion_figure_is_in_pixels():
    """The report's distortion map: a few px at the corners of a 320x240 twin camera
    (k1 = -0.12), not the size of the image."""
    from slgui.ui.report_content import _distortion_figure

    lens = TwinRig.macro(camera=(320, 240)).rig.camera
    fig = _distortion_figure(lens, "camera")
    levels = np.asarray(fig.axes[0].collections[0].levels)
    assert levels.min() >= 0 and 0.5 < levels.max() < 40
