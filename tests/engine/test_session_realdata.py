"""A session of real captures (kamino410/procam-calibration, pose 0: 42 Gray-code frames of
a 1280x1024 camera, with the published calibration file) saves losslessly and re-processes
to exactly the result of the direct pipeline run on the original files. (The published
projector parameters come from an older parameter set, README.txt, so the comparison is
of the decoded camera->projector correspondence and of the pipeline output as a whole.)"""
import numpy as np
import pytest

from slgui.core.patterns import graycode_set
from slgui.core.pipeline import reconstruct
from slgui.io.images import read_grey
from slgui.io.opencv_yaml import load_opencv_yaml
from slgui.io.session import load_session, reprocess, save_session

pytestmark = pytest.mark.realdata


def test_real_capture_session_round_trip(realdata, tmp_path):
    d = realdata / "kamino410_procam_graycode_checkerboard" / "sample_data"
    ps = graycode_set(1024, 768)
    # a 320x256 window of the real frames (decoding all 1.3 Mpx takes ~20 s); cropping
    # only moves the principal point, so the cropped rig is exact for the window
    x0, y0, w, h = 480, 384, 320, 256
    frames = {n: read_grey(d / "capture_0" / f"graycode_{k:02d}.png")[y0:y0 + h, x0:x0 + w].copy()
              for k, n in enumerate(ps.names)}
    full = load_opencv_yaml(d / "calibration_result.xml", camera_size=(1280, 1024),
                            projector_size=(1024, 768))
    K = full.camera.K.copy()
    K[0, 2] -= x0
    K[1, 2] -= y0
    rig = full.with_(camera=full.camera.with_(width=w, height=h, K=K))
    direct = reconstruct(rig, ps, frames)
    assert direct.corr.valid.mean() > 0.3                 # the lit board decodes
    path = save_session(tmp_path / "real", rig=rig, patterns=ps,
                        scans=[{"frames": frames, "meta": {"source": "kamino410 capture_0"}}],
                        settings={"note": "real captures"})
    s = load_session(path)
    got = s.scans[0].frames
    assert all(got[n].dtype == frames[n].dtype and np.array_equal(got[n], frames[n]) for n in ps.names)
    assert np.allclose(s.rig.camera.K, rig.camera.K) and s.settings["note"] == "real captures"
    again = reprocess(s, 0)
    for ch in ("u", "v"):
        assert np.array_equal(again.corr.coords[ch], direct.corr.coords[ch], equal_nan=True)
    assert np.array_equal(again.corr.valid, direct.corr.valid)
    assert np.array_equal(again.points, direct.points, equal_nan=True)
    assert np.array_equal(again.valid, direct.valid)
