"""CLI: ``slgui fuse``, ``slgui calibrate-micro --sim`` and the micro experiment commands."""
from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from slgui.cli.main import main

from .conftest import TWIN_ARGS
from .synth import blur_stack, slope_depth, texture, to_u8


@pytest.fixture()
def stack_dir(tmp_path):
    shape, K = (96, 128), 6
    tex = texture(shape, seed=9, scale=1.2)
    st = blur_stack(tex, slope_depth(shape, K), K)
    d = tmp_path / "stack"
    d.mkdir()
    for k, s in enumerate(st):
        cv2.imwrite(str(d / f"slice_{k:02d}.png"), to_u8(s))
    return d, tex, st


@pytest.mark.parametrize("method", ["pyramid", "pixel"])
def test_fuse_writes_the_fused_image_and_index_map(stack_dir, tmp_path, capsys, method):
    d, tex, st = stack_dir
    out, idx = tmp_path / "fused.png", tmp_path / "index.png"
    rc = main(["fuse", "--stack", str(d), "--out", str(out), "--index-map", str(idx),
               "--method", method, "--no-align"])
    assert rc == 0
    fused = cv2.imread(str(out), cv2.IMREAD_UNCHANGED).astype(float) / 255
    m = (slice(8, -8), slice(8, -8))
    err = np.sqrt(np.mean((fused - tex)[m] ** 2))
    best = min(np.sqrt(np.mean((s - tex)[m] ** 2)) for s in st)
    assert err < 0.4 * best
    im = cv2.imread(str(idx), cv2.IMREAD_UNCHANGED)
    assert im.dtype == np.uint16 and im.shape == tex.shape
    # the index map rises left to right with the surface
    assert np.median(im[:, -20:]) > np.median(im[:, :20])
    assert "fused 6 slices" in capsys.readouterr().out


def test_fuse_aligns_a_shifted_stack(stack_dir, tmp_path):
    d, tex, st = stack_dir
    for k, p in enumerate(sorted(d.iterdir())):      # a hand-held wobble of a pixel or two
        M = np.float32([[1, 0, 0.6 * (k - 2)], [0, 1, -0.4 * (k - 2)]])
        img = cv2.warpAffine(cv2.imread(str(p), cv2.IMREAD_UNCHANGED), M, (128, 96),
                             borderMode=cv2.BORDER_REFLECT)
        cv2.imwrite(str(p), img)
    out = tmp_path / "fused.png"
    assert main(["fuse", "--stack", str(d), "--out", str(out), "--motion", "translation"]) == 0
    assert out.is_file()


def test_fuse_rejects_bad_stacks_without_writing(tmp_path, capsys):
    one = tmp_path / "one"
    one.mkdir()
    cv2.imwrite(str(one / "a.png"), np.zeros((20, 20), np.uint8))
    out = tmp_path / "f.png"
    assert main(["fuse", "--stack", str(one), "--out", str(out)]) == 2
    assert "at least 2 images" in capsys.readouterr().err
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    cv2.imwrite(str(mixed / "a.png"), np.zeros((20, 20), np.uint8))
    cv2.imwrite(str(mixed / "b.png"), np.zeros((20, 24), np.uint8))
    assert main(["fuse", "--stack", str(mixed), "--out", str(out)]) == 2
    assert "mixed sizes" in capsys.readouterr().err
    (mixed / "c.png").write_bytes(b"not an image")
    assert main(["fuse", "--stack", str(tmp_path / "nope"), "--out", str(out)]) == 2
    assert main(["fuse", "--stack", str(one), "--out", str(tmp_path / "f.txt")]) == 2
    assert not out.exists()


def test_calibrate_micro_writes_a_micro_rig_file(micro_rig_file):
    d = json.loads(micro_rig_file.read_text())
    mic = d["microscope"]
    assert {"camera", "projector", "stage_axis_grid", "rms_px"} <= set(mic)
    assert mic["camera"]["width"] == 160 and d["camera"]["width"] == 160
    assert d["metadata"]["rig"] == "micro-twin"


def test_calibrate_micro_needs_an_existing_output_folder(tmp_path, capsys):
    rc = main(["calibrate-micro", "--sim", *TWIN_ARGS, "--positions", "2",
               "--out", str(tmp_path / "missing" / "rig.json")])
    assert rc == 2 and "does not exist" in capsys.readouterr().err


def test_experiment_commands_print_tables_and_save_plots(micro_rig_file, tmp_path, capsys):
    for cmd, extra in (("micro-plane", ["--steps", "2", "--step", "0.1"]),
                       ("micro-dots", ["--steps", "2", "--step", "0.1"]),
                       ("micro-coin", ["--ply", str(tmp_path / "coin.ply")])):
        plot = tmp_path / f"{cmd}.png"
        rc = main([cmd, "--sim", *TWIN_ARGS, "--rig", str(micro_rig_file), "--plot", str(plot), *extra])
        out = capsys.readouterr().out
        assert rc == 0, cmd
        img = cv2.imread(str(plot))
        assert img is not None and img.shape[0] > 100, cmd
        assert "thesis" in out or cmd == "micro-coin"
        if cmd == "micro-plane":
            assert "rms_z_um" in out and "thesis_mean_rms_z_um: 9.5200" in out
        if cmd == "micro-dots":
            assert "rms_y_um" in out and "thesis_rms_y_um: 8.6500" in out
        if cmd == "micro-coin":
            assert "reg_err_um" in out and (tmp_path / "coin.ply").stat().st_size > 1000


def test_experiment_commands_check_the_rig(tmp_path, capsys):
    from slgui.core.lens import Lens
    from slgui.core.rig import Rig
    from slgui.io.rigfile import save_rig

    K = np.array([[1000.0, 0, 80], [0, 1000, 80], [0, 0, 1]])
    plain = Rig(Lens(160, 160, K), Lens(256, 192, K), np.eye(3), [1.0, 0, 0])
    path = tmp_path / "plain.json"
    save_rig(plain, path)
    rc = main(["micro-plane", "--sim", *TWIN_ARGS, "--rig", str(path), "--plot", str(tmp_path / "p.png")])
    assert rc == 2 and "not a micro calibration" in capsys.readouterr().err
    rc = main(["micro-plane", "--sim", *TWIN_ARGS, "--rig", str(path), "--plot", str(tmp_path / "p.jpg")])
    assert rc == 2 and ".png" in capsys.readouterr().err


def test_fuse_glob_selects_the_slices(stack_dir, tmp_path, capsys):
    d, tex, st = stack_dir
    cv2.imwrite(str(d / "expected.png"), np.zeros((96, 128), np.uint8))   # not a slice
    out = tmp_path / "fused.png"
    assert main(["fuse", "--stack", str(d), "--glob", "slice_*", "--out", str(out), "--no-align"]) == 0
    assert "fused 6 slices" in capsys.readouterr().out
