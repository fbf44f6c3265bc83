"""LUT files and OpenCV FileStorage interchange (atomic writes, clear errors)."""
import json

import cv2
import numpy as np
import pytest

from slgui.core.lens import Lens
from slgui.core.patterns import IntensityLUT
from slgui.core.rig import Rig
from slgui.io.lutfile import load_lut, save_lut
from slgui.io.opencv_yaml import (RIG_STYLES, load_camera_yaml, load_opencv_yaml,
                                  rig_to_opencv_text, save_camera_yaml, save_opencv_yaml)


def _rig():
    cam = Lens(1280, 1024, [[3450, 0, 587.2], [0, 3449.9, 521.4], [0, 0, 1]],
               [-0.22, -0.87, -7e-4, -1.7e-3, 3.1])
    prj = Lens(1024, 768, [[1895.6, 0, 484.0], [0, 1895.8, 849.8], [0, 0, 1]], [0.01, 0, 0, 0, 0])
    R = cv2.Rodrigues(np.array([0.078, -0.01, 0.009]))[0]
    return Rig(cam, prj, R, [94.2, -626.0, -238.2],
               extra={"calibration": {"camera_rms_px": 0.31, "projector_rms_px": 0.2,
                                      "stereo_rms_px": 0.27}})


def test_lut_file_round_trip_and_bridge(tmp_path):
    table = np.clip(np.linspace(0, 255, 256) ** 1.1 / 255 ** 0.1, 0, 255)
    lut = IntensityLUT(kind="table", table=table)
    p = tmp_path / "proj.lut.json"
    save_lut(lut, p, {"kind": "table", "noise": float("nan"), "curve": np.arange(3)})
    back, meta = load_lut(p)
    assert back.kind == "table" and np.allclose(back.table, table, atol=1e-4)
    assert meta["noise"] is None and meta["curve"] == [0, 1, 2]        # JSON-safe
    assert back.to_dict()["kind"] == "table"             # what the pattern manifest stores
    g = IntensityLUT(kind="gamma", gamma=2.2, lo=10, hi=240)
    save_lut(g, p)
    assert load_lut(p)[0].gamma == 2.2 and list(tmp_path.iterdir()) == [p]   # no temp files


def test_lut_file_errors(tmp_path):
    with pytest.raises(ValueError, match="LUT file not found"):
        load_lut(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="unreadable"):
        load_lut(bad)
    bad.write_text(json.dumps({"format": "other"}))
    with pytest.raises(ValueError, match="not an slgui intensity-LUT file"):
        load_lut(bad)
    bad.write_text(json.dumps({"format": "slgui-intensity-lut", "version": 1,
                               "lut": {"kind": "table", "table": [1, 0]}}))
    with pytest.raises(ValueError, match="256 entries"):
        load_lut(bad)
    with pytest.raises(FileNotFoundError):
        save_lut(IntensityLUT(), tmp_path / "missing" / "x.json")


@pytest.mark.parametrize("style", RIG_STYLES)
@pytest.mark.parametrize("ext", [".yml", ".xml"])
def test_opencv_rig_round_trip(tmp_path, style, ext):
    rig = _rig()
    p = tmp_path / f"rig{ext}"
    save_opencv_yaml(rig, p, style)
    sizes = {} if style != "kamino" else {"projector_size": (1024, 768)}
    back = load_opencv_yaml(p, **sizes)
    assert back.camera.shape == (1024, 1280) and back.projector.shape == (768, 1024)
    for a, b in ((back.camera, rig.camera), (back.projector, rig.projector)):
        assert np.allclose(a.K, b.K, rtol=1e-12) and np.allclose(a.dist, b.dist, rtol=1e-12)
    assert np.allclose(back.R, rig.R, atol=1e-12) and np.allclose(back.T, rig.T)
    assert back.extra["imported_from"]["style"] == style
    # the file is plain OpenCV FileStorage
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)
    key = {"procam": "cam_K", "kamino": "cam_int", "stereo": "M1"}[style]
    assert np.allclose(fs.getNode(key).mat(), rig.camera.K)
    fs.release()


def test_import_published_files(realdata):
    kam = realdata / "kamino410_procam_graycode_checkerboard" / "sample_data" / "calibration_result.xml"
    with pytest.raises(ValueError, match="projector image size not in the file"):
        load_opencv_yaml(kam)
    rig = load_opencv_yaml(kam, projector_size=(1024, 768))
    assert rig.camera.shape == (1024, 1280) and rig.camera.fx == pytest.approx(3452.3929, abs=1e-3)
    assert rig.T[1] == pytest.approx(-630.457, abs=1e-3)
    cam = load_camera_yaml(realdata / "opencv_chessboard_9x6_stereo" / "opencv_reference"
                           / "left_intrinsics.yml")
    assert cam.shape == (480, 640) and cam.fx == pytest.approx(535.91573, abs=1e-4)
    assert cam.dist[4] == pytest.approx(0.238392, abs=1e-6)


def test_camera_yaml_and_errors(tmp_path):
    lens = _rig().camera
    p = tmp_path / "cam.yaml"
    save_camera_yaml(lens, p, rms=0.3)
    back = load_camera_yaml(p)
    assert np.allclose(back.K, lens.K) and np.allclose(back.dist, lens.dist)
    with pytest.raises(ValueError, match=".yml, .yaml or .xml"):
        save_opencv_yaml(_rig(), tmp_path / "rig.json")
    with pytest.raises(ValueError, match="OpenCV file not found"):
        load_opencv_yaml(tmp_path / "none.yml")
    junk = tmp_path / "junk.yml"
    junk.write_text("%YAML:1.0\n---\nfoo: 1\n")
    with pytest.raises(ValueError, match="no rig found"):
        load_opencv_yaml(junk)
    with pytest.raises(ValueError, match="no camera_matrix"):
        load_camera_yaml(junk)
    rational = tmp_path / "rational.yml"
    fs = cv2.FileStorage(str(rational), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", lens.K)
    fs.write("distortion_coefficients", np.array([0.1, 0, 0, 0, 0, 0.2, 0, 0]))
    fs.write("image_width", 1280)
    fs.write("image_height", 1024)
    fs.release()
    with pytest.raises(ValueError, match="only k1 k2 p1 p2 k3"):
        load_camera_yaml(rational)
    assert "cam_error" in rig_to_opencv_text(_rig())
