"""Fixtures of the GUI tests: a temporary settings folder, small twin rigs, a connected bridge.

Run under Xvfb (``xvfb-run -a .venv/bin/pytest tests/ui``); ``QT_QPA_PLATFORM`` defaults to
``xcb`` when a display is present (pyvista needs a real GL context).
"""
from __future__ import annotations

import dataclasses
import os

import pytest

if os.environ.get("DISPLAY"):
    os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
else:
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "false")


@pytest.fixture(autouse=True)
def _temp_config(tmp_path_factory, monkeypatch):
    """Settings (QSettings, last rig, window layout) go to a fresh temp folder per test."""
    d = tmp_path_factory.mktemp("config")
    monkeypatch.setenv("SLGUI_CONFIG_DIR", str(d))
    return d


def small_profile(kind: str = "macro", camera=(160, 120), projector=(256, 192), **twin):
    """A bundled twin profile shrunk for fast tests (same optics, fewer pixels)."""
    from slgui.io.profiles import load_profile

    prof = load_profile(f"{kind}-twin")
    tw = dict(prof.twin)
    tw.pop("camera", None)
    params = dict(tw.get("params", {}))
    params.update(camera=list(camera), projector=list(projector))
    tw["params"] = params
    tw.update(twin)
    return dataclasses.replace(prof, twin=tw)


@pytest.fixture
def macro_profile():
    return small_profile("macro")


@pytest.fixture
def bridge(qtbot, macro_profile):
    """An :class:`EngineBridge` connected to a small macro twin (shut down afterwards)."""
    from slgui.ui.bridge import EngineBridge

    b = EngineBridge()
    with qtbot.waitSignal(b.connectedChanged, timeout=20000) as sig:
        assert b.connect_profile(macro_profile)
    assert sig.args == [True]
    yield b
    b.shutdown()
