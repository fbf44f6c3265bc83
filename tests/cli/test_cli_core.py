"""CLI contract of issue 2: patterns -> simulate -> decode round trip, scan --sim, and bad
input exiting 2 with a one-line reason and no partial output."""
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from slgui.cli.main import main
from slgui.io.pointcloud import read_ply
from slgui.io.rigfile import save_rig
from slgui.sim import TwinRig


def run(*args):
    return subprocess.run([sys.executable, "-m", "slgui", *map(str, args)], capture_output=True,
                          text=True, timeout=600)


@pytest.fixture(scope="module")
def captured(tmp_path_factory):
    """A small twin rig, its pattern folder and rendered captures (through the CLI)."""
    d = tmp_path_factory.mktemp("cli")
    twin = TwinRig.macro(camera=(160, 120), seed=3)
    save_rig(twin.rig, d / "rig.json", name="twin-160")
    assert main(["patterns", "--out", str(d / "pat"), "--preset", "multifreq"]) == 0
    assert main(["simulate", "--rig", str(d / "rig.json"), "--patterns", str(d / "pat"),
                 "--scene", "sphere", "--out", str(d / "frames")]) == 0
    return d, twin


def test_patterns_folder_is_self_describing(captured):
    d, _ = captured
    m = json.loads((d / "pat" / "manifest.json").read_text())
    files = sorted(p.name for p in (d / "pat").iterdir())
    assert len(files) == len(m["frames"]) + 1
    assert all((d / "pat" / f["file"]).is_file() for f in m["frames"])


def test_decode_round_trip_prints_summary(captured, capsys):
    d, twin = captured
    out = d / "cloud.ply"
    assert main(["decode", "--rig", str(d / "rig.json"), "--patterns", str(d / "pat"),
                 "--frames", str(d / "frames"), "--out", str(out)]) == 0
    line = capsys.readouterr().out.strip()
    assert "points" in line and "coverage" in line and len(line.splitlines()) == 1
    ply = read_ply(out)
    z = ply["z"]
    assert len(z) > 3000 and 300 < np.median(z) < 360


def test_scan_sim_prints_accuracy(tmp_path):
    r = run("scan", "--sim", "--scene", "plane", "--camera", "160x120", "--out", tmp_path / "p.stl")
    assert r.returncode == 0, r.stderr
    assert "RMS" in r.stdout and "coverage" in r.stdout
    assert (tmp_path / "p.stl").stat().st_size > 84


def test_version():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.startswith("slgui ")


@pytest.mark.parametrize("case", ["missing-frame", "size-mismatch", "corrupt", "bad-rig",
                                  "bad-suffix", "no-manifest", "rig-projector-size"])
def test_decode_bad_input_exits_2_without_output(captured, tmp_path, case):
    d, twin = captured
    frames = tmp_path / "frames"
    shutil.copytree(d / "frames", frames)
    rig, pat, out = d / "rig.json", d / "pat", tmp_path / "out.ply"
    first = sorted(frames.iterdir())[0]
    expect = {"missing-frame": "missing", "size-mismatch": "but", "corrupt": "corrupt",
              "bad-rig": "rig file", "bad-suffix": ".ply or .stl", "no-manifest": "manifest",
              "rig-projector-size": "projector"}[case]
    if case == "missing-frame":
        first.unlink()
    elif case == "size-mismatch":
        import cv2
        img = cv2.imread(str(first), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(first), img[:-2])
    elif case == "corrupt":
        first.write_bytes(b"\x89PNG garbage")
    elif case == "bad-rig":
        rig = tmp_path / "rig.json"
        rig.write_text('{"camera": 1}')
    elif case == "bad-suffix":
        out = tmp_path / "out.xyz"
    elif case == "no-manifest":
        pat = tmp_path / "nopat"
        pat.mkdir()
    elif case == "rig-projector-size":
        small = TwinRig.macro(camera=(160, 120), projector=(800, 600)).rig
        rig = tmp_path / "rig2.json"
        save_rig(small, rig)
    r = run("decode", "--rig", rig, "--patterns", pat, "--frames", frames, "--out", out)
    assert r.returncode == 2, (r.stdout, r.stderr)
    err = r.stderr.strip()
    assert err.startswith("slgui: error:") and len(err.splitlines()) == 1 and expect in err, err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]   # no temp left


def test_patterns_refuses_non_empty_output(tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "keep.txt").write_text("")
    r = run("patterns", "--out", tmp_path / "x")
    assert r.returncode == 2 and "not empty" in r.stderr
    r = run("patterns", "--out", tmp_path / "y", "--width", "0")
    assert r.returncode == 2 and "positive" in r.stderr and not (tmp_path / "y").exists()


def test_patterns_with_an_intensity_lut_file(tmp_path):
    from slgui.core.patterns import IntensityLUT, PatternSet
    from slgui.io.lutfile import save_lut

    lut = IntensityLUT(kind="gamma", gamma=2.2, lo=30, hi=220)
    save_lut(lut, tmp_path / "proj.lut.json")
    assert main(["patterns", "--out", str(tmp_path / "p"), "--width", "64", "--height", "48",
                 "--preset", "thesis", "--lut", str(tmp_path / "proj.lut.json")]) == 0
    m = json.loads((tmp_path / "p" / "manifest.json").read_text())
    assert PatternSet.from_manifest(m).lut == lut.to_dict()
    (tmp_path / "bare.json").write_text(json.dumps(lut.to_dict()))     # not a LUT file
    r = run("patterns", "--out", tmp_path / "q", "--lut", tmp_path / "bare.json")
    assert r.returncode == 2 and "LUT file" in r.stderr and not (tmp_path / "q").exists()
