"""Microscope model (eqs 36-44), DLT initial estimate (eqs 45-48), joint LM (eq. 49) with
a refined stage axis, and the rig it produces, on synthetic reference volumes."""
from __future__ import annotations

import numpy as np
import pytest

from slgui.core.micro import (DeviceSpec, MicroscopeModel, ReferenceTable, calibrate_micro,
                              dlt_microscope, dlt_projection, microscope_from_rig, refine_joint,
                              stage_axis_from_angles, triangulate_sparse, world_points)
from slgui.core.micro.dlt import decompose_projection
from slgui.core.rig import rotation_angle_deg
from slgui.io.rigfile import load_rig, save_rig

from .synth import micro_devices, stage_grid

AXIS = stage_axis_from_angles(0.004, -0.0025)
CAM_SPEC = DeviceSpec(2048, 2048, 0.0055, 10.0)
PRJ_SPEC = DeviceSpec(1024, 768, 0.0108, 10.0)


def _table(cam, proj, noise=0.0, seed=0, axis=AXIS, **grid):
    xy, s, idx = stage_grid(**grid)
    X = world_points(xy, s, axis)
    rng = np.random.default_rng(seed)
    cu = cam.project(X) + rng.normal(0, noise, (len(X), 2))
    pu = proj.project(X) + rng.normal(0, noise, (len(X), 2))
    plane = np.rint(s / 0.01).astype(int)
    return ReferenceTable(idx, plane, s, cu, pu, 0.125), X


def test_magnification_and_derived_distances_follow_eqs_36_37():
    cam, _ = micro_devices()
    assert cam.t_z == pytest.approx(20.0)                   # eq. 36: f_m + d
    assert cam.M == pytest.approx((400.0 + 10.0) / 20.0)    # eq. 37: 20.5x
    assert cam.f == pytest.approx(410.0)
    d = cam.to_dict()
    back = MicroscopeModel.from_dict(d)
    np.testing.assert_allclose(back.project(np.array([[0.1, 0.1, 0.05]])),
                               cam.project(np.array([[0.1, 0.1, 0.05]])))
    with pytest.raises(ValueError, match="missing key"):
        MicroscopeModel.from_dict({k: v for k, v in d.items() if k != "d_tube"})
    with pytest.raises(ValueError, match="sx"):
        cam.with_(sx=0.0)


def test_equivalent_pinhole_reproduces_the_microscope_projection():
    cam, proj = micro_devices(k1c=3e-5, k1p=-5e-5)     # ~1.5 px distortion at the corner
    xy, s, _ = stage_grid(cols=7, rows=7)
    X = world_points(xy, s, AXIS)
    for m in (cam, proj):
        lens = m.to_lens()
        d = lens.project(m.to_device(X)) - m.project(X)
        assert np.abs(d).max() < 1e-4                   # series inverse of eq. 41
        # and the distortion is real: without it the pixels move
        assert np.abs(m.with_(k1=0.0).project(X) - m.project(X)).max() > 0.1
    # eqs 41-44 forward: undistort_pixels inverts the projection's distortion
    uv = cam.project(X)
    xu, yu = cam.undistort_pixels(uv[:, 0], uv[:, 1])
    Xc = cam.to_device(X)
    np.testing.assert_allclose(xu, cam.f * Xc[:, 0] / Xc[:, 2], atol=1e-9)


def test_dlt_is_exact_on_noise_free_points():
    cam, _ = micro_devices(k1c=0.0)
    xy, s, _ = stage_grid()
    X = world_points(xy, s, AXIS)
    est = dlt_microscope(X, cam.project(X), 2048, 2048, 0.0055, 10.0)
    for name in ("d", "d_tube", "u0", "v0", "sx"):
        assert getattr(est, name) == pytest.approx(getattr(cam, name), rel=1e-6, abs=1e-6), name
    assert rotation_angle_deg(est.R, cam.R) < 1e-6
    K, R, T = decompose_projection(dlt_projection(X, cam.project(X)))
    assert K[0, 1] == pytest.approx(0.0, abs=1e-3)


def test_dlt_rejects_too_few_or_coplanar_points():
    cam, _ = micro_devices()
    xy, s, _ = stage_grid(planes=1)
    X = world_points(xy, s, AXIS)                         # 16 points, one plane
    with pytest.raises(ValueError, match="coplanar"):
        dlt_projection(X, cam.project(X))
    xy, s, _ = stage_grid(cols=2, rows=3, planes=2)       # 12 points
    X = world_points(xy, s, AXIS)
    with pytest.raises(ValueError, match="at least 14"):
        dlt_projection(X, cam.project(X))
    with pytest.raises(ValueError, match="one \\(u, v\\)"):
        dlt_projection(X, cam.project(X)[:-1])


def test_joint_refinement_recovers_both_devices_and_the_stage_axis():
    cam, proj = micro_devices(k1c=2e-5, k1p=-3e-5)
    tab, X = _table(cam, proj, noise=0.03, cols=5, rows=5)
    cal = calibrate_micro(tab, CAM_SPEC, PRJ_SPEC)
    assert cal.camera_rms < 0.06 and cal.projector_rms < 0.06       # at the noise level
    assert cal.joint.initial_rms[0] > cal.camera_rms                 # LM improved on the DLT
    for est, true in ((cal.camera, cam), (cal.projector, proj)):
        assert est.f == pytest.approx(true.f, rel=1e-2)      # narrow field: f and t_z trade
        assert est.t_z == pytest.approx(true.t_z, rel=1e-2)
        assert est.M == pytest.approx(true.M, rel=1e-4)
        assert est.k1 == pytest.approx(true.k1, rel=0.1)
        assert est.sx == pytest.approx(true.sx, abs=2e-4)
    ang = np.degrees(np.arccos(np.clip(cal.stage_axis @ AXIS, -1, 1)))
    assert ang < 0.02
    # holding the stage axis perpendicular to the grid cannot explain the data as well
    fixed = calibrate_micro(tab, CAM_SPEC, PRJ_SPEC, refine_axis=False)
    assert fixed.camera_rms + fixed.projector_rms > 1.5 * (cal.camera_rms + cal.projector_rms)


def test_calibrated_rig_triangulates_the_reference_volume():
    cam, proj = micro_devices(k1c=2e-5, k1p=-3e-5)
    tab, X = _table(cam, proj, noise=0.02, seed=1)
    cal = calibrate_micro(tab, CAM_SPEC, PRJ_SPEC)
    rig = cal.rig()
    # fresh points inside the volume, projected by the true devices
    rng = np.random.default_rng(2)
    Xn = np.c_[rng.uniform(-0.2, 0.2, (200, 2)), rng.uniform(0.0, 0.19, 200)]
    Pc = triangulate_sparse(rig, cam.project(Xn), proj.project(Xn))
    Xw = (Pc - cal.camera.T) @ cal.camera.R                 # camera -> world (grid) frame
    err = np.linalg.norm(Xw - Xn, axis=1)
    assert np.sqrt(np.mean(err ** 2)) < 5e-4                # < 0.5 um
    # rig geometry: camera frame = world frame, X_p = R X_c + T
    Xc = cal.camera.to_device(Xn)
    np.testing.assert_allclose(rig.to_projector(Xc), cal.projector.to_device(Xn), atol=1e-9)


def test_rig_file_keeps_the_microscope_parameters(tmp_path):
    cam, proj = micro_devices()
    tab, _ = _table(cam, proj, noise=0.02)
    cal = calibrate_micro(tab, CAM_SPEC, PRJ_SPEC)
    path = tmp_path / "micro.json"
    save_rig(cal.rig(), path, name="micro-test")
    rig = load_rig(path)
    c, p = microscope_from_rig(rig)
    assert c.M == pytest.approx(cal.camera.M) and p.d_tube == pytest.approx(cal.projector.d_tube)
    mic = rig.extra["microscope"]
    assert {"camera", "projector", "stage_axis_grid", "rms_px"} <= set(mic)
    for k in ("f_m", "d", "d_tube", "M", "principal_point", "k1", "sx", "R", "T"):
        assert k in mic["camera"] and k in mic["projector"]
    np.testing.assert_allclose(rig.camera.K, cal.camera.to_lens().K)
    with pytest.raises(ValueError, match="no microscope model"):
        microscope_from_rig(rig.with_(extra={}))


def test_refine_joint_checks_its_input():
    cam, proj = micro_devices()
    tab, _ = _table(cam, proj, cols=3, rows=2, planes=2)
    with pytest.raises(ValueError, match=">= 14"):
        refine_joint(tab.grid_xy, tab.stage, tab.cam_uv, tab.proj_uv * np.nan, cam, proj)
    with pytest.raises(ValueError, match="matching lengths"):
        refine_joint(tab.grid_xy[:-1], tab.stage, tab.cam_uv, tab.proj_uv, cam, proj)


def test_reference_table_round_trip():
    cam, proj = micro_devices()
    tab, _ = _table(cam, proj)
    tab2 = ReferenceTable.from_dict(__import__("json").loads(tab.to_json()))
    np.testing.assert_array_equal(tab2.index, tab.index)
    np.testing.assert_allclose(tab2.cam_uv, tab.cam_uv)
    assert tab2.n_planes == 20 and tab2.n == 320
    with pytest.raises(ValueError, match="missing key"):
        ReferenceTable.from_dict({"index": []})
