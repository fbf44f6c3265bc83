"""Reproducibility: same seed -> identical frames, different seed -> different noise."""
from __future__ import annotations

import numpy as np

from slgui.core.patterns import make_preset
from slgui.sim import TwinRig, scenes

from .helpers import uniform


def _frames(seed, **kw):
    twin = TwinRig.macro(camera=(96, 72), seed=seed, **kw)
    view = twin.view(scenes.sphere(radius=30.0, background=40.0))
    single = twin.capture(view, uniform(twin, 0.8))
    ps = make_preset("thesis", 1024, 768)
    return single, twin.capture_set(view, ps)


def test_same_seed_gives_identical_frames():
    a1, s1 = _frames(42)
    a2, s2 = _frames(42)
    np.testing.assert_array_equal(a1, a2)
    assert list(s1) == list(s2)
    for k in s1:
        np.testing.assert_array_equal(s1[k], s2[k])


def test_different_seed_gives_different_noise():
    a1, s1 = _frames(42)
    a3, s3 = _frames(43)
    assert (a1 != a3).mean() > 0.3
    for k in s1:
        assert (s1[k] != s3[k]).mean() > 0.1
    # but the same expected image: the difference is zero-mean noise
    d = a1.astype(float) - a3.astype(float)
    assert abs(d.mean()) < 0.2


def test_explicit_rng_reproduces_a_frame_and_a_set():
    twin = TwinRig.macro(camera=(96, 72), seed=0, jitter_px=1.0)
    view = twin.view(scenes.plane())
    ps = make_preset("thesis", 1024, 768)
    a = twin.capture(view, uniform(twin, 0.5), rng=123)
    twin.capture(view, uniform(twin, 0.5))                     # advances the twin's stream
    b = twin.capture(view, uniform(twin, 0.5), rng=np.random.default_rng(123))
    np.testing.assert_array_equal(a, b)
    s1 = twin.capture_set(view, ps, rng=7)
    s2 = twin.capture_set(view, ps, rng=7)
    for k in s1:
        np.testing.assert_array_equal(s1[k], s2[k])
    s3 = twin.capture_set(view, ps, rng=8)
    assert any((s1[k] != s3[k]).any() for k in s1)


def test_successive_captures_differ():
    twin = TwinRig.macro(camera=(96, 72), seed=0)
    view = twin.view(scenes.plane())
    a = twin.capture(view, uniform(twin, 0.5))
    b = twin.capture(view, uniform(twin, 0.5))
    assert (a != b).mean() > 0.3
