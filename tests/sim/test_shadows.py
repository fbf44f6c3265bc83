"""Shadowing from the projector and occlusion from the camera."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.sim import TwinRig, scenes

from .helpers import uniform


@pytest.fixture(scope="module")
def twin():
    return TwinRig.macro(camera=(320, 240), seed=13)


def test_step_block_shadows_lie_at_the_risers_away_from_the_projector(twin):
    # taller steps than the certified block make the ~7 deg shadows several pixels wide
    scene = scenes.step_block(steps=(4.0, 10.0, 20.0))
    view = twin.view(scene)
    sh = view.shadow
    assert sh.sum() > 100
    white = twin.capture(view, uniform(twin, 1.0)).astype(float)
    # shadowed pixels are dark: only ambient light (2 % of white) reaches them; pixels on
    # the shadow's border integrate some lit surface, so test the interior (shadowed
    # pixel with shadowed neighbours left and right)
    lit_level = np.median(white[view.valid & (view.incidence > 0.9)])
    inner = (sh & np.roll(sh, 1, axis=1) & np.roll(sh, -1, axis=1)
             & np.roll(sh, 1, axis=0) & np.roll(sh, -1, axis=0))
    assert inner.sum() > 50
    assert np.percentile(white[inner], 95) < 0.1 * lit_level
    assert np.median(white[sh]) < 0.1 * lit_level
    # the projector sits at +x: away from the block's long sides (whose edges shadow a
    # thin band of the base because the projector rays diverge in y), every shadowed
    # point is on the -x side of a riser edge, within (drop) * tan(incidence) of it
    Cp = twin.rig.projector_center
    assert Cp[0] > 0
    loc = scene.to_scene(view.points[sh])
    depth = 40.0
    loc = loc[np.abs(loc[:, 1]) < depth / 2 - 3.0]
    x_edges = sorted(e[0] for e in scene.step_extents.values())
    hts = sorted(scene.step_heights.values())
    near_any = np.zeros(len(loc), bool)
    for x_r, h_hi, h_lo in zip(x_edges, hts, [0.0] + hts[:-1]):
        reach = (h_hi - h_lo) * 0.2 + 0.5            # tan(~8 deg) * drop, + a pixel
        near = (loc[:, 0] <= x_r + 1e-6) & (loc[:, 0] >= x_r - reach) & (loc[:, 2] <= h_hi + 1e-6)
        near_any |= near
        assert near.sum() > 5, x_r                    # every riser casts a shadow
    assert near_any.mean() > 0.97, near_any.mean()


def test_unlit_and_outside_projector_points_are_dark(twin):
    view = twin.view(scenes.plane(point=(0, 0, 300.0), tilt=(0.0, 0.0)))
    white = twin.capture(view, uniform(twin, 1.0)).astype(float)
    assert view.hit.all()
    lit = view.valid
    out = view.hit & ~view.in_projector
    if out.any():
        assert white[out].mean() < 0.1 * white[lit].mean()
    # a black frame leaves only projector black level + ambient
    black = twin.capture(view, uniform(twin, 0.0)).astype(float)
    assert black[lit].mean() < 0.06 * white[lit].mean()


def test_sphere_occludes_and_shadows_the_background(twin):
    scene = scenes.sphere(center=(0, 0, 330.0), radius=20.0, background=30.0)
    view = twin.view(scene)
    sphere = scene.region_mask(view, "sphere")
    bg_hit = view.hit & (view.label == 1)
    # occlusion: the background behind the sphere is not visible; the visible sphere is
    # the nearest surface on those rays
    assert sphere.sum() > 1000 and bg_hit.sum() > 1000
    assert (view.points[view.label == 0][:, 2] < 360.0 - 1e-9).all()
    # shadow of the sphere on the background, displaced away from the projector (-x)
    shadow_bg = view.shadow & (view.label == 1)
    assert shadow_bg.sum() > 200
    xs = view.points[shadow_bg][:, 0]
    assert np.median(xs) < 0.0
    white = twin.capture(view, uniform(twin, 1.0)).astype(float)
    assert white[shadow_bg].mean() < 0.1 * white[view.valid & (view.label == 1)].mean()
    # the shadowed background points really are blocked: the segment to the projector
    # passes through the sphere
    P = view.points[shadow_bg]
    Cp = twin.rig.projector_center
    c, r = scene.center, scene.radius
    d = P - Cp
    tt = np.clip(((c - Cp) @ d.T) / np.einsum("ij,ij->i", d, d), 0, 1)
    closest = Cp + tt[:, None] * d
    assert (np.linalg.norm(closest - c, axis=1) < r + 1e-6).all()
