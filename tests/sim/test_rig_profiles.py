"""The default macro rig follows thesis ch. 3 and the camera sees a lit working volume."""
from __future__ import annotations

import math

import numpy as np
import pytest

from slgui.sim import TwinRig, scenes


def test_macro_rig_numbers():
    twin = TwinRig.macro()
    d = twin.describe()
    cam, prj = twin.rig.camera, twin.rig.projector
    assert (cam.width, cam.height) == (640, 480)
    assert abs(cam.fx - 16.0 / 0.0074) < 1e-9                    # 16 mm lens, 7.4 um
    assert (prj.width, prj.height) == (1024, 768)
    assert abs(prj.fx - 28.0 / 0.0108) < 1e-9                    # 28 mm lens, 10.8 um
    # DLP off-axis projection: principal point near the DMD's bottom edge, 7 deg offset
    assert prj.cy > 0.85 * prj.height
    assert abs(d["projector"]["vertical_offset_deg"] - 7.0) < 1e-9
    assert abs(d["triangulation_deg"] - 7.0) < 1e-9
    assert d["working_distance_mm"] == 356.0
    assert 125 < d["projector"]["fov_mm"][0] < 133                # Table 2: 129 x 96 mm
    assert 93 < d["projector"]["fov_mm"][1] < 100
    assert 100 < d["camera"]["fov_mm"][0] < 110                   # Table 2: 109 x 82 mm
    assert 25 < d["camera_dof_mm"] < 35                           # Table 2: 30.3 mm
    assert cam.has_distortion and not prj.has_distortion
    assert 40 < twin.rig.baseline_mm < 60
    # the projector's lens axis is tilted from its image-centre ray by the DLP offset
    assert abs(d["axes_angle_deg"] - d["triangulation_deg"]) > 2


@pytest.mark.parametrize("z", [306.0, 356.0, 406.0])
def test_camera_sees_mostly_lit_area_over_the_working_volume(z):
    twin = TwinRig.macro(camera=(80, 60), seed=0)
    view = twin.view(scenes.plane(point=(0, 0, z)))
    assert view.hit.all()
    assert view.valid.mean() > 0.97, view.valid.mean()


def test_adimec_camera_has_a_similar_field_and_10_bit_sensor():
    twin = TwinRig.macro(camera="2048x2048")
    d = twin.describe()
    assert twin.sensor.bit_depth == 10
    assert twin.sensor.full_well_e == 13500 and twin.sensor.read_noise_e == 13   # Table 14
    assert 75 < d["camera"]["fov_mm"][0] < 85 and 75 < d["camera"]["fov_mm"][1] < 85
    assert d["supersample"] == 1


def test_small_camera_and_projector_keep_the_field_of_view():
    big = TwinRig.macro()
    small = TwinRig.macro(camera=(160, 120), projector=(256, 192))
    for a, b in ((big.rig.camera, small.rig.camera), (big.rig.projector, small.rig.projector)):
        # the image corners (pixel edges) see the same rays
        sx, sy = b.width / a.width, b.height / a.height
        for (u, v) in ((-0.5, -0.5), (a.width - 0.5, a.height - 0.5)):
            ra = np.array(a.undistort_pixels(np.array([u]), np.array([v]))).ravel()
            rb = np.array(b.undistort_pixels(np.array([(u + 0.5) * sx - 0.5]),
                                             np.array([(v + 0.5) * sy - 0.5]))).ravel()
            np.testing.assert_allclose(ra, rb, atol=1e-12)
    # ~one sub-sample per projector pixel across a camera pixel (capped at 3 x 3)
    assert big.ss == 2 and small.ss == 2 and TwinRig.macro(camera=(160, 120)).ss == 3
    d = small.describe()
    assert abs(d["projector"]["fov_mm"][0] - big.describe()["projector"]["fov_mm"][0]) < 1e-9


def test_with_overrides_change_only_what_they_name():
    twin = TwinRig.macro(camera=(64, 48), seed=4)
    t2 = twin.with_(read_noise_e=0.0, gamma=1.0, ambient=0.1, bit_depth=12, camera_blur_px=0.7,
                    projector_blur_px=0.5, jitter_px=1.0, defocus=True, supersample=2)
    assert t2.sensor.read_noise_e == 0.0 and t2.sensor.bit_depth == 12
    assert t2.response.gamma == 1.0 and t2.ambient == 0.1
    assert t2.camera_focus.enabled and t2.projector_focus.enabled
    assert t2.ss == 2 and t2.jitter_px == 1.0
    assert t2.rig is twin.rig and twin.sensor.bit_depth == 8
    t3 = twin.with_(camera=(32, 24))
    assert t3.camera_shape == (24, 32)
    assert math.isclose(t3.rig.camera.fx, twin.rig.camera.fx / 2)
