"""Projector-camera calibration on real Gray-code captures (kamino410/procam-calibration).

Five poses of a 9x7-corner, 75 mm chessboard under a 1024x768 pixel-level Gray code
(OpenCV GrayCodePattern layout: frames 00..39 = 10 column bits then 10 row bits, MSB
first, each followed by its inverse; 40 white, 41 black). Hard reference (README.txt):
the published camera intrinsics from the five white frames. The projector result is
compared with the README's independent re-implementation (fx ~ 1895.6, cy ~ 850, stereo
RMS 0.311); the published projector numbers come from an unknown older parameter set.
"""
import numpy as np
import pytest

from slgui.core.calibration import BoardSpec, CalibrationOptions, CalibrationSession
from slgui.core.patterns import graycode_set
from slgui.io.images import read_grey
from slgui.io.opencv_yaml import load_opencv_yaml

PUB_CAM = dict(fx=3452.3929, fy=3449.9243, cx=587.17315, cy=521.44603)
PUB_DIST = (-0.222265, -0.866133, -0.000727839, -0.00168839, 3.12546)


def _data(realdata):
    return realdata / "kamino410_procam_graycode_checkerboard" / "sample_data"


def _frames(d, pose, ps):
    # names map by position: ug_b9, ug_b9i, ..., vg_b0i, white, black == graycode_00..41
    return {n: read_grey(d / f"capture_{pose}" / f"graycode_{k:02d}.png")
            for k, n in enumerate(ps.names)}


@pytest.fixture(scope="module")
def procam(realdata):
    d = _data(realdata)
    ps = graycode_set(1024, 768)
    s = CalibrationSession(BoardSpec.parse("checker:9x7:75"), ps)
    recs = [s.add_pose(_frames(d, i, ps), name=f"capture_{i}") for i in range(5)]
    return d, ps, s, recs


@pytest.mark.parametrize("subpix", [0, 11])
def test_camera_intrinsics_from_the_white_frames(realdata, subpix):
    d = _data(realdata)
    s = CalibrationSession(BoardSpec.parse("checker:9x7:75"),
                           options=CalibrationOptions(subpix_max_half=subpix))
    for i in range(5):
        s.add_camera_view(read_grey(d / f"capture_{i}" / "graycode_40.png"), name=f"c{i}")
    res = s.solve()
    K, dist = res.camera.K, res.camera.dist
    got = dict(fx=K[0, 0], fy=K[1, 1], cx=K[0, 2], cy=K[1, 2])
    if subpix == 0:
        # the detector's own corners, as the upstream script: every printed digit
        for k, v in PUB_CAM.items():
            assert got[k] == pytest.approx(v, abs=5e-4), k
        assert np.allclose(dist, PUB_DIST, rtol=1e-4, atol=1e-7)
        assert res.camera_rms == pytest.approx(0.31626, abs=1e-4)
    else:
        # our cornerSubPix refinement: lower RMS, same lens within 0.1 % / 2 px
        assert res.camera_rms < 0.31626
        for k in ("fx", "fy"):
            assert got[k] == pytest.approx(PUB_CAM[k], rel=1e-3)
        for k in ("cx", "cy"):
            assert got[k] == pytest.approx(PUB_CAM[k], abs=2.0)


def test_every_corner_gets_a_projector_coordinate(procam):
    _, _, s, recs = procam
    for r in recs:
        assert r.n_camera == 63 and r.n_projector == 63, r.summary()
        assert r.board_source == "white" and not r.warnings
        # the board is planar, so camera and projector corners fit a homography closely
        assert r.projector_plane_rms < 0.5
        pts = r.projector_points
        assert (pts[:, 0] > 0).all() and (pts[:, 0] < 1024).all() and (pts[:, 1] < 768).all()
    cov = s.coverage()
    assert 0 < cov["projector"].hull_fraction < cov["projector"].cell_fraction <= 1


def test_full_projector_camera_calibration(procam):
    d, _, s, _ = procam
    res = s.solve()
    assert res.stereo_rms <= 0.4
    assert res.camera_rms < 0.4 and res.projector_rms < 0.3
    p = res.projector
    # the README's re-implementation: fx 1895.57 fy 1895.84 cx 483.96 cy 849.84
    assert p.fx == pytest.approx(1895.6, rel=0.01) and p.fy == pytest.approx(1895.8, rel=0.01)
    assert p.cx == pytest.approx(484, abs=30)
    # DLP: principal point far below the image centre (384), beyond the bottom edge
    assert p.cy > 768
    T = res.rig.T
    assert np.allclose(T, (94.2, -626.0, -238.2), atol=6.0)
    pub = load_opencv_yaml(d / "calibration_result.xml", projector_size=(1024, 768))
    assert np.degrees(np.arccos((np.trace(pub.R.T @ res.rig.R) - 1) / 2)) < 10
    meta = res.rig.extra["calibration"]
    assert meta["n_poses"] == 5 and meta["board"]["spec"] == "checker:9x7:75"
    assert len(meta["poses"]) == 5 and "std" in meta and meta["stereo_rms_px"] <= 0.4


def test_leave_one_pose_out_spread_of_projector_K(procam, capsys):
    _, _, s, _ = procam
    loo = s.leave_one_out()
    sp = loo["spread"]
    with capsys.disabled():
        print("\nkamino leave-one-pose-out projector K spread (std px): "
              + ", ".join(f"{k.split('.')[1]} {sp[k]:.1f}" for k in
                          ("projector.fx", "projector.fy", "projector.cx", "projector.cy")))
    assert len(loo["poses"]) == 5
    for k in ("projector.fx", "projector.fy"):
        assert 0 < sp[k] < 0.03 * 1895        # five poses: a few percent at most
    assert all(r["stereo_rms_px"] < 0.45 for r in loo["poses"])
    assert s.last_result is not None and len(s.last_result.names) == 5    # state restored


def test_direct_sampling_is_worse_on_pixel_gray_codes(procam):
    """Direct sampling inherits the Gray code's pixel quantisation at each corner; the
    local homography averages a patch (Moreno & Taubin). (With the decoder tolerating one
    ambiguous boundary bit, both methods now reach every corner of this pose.)"""
    d, ps, _, recs = procam
    s = CalibrationSession(BoardSpec.parse("checker:9x7:75"), ps,
                           CalibrationOptions(corner_method="direct"))
    r = s.add_pose(_frames(d, 0, ps), name="capture_0")
    assert r.projector.method == "direct"
    assert recs[0].n_projector == 63 and r.n_projector >= 60
    assert r.projector_plane_rms > 1.2 * recs[0].projector_plane_rms
