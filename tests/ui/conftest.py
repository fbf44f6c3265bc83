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


def small_profile(kind: str = "macro", camera=(160, 120), projector=(256, 192), **overrides):
    """A bundled twin profile shrunk for fast tests (same optics, fewer pixels);
    ``overrides`` are TwinRig overrides (``supersample=2``, ``jitter_px=1``, ...)."""
    from slgui.io.profiles import load_profile

    prof = load_profile(f"{kind}-twin")
    tw = dict(prof.twin)
    tw.pop("camera", None)
    params = dict(tw.get("params", {}))
    params.update(camera=list(camera), projector=list(projector), **overrides)
    tw["params"] = params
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


def temp_settings(folder):
    """A QSettings file in ``folder`` (never the user's config)."""
    from PySide6.QtCore import QSettings

    return QSettings(str(folder / "gui.ini"), QSettings.Format.IniFormat)


def open_window(qtbot, folder, profile=None, **kw):
    """A shown MainWindow on ``profile`` (default: small macro twin), connected."""
    from slgui.ui.main_window import MainWindow

    win = MainWindow(profile=profile if profile is not None else small_profile("macro"),
                     settings=temp_settings(folder), **kw)
    win.resize(1500, 900)
    win.show()
    qtbot.waitUntil(lambda: win.bridge.is_connected, timeout=30000)
    return win


def close_window(win):
    win.close()
    win.deleteLater()


@pytest.fixture
def window(qtbot, tmp_path):
    win = open_window(qtbot, tmp_path)
    yield win
    close_window(win)


@pytest.fixture(scope="module")
def scanned_window(qapp, tmp_path_factory):
    """One window per test module that has completed a step-block scan (shared state:
    tests using it only read the scan or add to it)."""
    from pytestqt.qtbot import QtBot

    qtbot = QtBot(qapp)
    win = open_window(qtbot, tmp_path_factory.mktemp("scanned"))
    win.bridge.set_twin_scene("step-block")
    assert win.scan_panel.start()
    qtbot.waitUntil(lambda: win.measurement is not None and win.viewer.display is not None,
                    timeout=60000)
    yield win
    close_window(win)
