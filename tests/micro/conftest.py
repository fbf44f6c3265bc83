"""Micro-twin fixtures: one small stage-moved dot-grid calibration, run through the CLI
(``slgui calibrate-micro --sim``) once per session and shared by the twin tests."""
from __future__ import annotations

import argparse

import pytest

# the small micro twin every twin test uses: same optics, reduced resolutions
TWIN_ARGS = ["--camera", "160x160", "--projector", "256x192", "--levels", "3",
             "--focus-step", "0.004", "--focus-tilt", "2"]


def twin_namespace(**kw):
    ns = argparse.Namespace(camera="160x160", projector="256x192", seed=0, no_noise=False,
                            jitter=0.0, focus_tilt=2.0, preset="multifreq-xy", positions=20,
                            stage_step=0.01, levels=3, focus_step=0.004, max_dots=30)
    for k, v in kw.items():
        setattr(ns, k, v)
    return ns


@pytest.fixture(scope="session")
def micro_rig_file(tmp_path_factory):
    from slgui.cli.main import main

    out = tmp_path_factory.mktemp("micro") / "micro_rig.json"
    rc = main(["calibrate-micro", "--sim", *TWIN_ARGS, "--out", str(out)])
    assert rc == 0 and out.is_file()
    return out


@pytest.fixture(scope="session")
def micro_twin():
    from slgui.cli.cmd_micro import _twin

    return _twin(twin_namespace())
