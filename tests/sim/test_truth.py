"""Ground truth of the twin is exact: points on the pixel rays, on the analytic surfaces,
and the projector coordinate is the true rig's projection of the point."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.sim import TwinRig, scenes


def _pixel_grid(view):
    v, u = np.nonzero(view.hit)
    return u, v


@pytest.mark.parametrize("name", ["plane", "sphere", "step-block", "gear", "coin", "ball-bar",
                                  "charuco"])
def test_points_project_to_pixel_centres_and_proj_uv_is_true_projection(macro_small, name):
    twin = macro_small
    scene = scenes.make(name, tilt=(8.0, -12.0)) if name in ("plane", "step-block", "gear", "coin") \
        else scenes.make(name)
    view = twin.view(scene)
    assert view.hit.sum() > 500
    u, v = _pixel_grid(view)
    P = view.points[view.hit]
    uv = twin.rig.camera.project(P)
    assert np.abs(uv[:, 0] - u).max() < 1e-6
    assert np.abs(uv[:, 1] - v).max() < 1e-6
    expect = twin.rig.projector.project(twin.rig.to_projector(P))
    np.testing.assert_allclose(view.proj_uv[view.hit], expect, rtol=0, atol=1e-9)
    assert np.isnan(view.points[~view.hit]).all()
    assert np.isnan(view.proj_uv[~view.hit]).all()
    # normals are unit and face the camera
    n = view.normals[view.hit].astype(float)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)
    assert (np.einsum("ij,ij->i", n, P) < 0).all()


def test_plane_points_lie_on_the_plane(macro_small):
    scene = scenes.plane(point=(5.0, -3.0, 340.0), normal=(0.1, -0.2, -1.0), tilt=(5, 20))
    view = macro_small.view(scene)
    p, n = scene.plane
    d = (view.points[view.hit] - p) @ n
    assert np.abs(d).max() < 1e-9
    assert view.hit.all()


def test_sphere_points_lie_on_the_sphere(macro_small):
    scene = scenes.sphere(center=(4.0, 2.0, 350.0), radius=25.0)
    view = macro_small.view(scene)
    r = np.linalg.norm(view.points[view.hit] - scene.center, axis=1)
    assert np.abs(r - 25.0).max() < 1e-9
    # the visible cap is the near half only
    assert (view.points[view.hit][:, 2] <= scene.center[2] + 1e-9).all()


def test_step_heights_are_exact_and_regions_cover_each_step(macro_qvga):
    scene = scenes.step_block(tilt=(6.0, -4.0))
    view = macro_qvga.view(scene)
    base_p, base_n = scene.base_plane
    heights = scene.step_heights
    assert heights == {"step_1": 1.0, "step_2.5": 2.5, "step_5": 5.0}
    up = scene.up
    assert abs(up @ base_n - 1.0) < 1e-12
    for name, h in heights.items():
        m = scene.region_mask(view, name)
        assert m.sum() > 200, name
        hgt = (view.points[m] - base_p) @ base_n
        assert np.abs(hgt - h).max() < 1e-9, name
        pp, pn = scene.truth(f"plane_{name}")
        assert np.abs((view.points[m] - pp) @ pn).max() < 1e-9
    base = scene.region_mask(view, "base")
    assert np.abs((view.points[base] - base_p) @ base_n).max() < 1e-9


def test_gear_top_and_walls_are_on_the_exact_profile(macro_small):
    scene = scenes.gear(tilt=(20.0, 10.0))
    view = macro_small.view(scene)
    gear = scene.surfaces[0]
    top = scene.region_mask(view, "top")
    assert top.sum() > 100
    loc = scene.to_scene(view.points[top])
    assert np.abs(loc[:, 2] - scene.thickness).max() < 1e-9
    # wall hits (label 0, face 1): stepping 1 um outward along the normal leaves the gear
    walls = view.hit & (view.label == 0) & (view.face == 1)
    assert walls.sum() > 20
    pw = scene.to_scene(view.points[walls])
    nw = view.normals[walls].astype(float) @ scene.R          # normals in the part frame
    assert np.abs(nw[:, 2]).max() < 1e-6                      # walls are vertical
    out = pw + 1e-3 * nw
    inn = pw - 1e-3 * nw
    assert not gear.inside(out).any()
    assert gear.inside(inn).all()


def test_coin_face_points_are_on_the_analytic_relief(macro_small):
    scene = scenes.coin(tilt=(10.0, 5.0), relief=0.4)
    view = macro_small.view(scene)
    face = scene.region_mask(view, "face")
    assert face.sum() > 50
    loc = scene.to_scene(view.points[face])
    z = scene.height_fn(loc[:, 0], loc[:, 1])
    assert np.abs(loc[:, 2] - z).max() < 1e-8
    assert (z >= scene.thickness - 1e-12).all() and (z <= scene.thickness + scene.relief).all()


def test_ball_bar_truth():
    scene = scenes.ball_bar(length=60.0, radius=10.0, angle_deg=30.0)
    c = scene.centers
    assert abs(np.linalg.norm(c[1] - c[0]) - 60.0) < 1e-12
    twin = TwinRig.macro(camera=(160, 120), seed=0)
    view = twin.view(scene)
    for k, region in enumerate(("ball_a", "ball_b")):
        m = scene.region_mask(view, region)
        assert m.sum() > 30
        assert np.abs(np.linalg.norm(view.points[m] - c[k], axis=1) - 10.0).max() < 1e-9


def test_moved_scene_reports_truth_in_camera_frame():
    board = scenes.checkerboard(7, 5, 6.0)
    R = scenes.rotation(10, -20, 5)
    t = np.array([3.0, -4.0, 20.0])
    moved = board.moved(R, t)
    np.testing.assert_allclose(moved.features, board.features @ R.T + t, atol=1e-12)
    Rb, tb = moved.board_pose
    np.testing.assert_allclose(moved.features, moved.object_points @ Rb.T + tb, atol=1e-9)


def test_projector_distortion_option_is_in_the_true_rig_and_the_rendering():
    dist = (0.08, -0.05, 1e-3, -5e-4, 0.0)
    twin = TwinRig.macro(camera=(96, 72), seed=1, projector_dist=dist)
    np.testing.assert_allclose(twin.rig.projector.dist, dist)
    scene = scenes.plane(tilt=(10.0, 5.0))
    view = twin.view(scene)
    P = view.points[view.hit]
    np.testing.assert_allclose(view.proj_uv[view.hit],
                               twin.rig.projector.project(twin.rig.to_projector(P)), atol=1e-9)
    plain = TwinRig.macro(camera=(96, 72), seed=1).view(scene)
    assert np.abs(view.proj_uv - plain.proj_uv)[view.hit].max() > 1.0
