"""Rendering options: specular lobe (saturating metal), ambient, albedo texture, DLP pixel
model and blur, pixel integration, macro defocus, every named scene renders."""
from __future__ import annotations

import math

import numpy as np
import pytest

from slgui.sim import TwinRig, scenes

from .helpers import decode_phase, phase_set, uniform


@pytest.fixture(scope="module")
def twin():
    return TwinRig.macro(camera=(160, 120), seed=19)


def test_specular_metal_saturates_at_the_mirror_angle(twin):
    matte = scenes.sphere(radius=30.0)
    shiny = scenes.sphere(radius=30.0, albedo=0.3, specular=0.6, shininess=300.0)
    wm = twin.capture(twin.view(matte), uniform(twin, 1.0))
    vs = twin.view(shiny)
    ws = twin.capture(vs, uniform(twin, 1.0))
    mx = twin.max_level
    assert (wm >= mx).sum() == 0
    sat = ws >= mx
    assert 3 <= sat.sum() < 0.2 * vs.valid.sum()
    # the highlight sits where the normal bisects the directions to projector and camera
    P = vs.points[sat]
    n = vs.normals[sat].astype(float)
    l = twin.rig.projector_center - P
    l /= np.linalg.norm(l, axis=1, keepdims=True)
    v = -P / np.linalg.norm(P, axis=1, keepdims=True)
    h = (l + v) / np.linalg.norm(l + v, axis=1, keepdims=True)
    ang = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n, h), -1, 1)))
    # lobe peak 0.6 * 308 / 8 = 23x white: saturated while (n.h)^300 > ~1/23, i.e. < 8.3 deg
    assert ang.min() < 2.0 and ang.max() < 8.5
    # a shorter exposure brings the highlight back into range (HDR bracketing)
    assert (twin.capture(vs, uniform(twin, 1.0), exposure=0.05) >= mx).sum() == 0


def test_ambient_adds_light_in_proportion_to_albedo(twin):
    view = twin.view(scenes.plane(albedo=0.5))
    quiet = twin.with_(noise=False, quantize=False, dark_current_e=0.0)
    dark = quiet.with_(ambient=0.0, projector_black=0.0)
    amb = quiet.with_(ambient=0.1, projector_black=0.0)
    v = quiet.view(scenes.plane(albedo=0.5))
    b = dark.capture(v, uniform(twin, 0.0)) - twin.sensor.black_dn
    a = amb.capture(v, uniform(twin, 0.0)) - twin.sensor.black_dn
    w = amb.capture(v, uniform(twin, 1.0)) - twin.sensor.black_dn
    assert np.abs(b).max() < 1e-3
    expect = 0.1 * 0.5 * twin.sensor.white_e / twin.sensor.gain
    vig = np.asarray(v.amb).reshape(v.shape) / 0.5
    np.testing.assert_allclose(a, expect * vig, rtol=1e-4)
    assert (w > 5 * a).all()
    assert view.valid.all()


def test_albedo_texture_modulates_the_image(twin):
    tex = scenes.textures.SmoothNoise(mean=0.5, amplitude=0.3, scale=8.0, seed=3)
    flat = scenes.plane()
    textured = scenes.plane(texture=tex)
    quiet = twin.with_(noise=False, quantize=False)
    vf, vt = quiet.view(flat), quiet.view(textured)
    a = quiet.capture(vt, uniform(twin, 1.0)) - twin.sensor.black_dn
    f = quiet.capture(vf, uniform(twin, 1.0)) - twin.sensor.black_dn
    ratio = a / f
    alb = vt.albedo / 0.8
    # pixel integration averages the texture over each pixel: close to the centre albedo
    assert np.corrcoef(ratio.ravel(), alb.ravel())[0, 1] > 0.98
    assert ratio.std() > 0.1


def test_pixel_integration_averages_projector_pixels(twin):
    # a 2-px-period binary pattern on a camera whose pixel covers ~5 projector pixels:
    # integration washes it out; point sampling (1 sub-sample) would alias it
    quiet = twin.with_(noise=False, quantize=False)
    view = quiet.view(scenes.plane())
    cols = np.arange(1024)
    bars = np.tile(((cols // 1) % 2).astype(float), (768, 1))
    img = quiet.capture(view, bars) - twin.sensor.black_dn
    ref = quiet.capture(view, uniform(twin, 1.0)) - twin.sensor.black_dn
    frac = img / ref
    assert np.abs(np.median(frac) - 0.5) < 0.1
    point = twin.with_(noise=False, quantize=False, supersample=1)
    pv = point.view(scenes.plane())
    pf = (point.capture(pv, bars) - twin.sensor.black_dn) / (point.capture(pv, uniform(twin, 1.0)) - twin.sensor.black_dn)
    assert pf.std() > 2 * frac.std()


def test_dlp_pixel_model_and_projector_blur(twin):
    quiet = twin.with_(noise=False, quantize=False)
    plane = scenes.plane()
    period = 24.0
    ps, names, shifts = phase_set(1024, 768, period, 4)

    def modulation(t):
        v = t.view(plane)
        fr = t.capture_set(v, ps)
        _, B = decode_phase([fr[n] for n in names], shifts)
        return np.median(B[v.valid])

    m0 = modulation(quiet)
    m_blur = modulation(quiet.with_(projector_blur_px=3.0))
    # Gaussian blur of sigma 3 px: MTF exp(-2 pi^2 s^2 / p^2) at the 24 px period
    assert abs(m_blur / m0 - math.exp(-2 * math.pi ** 2 * 3.0 ** 2 / period ** 2)) < 0.03
    m_fill = modulation(quiet.with_(projector_pixel="nearest", fill_factor=0.8))
    assert 0.5 < m_fill / m0 < 1.0      # dark mirror gaps: less light and modulation


def test_macro_defocus_blurs_far_from_the_focal_plane():
    twin = TwinRig.macro(camera=(160, 120), seed=1, defocus=True)
    ps, names, shifts = phase_set(1024, 768, 16.0, 4)
    mods = []
    for z in (356.0, 336.0, 306.0):
        v = twin.view(scenes.plane(point=(0, 0, z)))
        fr = twin.capture_set(v, ps, rng=1)
        _, B = decode_phase([fr[n] for n in names], shifts)
        mods.append(np.median(B[v.valid]))
    assert mods[0] > mods[1] > mods[2]
    assert mods[2] < 0.7 * mods[0]


@pytest.mark.parametrize("name", scenes.NAMES)
def test_every_named_scene_renders(twin, name):
    sc = scenes.make(name)
    view = twin.view(sc)
    assert view.valid.sum() > 50, name
    img = twin.capture(view, uniform(twin, 1.0))
    assert img[view.valid].mean() > 3 * img[~view.hit].mean() if (~view.hit).any() else True


@pytest.mark.parametrize("name", ["plane", "sphere", "step-block", "square-block", "gear",
                                  "coin", "dot-grid", "checkerboard"])
def test_micro_scenes_render(micro_small, name):
    sc = scenes.make(name, micro=True)
    view = micro_small.view(sc)
    assert view.valid.mean() > 0.3, name
    img = micro_small.capture(view, uniform(micro_small, 1.0))
    assert img[view.valid].mean() > 50
