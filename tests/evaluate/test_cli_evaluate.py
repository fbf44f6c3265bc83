"""``slgui evaluate`` and ``slgui compensate``: twin runs, captured-scan folders, bad input."""
import json

import numpy as np
import pytest

from slgui.cli.main import main
from slgui.cli.twin_runs import TwinScanner, make_twin
from slgui.core.compensate import build_xyz_compensation, compensation_of
from slgui.io.images import write_image
from slgui.io.patternset import write_pattern_set
from slgui.io.pointcloud import read_ply, write_ply
from slgui.io.rigfile import load_rig, save_rig
from slgui.sim import scenes

CAM = ["--camera", "160x120"]


def test_plane_z_sim_writes_plot_and_json(tmp_path, capsys):
    rc = main(["evaluate", "plane-z", "--sim", *CAM, "--range", "0.1", "--step", "0.1",
               "--plot", str(tmp_path / "p.png"), "--json", str(tmp_path / "p.json")])
    assert rc == 0
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    d = json.loads((tmp_path / "p.json").read_text())
    assert d["summary"]["positions"] == 3 and len(d["positions"]) == 3
    assert "RMS error max" in capsys.readouterr().out


def test_captured_scan_folders(tmp_path, capsys):
    """The real-hardware path: pattern folder + rig file + frames per stage offset."""
    twin = make_twin("macro", "160x120")
    sc = TwinScanner(twin)
    write_pattern_set(sc.ps, tmp_path / "patterns")
    save_rig(twin.rig, tmp_path / "rig.json")
    plane = scenes.plane(point=(0.0, 0.0, 356.0))
    for o in (-0.5, 0.0, 0.5):
        d = tmp_path / "scans" / f"{o:+.1f}"
        d.mkdir(parents=True)
        for name, img in sc.frames(twin.view(plane, o)).items():
            write_image(d / f"{name}.png", img)
    rc = main(["evaluate", "plane-z", "--rig", str(tmp_path / "rig.json"), "--patterns",
               str(tmp_path / "patterns"), "--scans", str(tmp_path / "scans"),
               "--json", str(tmp_path / "r.json")])
    assert rc == 0
    d = json.loads((tmp_path / "r.json").read_text())
    assert [p["offset_mm"] for p in d["positions"]] == [-0.5, 0.0, 0.5]
    # expected planes come from the reference scan moved by the stage travel
    assert d["summary"]["rms_max"] < 0.1
    block = scenes.step_block()
    fr = tmp_path / "block"
    fr.mkdir()
    for name, img in sc.frames(twin.view(block)).items():
        write_image(fr / f"{name}.png", img)
    rc = main(["evaluate", "step-block", "--rig", str(tmp_path / "rig.json"), "--patterns",
               str(tmp_path / "patterns"), "--frames", str(fr), "--certified", "1.0,2.5,5.0"])
    assert rc == 0
    out = capsys.readouterr().out
    for h in ("step_1: certified 1 mm, measured 1.0", "step_2.5: certified 2.5 mm, measured 2.",
              "step_5: certified 5 mm, measured "):
        assert h in out, out


def test_compensate_build_phase_and_apply(tmp_path, capsys):
    rig_out = tmp_path / "rig.json"
    rc = main(["compensate", "build", "phase", "--sim", *CAM, "--out", str(rig_out)])
    assert rc == 0
    assert "validation plane RMS" in capsys.readouterr().out
    assert compensation_of(load_rig(rig_out))[0] is not None


def _xyz_rig(tmp_path):
    twin = make_twin("macro", "160x120")
    rng = np.random.default_rng(0)
    W = np.stack(np.meshgrid(np.linspace(-30, 30, 7), np.linspace(-20, 20, 5),
                             np.linspace(340, 370, 4), indexing="ij"), -1).reshape(-1, 3)
    M = W + 0.02 * np.sin(W / 15.0) + rng.normal(0, 0.001, W.shape)
    ref = tmp_path / "ref.csv"
    ref.write_text("X,Y,Z,Xs,Ys,Zs\n" + "\n".join(",".join(f"{v:.6f}" for v in np.r_[w, m])
                                                   for w, m in zip(W, M)) + "\n")
    save_rig(twin.rig, tmp_path / "rig.json")
    return ref, W, M


def test_compensate_build_xyz_from_reference_and_apply_cloud(tmp_path, capsys):
    ref, W, M = _xyz_rig(tmp_path)
    out = tmp_path / "comp.json"
    assert main(["compensate", "build", "xyz", "--reference", str(ref), "--rig",
                 str(tmp_path / "rig.json"), "--method", "tps", "--out", str(out)]) == 0
    table = compensation_of(load_rig(out))[1]
    assert table.method == "tps" and len(table.measured) == len(W)
    inside = M[::3] * 0.999 + 0.001 * M.mean(0)
    write_ply(tmp_path / "in.ply", inside)
    assert main(["compensate", "apply", "--rig", str(out), "--points", str(tmp_path / "in.ply"),
                 "--out", str(tmp_path / "out.ply")]) == 0
    d = read_ply(tmp_path / "out.ply")
    assert len(d["x"]) == len(inside)
    corrected = np.stack([d["x"], d["y"], d["z"]], 1)
    expected = build_xyz_compensation(W, M, "tps").apply(inside)
    np.testing.assert_allclose(corrected, expected, atol=1e-3)
    # a cloud reaching outside the reference volume: clear error, no output file
    far = np.vstack([inside, [[0.0, 0.0, 500.0]]])
    write_ply(tmp_path / "far.ply", far)
    capsys.readouterr()
    assert main(["compensate", "apply", "--rig", str(out), "--points", str(tmp_path / "far.ply"),
                 "--out", str(tmp_path / "far_out.ply")]) == 2
    assert "reference volume does not cover" in capsys.readouterr().err
    assert not (tmp_path / "far_out.ply").exists()
    assert main(["compensate", "apply", "--rig", str(out), "--points", str(tmp_path / "far.ply"),
                 "--outside", "nan", "--out", str(tmp_path / "far_out.ply")]) == 0
    assert len(read_ply(tmp_path / "far_out.ply")["x"]) == len(inside)


@pytest.mark.parametrize("argv,msg", [
    (["evaluate", "plane-z"], "choose --sim or captured scans"),
    (["evaluate", "stability", "--sim", "--interval", "10", "--duration", "5"],
     "duration >= interval"),
    (["evaluate", "plane-z", "--scans", "nowhere", "--rig", "r.json", "--patterns", "p"],
     "scans folder not found"),
    (["evaluate", "xy-grid", "--sim", "--grid", "12by10"], "COLSxROWS"),
    (["compensate", "build", "xyz"], "needs --sim, --reference CSV or --scans"),
    (["compensate", "apply", "--rig", "missing.json", "--out", "o.ply"], "rig file not found"),
])
def test_bad_input_exits_2(argv, msg, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1
    assert not any(tmp_path.iterdir())


def test_too_few_and_planar_reference_points(tmp_path, capsys):
    _, W, M = _xyz_rig(tmp_path)
    few = tmp_path / "few.csv"
    few.write_text("X,Y,Z,Xs,Ys,Zs\n" + "\n".join(",".join(f"{v:.4f}" for v in np.r_[w, m])
                                                   for w, m in zip(W[:5], M[:5])) + "\n")
    out = tmp_path / "o.json"
    assert main(["compensate", "build", "xyz", "--reference", str(few), "--rig",
                 str(tmp_path / "rig.json"), "--out", str(out)]) == 2
    assert "too few reference points" in capsys.readouterr().err
    flat = tmp_path / "flat.csv"
    sel = np.isclose(W[:, 2], 340.0)
    flat.write_text("X,Y,Z,Xs,Ys,Zs\n" + "\n".join(",".join(f"{v:.4f}" for v in np.r_[w, w])
                                                    for w in W[sel]) + "\n")
    assert main(["compensate", "build", "xyz", "--reference", str(flat), "--rig",
                 str(tmp_path / "rig.json"), "--out", str(out)]) == 2
    assert "do not span a volume" in capsys.readouterr().err
    assert not out.exists()
