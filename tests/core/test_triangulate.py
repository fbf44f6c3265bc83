"""Triangulation against exact synthetic geometry (distorted camera and projector)."""
import math

import cv2
import numpy as np
import pytest

from slgui.core.decode import Correspondence
from slgui.core.lens import Lens
from slgui.core.rig import Rig
from slgui.core.triangulate import triangulate, triangulate_coordinate, triangulate_rays


def make_rig(proj_dist=(0.05, -0.02, 0.002, 0.001, 0.0)):
    cam = Lens(160, 120, [[200, 0, 80], [0, 200, 60], [0, 0, 1]], [-0.2, 0.1, 0.001, -0.001, 0])
    proj = Lens(1024, 768, [[2600, 0, 512], [0, 2600, 760], [0, 0, 1]], proj_dist)
    R, _ = cv2.Rodrigues(np.array([0.02, -0.12, 0.01]))
    return Rig(cam, proj, R, [60.0, 2.0, 5.0])


def plane_points(rig, n=(0.1, 0.05, 1.0), z=350.0):
    rays = rig.camera.pixel_rays
    d = np.concatenate([rays, np.ones(rays.shape[:2] + (1,))], -1)
    n = np.asarray(n) / np.linalg.norm(n)
    t = (n @ np.array([0, 0, z])) / (d @ n)
    return t[..., None] * d


@pytest.mark.parametrize("dist", [(0, 0, 0, 0, 0), (0.05, -0.02, 0.002, 0.001, 0.0)])
@pytest.mark.parametrize("angle", [0.0, 81.0, -8.0, 30.0])
def test_plane_method_recovers_points_with_projector_distortion(dist, angle):
    rig = make_rig(dist)
    X = plane_points(rig)
    uv = rig.projector.project(rig.to_projector(X))
    a = math.radians(angle)
    s = math.cos(a) * uv[..., 0] + math.sin(a) * uv[..., 1]
    Y = triangulate_coordinate(rig, s, angle)
    assert np.nanmax(np.abs(Y - X)) < 1e-6


def test_ignoring_projector_distortion_would_be_wrong():
    rig = make_rig()
    X = plane_points(rig)
    uv = rig.projector.project(rig.to_projector(X))
    naive = rig.with_(projector=rig.projector.with_(dist=np.zeros(5)))
    Y = triangulate_coordinate(naive, uv[..., 0], 0.0)
    assert np.nanmax(np.abs(Y - X)) > 0.1        # the iteration above is what fixes this


def test_ray_method_and_pointmap_from_correspondence():
    rig = make_rig()
    X = plane_points(rig)
    uv = rig.projector.project(rig.to_projector(X)).astype(np.float32)
    valid = np.ones(rig.camera.shape, bool)
    valid[:5] = False
    corr = Correspondence(coords={"u": uv[..., 0], "v": uv[..., 1]}, angles={"u": 0.0, "v": 90.0},
                          valid=valid, channel_valid={}, quality=np.ones(valid.shape, np.float32),
                          modulation=np.ones(valid.shape, np.float32),
                          mean=np.ones(valid.shape, np.float32), projector_size=(1024, 768))
    for method in ("plane", "rays"):
        pm = triangulate(rig, corr, method=method)
        assert pm.valid.sum() == valid.sum()
        assert np.isnan(pm.points[:5]).all()
        assert np.nanmax(np.abs(pm.points[valid] - X[valid])) < 1e-3
    Y = triangulate_rays(rig, uv[..., 0], uv[..., 1])
    assert np.nanmax(np.abs(Y - X)) < 1e-3


def test_size_mismatches_are_errors():
    rig = make_rig()
    with pytest.raises(ValueError, match="does not match the camera"):
        triangulate_coordinate(rig, np.zeros((10, 10)))
    m = np.zeros((120, 160), np.float32)
    corr = Correspondence(coords={"u": m}, angles={"u": 0.0}, valid=m > 0, channel_valid={},
                          quality=m, modulation=m, mean=m, projector_size=(800, 600))
    with pytest.raises(ValueError, match="800x600 projector"):
        triangulate(rig, corr)


def test_rig_file_contract_round_trip(tmp_path):
    from slgui.io.rigfile import load_rig, save_rig
    rig = make_rig().with_(extra={"calibration": {"rms": 0.1}, "microscope": {"f_m": 10}})
    save_rig(rig, tmp_path / "rig.json", name="bench")
    r2 = load_rig(tmp_path / "rig.json")
    assert np.allclose(r2.R, rig.R) and np.allclose(r2.T, rig.T)
    assert np.allclose(r2.projector.dist, rig.projector.dist)
    assert r2.extra["calibration"] == {"rms": 0.1} and r2.extra["microscope"] == {"f_m": 10}
    assert r2.extra["metadata"]["rig"] == "bench" and r2.extra["metadata"]["units"] == "mm"
    (tmp_path / "bad.json").write_text('{"camera": {}}')
    with pytest.raises(ValueError, match="missing key 'projector'"):
        load_rig(tmp_path / "bad.json")
    (tmp_path / "bad2.json").write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_rig(tmp_path / "bad2.json")
    d = rig.to_dict()
    d["extrinsics"]["R"] = [[1, 0, 0], [0, 1, 0], [0, 0, 2]]
    with pytest.raises(ValueError, match="not a rotation"):
        Rig.from_dict(d)


def test_ill_conditioned_fringe_angles_are_dropped():
    """Fringes nearly along the epipolar lines (the pessimal angle of eq. 19) meet the rays
    at grazing angles; those points are invalid instead of wildly wrong."""
    rig = make_rig((0, 0, 0, 0, 0))
    X = plane_points(rig)
    uv = rig.projector.project(rig.to_projector(X))
    # the epipolar direction in the projector image near its centre
    e = rig.projector.project(rig.to_projector(X[60, 80] * 1.02)) - uv[60, 80]
    pessimal = math.degrees(math.atan2(e[1], e[0])) + 90.0
    a = math.radians(pessimal)
    s = math.cos(a) * uv[..., 0] + math.sin(a) * uv[..., 1]
    Y = triangulate_coordinate(rig, s, pessimal, min_angle_deg=1.0)
    assert np.isnan(Y[..., 2]).mean() > 0.9
    good = triangulate_coordinate(rig, uv[..., 0], 0.0, min_angle_deg=1.0)
    assert np.isfinite(good[..., 2]).all()
