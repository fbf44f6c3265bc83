"""Micro twin (thesis ch. 5-6): microscope numbers, depth-dependent defocus from NA
(eq. 32), stage and focus drives, pattern vibration jitter, Scheimpflug focal plane."""
from __future__ import annotations

import math

import numpy as np

from slgui.sim import TwinRig, scenes
from slgui.sim.optics import blur_sigma_object, diffraction_coc

from .helpers import decode_phase, phase_set, uniform, wrap


def _sharpness(img):
    g = img.astype(float)
    gx = np.diff(g, axis=1)[:-1, :]
    gy = np.diff(g, axis=0)[:, :-1]
    return float((gx * gx + gy * gy).mean())


def test_micro_rig_numbers_follow_the_thesis():
    twin = TwinRig.micro()
    cam, prj = twin.rig.camera, twin.rig.projector
    assert (cam.width, cam.height, prj.width, prj.height) == (2048, 2048, 1024, 768)
    d = twin.describe()
    assert abs(d["camera"]["pixel_footprint_mm"] - 0.0055 / 20.5) < 1e-9     # 0.268 um
    assert abs(d["projector"]["pixel_footprint_mm"] - 0.0108 / 16.6) < 1e-9  # 0.65 um
    fov = d["camera"]["fov_mm"]
    assert 0.54 < fov[0] < 0.56 and 0.54 < fov[1] < 0.56
    pf = d["projector"]["fov_mm"]
    assert 0.6 < pf[0] < 0.7 and 0.49 < pf[1] < 0.51
    assert d["camera_na"] == 0.42
    assert 3e-3 < d["camera_dof_mm"] < 5e-3                                  # "a few um"
    mic = twin.rig.extra["microscope"]["camera"]
    assert abs((mic["d_tube"] + mic["f_m"]) / (mic["f_m"] + mic["d"]) - 20.5) < 1e-12  # eq. 37
    assert abs(diffraction_coc(550e-6, 0.42) - 0.55e-3 / 0.84) < 1e-15                 # eq. 32
    # reduced resolution keeps the field of view
    small = TwinRig.micro(camera=(256, 256))
    assert abs(small.describe()["camera"]["fov_mm"][0] - fov[0]) < 1e-9


def test_camera_defocus_grows_away_from_the_focal_plane(micro_small):
    twin = micro_small
    view = twin.view(scenes.dot_grid())
    white = uniform(twin, 1.0)
    offs = [0.0, 0.004, 0.008, 0.016, 0.032]
    sharp = [_sharpness(twin.capture(view, white, focus=f, rng=1)) for f in offs]
    assert all(a > b for a, b in zip(sharp, sharp[1:])), sharp
    sharp_neg = [_sharpness(twin.capture(view, white, focus=-f, rng=1)) for f in offs]
    assert all(a > b for a, b in zip(sharp_neg, sharp_neg[1:])), sharp_neg
    # the model itself: sigma is minimal (diffraction, eq. 32) in focus and grows linearly
    s = blur_sigma_object(np.array([0.0, 0.01, 0.02]), 0.42, 550e-6)
    assert abs(s[0] - 0.42 * 550e-6 / 0.84) < 1e-12
    assert s[2] > 1.9 * s[1] > s[0]


def test_projector_defocus_reduces_fringe_modulation(micro_small):
    twin = micro_small
    view = twin.view(scenes.plane(point=(0, 0, 20.0)))
    ps, names, shifts = phase_set(256, 192, 8.0, 4)
    mods = []
    for pf in (0.0, 0.01, 0.02, 0.04):
        fr = twin.capture_set(view, ps, proj_focus=pf, rng=3)
        _, B = decode_phase([fr[n] for n in names], shifts)
        mods.append(np.median(B[view.valid]))
    assert all(a > b for a, b in zip(mods, mods[1:])), mods
    assert mods[-1] < 0.5 * mods[0]


def test_stage_moves_the_scene_along_its_axis(micro_small):
    twin = micro_small
    axis = np.asarray(twin.stage_axis)
    assert 0 < math.degrees(math.acos(axis[2])) < 1.0          # slightly non-ideal axis
    grid = scenes.dot_grid()
    v0 = twin.view(grid, stage_z=0.0)
    v1 = twin.view(grid, stage_z=0.05)
    np.testing.assert_allclose(v1.scene.features - v0.scene.features,
                               np.broadcast_to(0.05 * axis, v0.scene.features.shape), atol=1e-12)
    # the imaged surface is the moved target plane
    n = v0.scene.normal
    p0 = v0.scene.features[0]
    assert np.abs((v0.points[v0.hit] - p0) @ n).max() < 1e-9
    assert np.abs((v1.points[v1.hit] - (p0 + 0.05 * axis)) @ n).max() < 1e-9
    # on a sphere: every point of the moved view, moved back by dz * axis, lies on the
    # original sphere (view.points follow the stage along its axis)
    ball = scenes.make("sphere", micro=True, radius=0.3)
    b0, b1 = twin.view(ball), twin.view(ball, stage_z=0.02)
    back = b1.points[b1.hit] - 0.02 * axis
    assert np.abs(np.linalg.norm(back - ball.center, axis=1) - 0.3).max() < 1e-9
    np.testing.assert_allclose(b1.scene.center, ball.center + 0.02 * axis, atol=1e-15)
    assert b0.hit.sum() > 100 and b1.hit.sum() > 100
    # a pixel keeps seeing the same dot pattern shifted by the axis' lateral components
    px0 = twin.rig.camera.project(v0.scene.features[:5])
    px1 = twin.rig.camera.project(v1.scene.features[:5])
    assert np.abs(px1 - px0).max() > 0.01


def test_refocus_after_a_stage_move_restores_sharpness(micro_small):
    twin = micro_small
    grid = scenes.dot_grid()
    white = uniform(twin, 1.0)
    s0 = _sharpness(twin.capture(twin.view(grid), white, rng=2))
    v = twin.view(grid, stage_z=0.03)
    blurred = _sharpness(twin.capture(v, white, rng=2))
    f, pf = twin.focus_for(0.03)
    assert abs(f - 0.03 * twin.stage_axis[2]) < 1e-9
    refocused = _sharpness(twin.capture(v, white, focus=f, proj_focus=pf, rng=2))
    assert blurred < 0.5 * s0
    assert abs(refocused / s0 - 1.0) < 0.1


def test_jitter_shifts_the_pattern_by_the_set_amount(micro_small):
    twin = micro_small.with_(defocus=False)
    view = twin.view(scenes.plane(point=(0, 0, 20.0)))
    period = 16.0
    ps, names, shifts = phase_set(256, 192, period, 4)
    lights = [twin.capture(view, _cmd(ps, n), jitter=(0.0, 0.0), rng=k) for k, n in enumerate(names)]
    moved = [twin.capture(view, _cmd(ps, n), jitter=(2.5, -1.0), rng=k) for k, n in enumerate(names)]
    p0, _ = decode_phase(lights, shifts)
    p1, _ = decode_phase(moved, shifts)
    du = wrap(p1 - p0) * period / (2 * math.pi)
    m = view.valid & np.roll(view.valid, 4, axis=1) & np.roll(view.valid, -4, axis=1)
    assert abs(np.median(du[m]) - 2.5) < 0.02


def test_random_vibration_jitter_is_bounded_and_reproducible(micro_small):
    twin = micro_small.with_(defocus=False, jitter_px=2.0, noise=False)
    view = twin.view(scenes.plane(point=(0, 0, 20.0)))
    period = 64.0
    ps, names, shifts = phase_set(256, 192, period, 4)
    ref = twin.with_(jitter_px=0.0)
    base, _ = decode_phase([ref.capture(view, _cmd(ps, n), jitter=(0, 0)) for n in names], shifts)
    # each frame draws its own shift from its rng; capturing all frames of a set with the
    # same seed makes them share one draw, which the decoded phase then measures
    shifts_seen = []
    for seed in range(6):
        fr = [twin.capture(view, _cmd(ps, n), rng=seed) for n in names]
        ph, _ = decode_phase(fr, shifts)
        shifts_seen.append(np.median(wrap(ph - base)[view.valid]) * period / (2 * math.pi))
    shifts_seen = np.array(shifts_seen)
    assert np.abs(shifts_seen).max() <= 2.0 + 0.02
    assert np.abs(shifts_seen).max() > 0.3 and np.std(shifts_seen) > 0.2
    again = [twin.capture(view, _cmd(ps, n), rng=0) for n in names]
    np.testing.assert_array_equal(again[0], twin.capture(view, _cmd(ps, names[0]), rng=0))


def test_scheimpflug_correction_keeps_the_whole_field_in_projector_focus(micro_small):
    plane = scenes.plane(point=(0, 0, 20.0))
    ps, names, shifts = phase_set(256, 192, 6.0, 4)

    def column_modulation(twin):
        view = twin.view(plane)
        fr = twin.capture_set(view, ps, rng=5)
        _, B = decode_phase([fr[n] for n in names], shifts)
        B = np.where(view.valid, B, np.nan)
        return np.nanmedian(B, axis=0)

    corrected = column_modulation(micro_small)              # default: focal plane = stage
    tilted = column_modulation(micro_small.with_(projector_focus_tilt=(0.0, 0.0)))
    c, t = corrected[10:-10], tilted[10:-10]
    assert np.nanstd(c) / np.nanmean(c) < 0.05                 # uniform across the field
    assert np.nanmax(t) > 1.5 * np.nanmin(t)                   # in focus in a band only
    assert np.nanmean(t) < np.nanmean(c)


def _cmd(ps, name):
    from slgui.core.patterns import render_frame
    return render_frame(ps, name)
