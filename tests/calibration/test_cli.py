"""``slgui calibrate`` on real Gray-code captures and ``slgui calibrate-intensity``."""
import os

import cv2
import numpy as np
import pytest

from slgui.cli.main import main
from slgui.core.patterns import graycode_set
from slgui.io.lutfile import load_lut
from slgui.io.opencv_yaml import load_opencv_yaml
from slgui.io.patternset import write_pattern_set
from slgui.io.rigfile import load_rig

BOARD = "checker:9x7:75"


def _link_pose(src, dst, ps, names=None, source_index=None):
    """A pose folder of captures named like the pattern images (symlinks, nothing copied)."""
    dst.mkdir(parents=True)
    for k, n in enumerate(ps.names):
        if names is not None and n not in names:
            continue
        j = k if source_index is None else source_index
        os.symlink(src / f"graycode_{j:02d}.png", dst / f"{n}.png")


@pytest.fixture(scope="module")
def folders(realdata, tmp_path_factory):
    data = realdata / "kamino410_procam_graycode_checkerboard" / "sample_data"
    ps = graycode_set(1024, 768)
    root = tmp_path_factory.mktemp("procam")
    write_pattern_set(ps, root / "patterns")
    for i in range(5):
        _link_pose(data / f"capture_{i}", root / "poses" / f"capture_{i}", ps)
    return data, ps, root


def test_calibrate_real_procam_captures(folders, tmp_path, capsys):
    data, ps, root = folders
    out, yml = tmp_path / "rig.json", tmp_path / "rig.yml"
    rc = main(["calibrate", "--patterns", str(root / "patterns"), "--poses", str(root / "poses"),
               "--board", BOARD, "--out", str(out), "--yaml", str(yml), "--name", "kamino"])
    text = capsys.readouterr().out
    assert rc == 0, text
    rig = load_rig(out)
    cal = rig.extra["calibration"]
    assert cal["stereo_rms_px"] <= 0.4 and cal["n_poses"] == 5
    assert rig.extra["metadata"]["rig"] == "kamino"
    assert rig.projector.shape == (768, 1024) and rig.projector.cy > 768
    assert "stereo RMS" in text and "pose capture_4: 63 corners, 63 with projector" in text
    back = load_opencv_yaml(yml)
    assert np.allclose(back.projector.K, rig.projector.K) and np.allclose(back.T, rig.T)


def test_bad_poses_are_skipped_and_too_few_is_an_error(folders, tmp_path, capsys):
    data, ps, root = folders
    poses = tmp_path / "poses"
    _link_pose(data / "capture_0", poses / "a_good", ps)
    _link_pose(data / "capture_1", poses / "b_good", ps)
    _link_pose(data / "capture_2", poses / "c_missing", ps, names=set(ps.names[:30]))
    _link_pose(data / "capture_3", poses / "d_dark", ps, source_index=41)     # all black
    out = tmp_path / "rig.json"
    rc = main(["calibrate", "--patterns", str(root / "patterns"), "--poses", str(poses),
               "--board", BOARD, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and not out.exists()
    assert "skipping pose c_missing" in err and "12 of 42 frames missing" in err
    assert "skipping pose d_dark" in err and "board not found" in err
    assert err.strip().splitlines()[-1] == ("slgui: error: only 2 usable pose(s) of 4; at "
                                            "least 3 are needed")
    assert list(tmp_path.glob("*.json")) == []


def test_wrong_image_size_pose_is_skipped(folders, tmp_path, capsys):
    data, ps, root = folders
    poses = tmp_path / "poses"
    for i in range(3):
        _link_pose(data / f"capture_{i}", poses / f"p{i}", ps)
    small = poses / "p9_small"
    small.mkdir()
    img = np.zeros((240, 320), np.uint8)
    for n in ps.names:
        cv2.imwrite(str(small / f"{n}.png"), img)
    out = tmp_path / "rig.json"
    rc = main(["calibrate", "--patterns", str(root / "patterns"), "--poses", str(poses),
               "--board", BOARD, "--out", str(out), "--projector-model", "linear",
               "--corners", "homography", "--radial", "2", "--zero-tangential"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "skipping pose p9_small" in cap.err and "is 320x240 but the session's camera" in cap.err
    rig = load_rig(out)
    assert not rig.projector.has_distortion and rig.camera.dist[4] == 0 and rig.camera.dist[2] == 0


@pytest.mark.parametrize("argv, words", [
    (["--board", "checker:9x7"], "board spec must be"),
    (["--board", BOARD, "--projector-model", "fisheye"], "unknown lens model"),
])
def test_bad_arguments_exit_2(folders, tmp_path, capsys, argv, words):
    _, _, root = folders
    out = tmp_path / "rig.json"
    rc = main(["calibrate", "--patterns", str(root / "patterns"), "--poses", str(root / "poses"),
               "--out", str(out)] + argv)
    assert rc == 2 and words in capsys.readouterr().err and not out.exists()


# -- calibrate-intensity ------------------------------------------------------------------------
def _gamma(cmd):
    return 6 + 230 * (np.asarray(cmd, float) / 255) ** 2.2


def _write_sweep(folder, rng, lut=None, levels=range(0, 256, 3), reps=2, offset=0.0):
    folder.mkdir(parents=True)
    for lv in levels:
        cmd = lv if lut is None else float(np.rint(lut.encode_float(lv / 255)))
        for r in range(reps):
            img = _gamma(cmd) + offset + rng.normal(0, 0.8, (60, 80))
            cv2.imwrite(str(folder / f"lvl{lv:03d}_{r}.png"), np.clip(np.rint(img), 0, 255).astype(np.uint8))


def test_calibrate_intensity_writes_lut_and_plot(tmp_path, capsys):
    rng = np.random.default_rng(0)
    _write_sweep(tmp_path / "sweep", rng)
    out = tmp_path / "proj.lut.json"
    rc = main(["calibrate-intensity", str(tmp_path / "sweep"), "--out", str(out), "--roi", "40x40"])
    text = capsys.readouterr().out
    assert rc == 0, text
    lut, meta = load_lut(out)
    assert lut.kind == "table" and meta["roi"] == [40, 40]
    assert meta["analysis"]["gamma"]["gamma"] == pytest.approx(2.2, abs=0.05)
    png = out.with_suffix(".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and cv2.imread(str(png)).shape[0] > 300
    assert "linear segment" in text and "gamma 2.2" in text
    # the user captures the sweep again through the LUT: the residual is within +-2.5
    _write_sweep(tmp_path / "verify", rng, lut=lut)
    for k, off in enumerate((0.0, 0.4, -0.3)):
        _write_sweep(tmp_path / "drift" / f"t{10 * k:03d}", rng, levels=(40, 128, 210), reps=1,
                     offset=off)
    out2 = tmp_path / "lut2.json"
    rc = main(["calibrate-intensity", str(tmp_path / "sweep"), "--out", str(out2), "--roi", "40x40",
               "--verify", str(tmp_path / "verify"), "--drift", str(tmp_path / "drift"),
               "--drift-levels", "40,210", "--plot", str(tmp_path / "p.png"), "--kind", "gamma"])
    text = capsys.readouterr().out
    assert rc == 0, text
    _, meta = load_lut(out2)
    assert meta["verify"]["max_abs_residual"] <= 2.5 and "within +-2.5" in text
    assert meta["drift"]["levels"] == [40.0, 210.0] and "drift: level 40" in text
    assert (tmp_path / "p.png").exists()


def test_calibrate_intensity_bad_input(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    out = tmp_path / "lut.json"
    rc = main(["calibrate-intensity", str(tmp_path / "empty"), "--out", str(out)])
    assert rc == 2 and "0 sweep levels found" in capsys.readouterr().err
    rc = main(["calibrate-intensity", str(tmp_path / "nope"), "--out", str(out)])
    assert rc == 2 and "sweep folder not found" in capsys.readouterr().err
    assert not out.exists() and not out.with_suffix(".png").exists()
    _write_sweep(tmp_path / "sweep", np.random.default_rng(1), levels=range(0, 256, 16), reps=1)
    rc = main(["calibrate-intensity", str(tmp_path / "sweep"), "--out", str(out),
               "--drift", str(tmp_path / "sweep")])
    assert rc == 2 and "tMINUTES" in capsys.readouterr().err and not out.exists()


def test_intensity_sweep_pattern_folder(tmp_path, capsys):
    from slgui.io.patternset import load_pattern_set

    lut_file = tmp_path / "lut.json"
    from slgui.core.patterns import IntensityLUT
    from slgui.io.lutfile import save_lut

    save_lut(IntensityLUT(kind="linear", lo=40, hi=210), lut_file)
    rc = main(["intensity-sweep", "--out", str(tmp_path / "sw"), "--projector", "64x48",
               "--step", "51", "--lut", str(lut_file)])
    assert rc == 0, capsys.readouterr().err
    ps = load_pattern_set(tmp_path / "sw")
    assert ps.names == ("lvl000", "lvl051", "lvl102", "lvl153", "lvl204", "lvl255")
    lo = cv2.imread(str(tmp_path / "sw" / "lvl000.png"), cv2.IMREAD_GRAYSCALE)
    hi = cv2.imread(str(tmp_path / "sw" / "lvl255.png"), cv2.IMREAD_GRAYSCALE)
    assert lo.shape == (48, 64) and (lo == 40).all() and (hi == 210).all()
    rc = main(["intensity-sweep", "--out", str(tmp_path / "sw"), "--step", "0"])
    assert rc == 2 and "step must be >= 1" in capsys.readouterr().err
