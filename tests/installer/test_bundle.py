"""Smoke test of the standalone Linux bundle (issue 8): build it with PyInstaller from
installer/slgui.spec, then run it headless: --version, a twin scan to a PLY through the
CLI, and the GUI under the virtual display for a few seconds, closed cleanly.

It runs with the whole suite: the build takes about 2.5 minutes on two cores (most of it
PyInstaller's analysis). Alone: scripts/run-tests tests/installer
"""
import os
import subprocess
import sys
from pathlib import Path

import pytest

import slgui

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    dist = tmp_path_factory.mktemp("dist")
    work = tmp_path_factory.mktemp("build")
    r = subprocess.run([sys.executable, "-m", "PyInstaller", "--noconfirm", "--log-level", "WARN",
                        "--distpath", str(dist), "--workpath", str(work),
                        str(ROOT / "installer" / "slgui.spec")],
                       cwd=ROOT, capture_output=True, text=True, timeout=3600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    exe = dist / "slgui" / "slgui"
    assert exe.is_file()
    return exe


def run(exe, *args, timeout=600, env=None):
    e = dict(os.environ, **(env or {}))
    e.pop("PYTHONPATH", None)                    # the bundle must not see the source tree
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=e, cwd="/")


def test_version(bundle):
    r = run(bundle, "--version")
    assert r.returncode == 0 and r.stdout.strip() == f"slgui {slgui.__version__}"


def test_twin_scan_to_ply(bundle, tmp_path):
    out = tmp_path / "scan.ply"
    r = run(bundle, "scan", "--sim", "--scene", "sphere", "--camera", "160x120", "--out", out)
    assert r.returncode == 0, r.stderr
    assert "RMS" in r.stdout and out.stat().st_size > 10000
    bad = run(bundle, "scan", "--sim", "--out", tmp_path / "x.obj")
    assert bad.returncode == 2 and "slgui: error:" in bad.stderr


def test_resources_ship_with_the_bundle(bundle):
    internal = bundle.parent / "_internal" / "slgui_resources"
    for rel in ("docs/architecture.md", "profiles/macro-twin.toml", "icons/slgui.svg",
                "firmware/slgui_trigger/slgui_trigger.ino"):
        assert (internal / rel).is_file(), rel


def test_gui_opens_and_closes_cleanly(bundle, tmp_path):
    if not os.environ.get("DISPLAY"):
        pytest.fail("needs a display: run under scripts/run-tests (Xvfb)")
    r = run(bundle, "gui", "--quit-after", "4", timeout=300,
            env={"QT_QPA_PLATFORM": "xcb", "XDG_CONFIG_HOME": str(tmp_path)})
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "Traceback" not in r.stderr
