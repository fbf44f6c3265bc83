"""Thesis eqs. 8-16: the triangulation configuration reproduces the Table 2 outputs."""
import math
from dataclasses import replace

import pytest

from slgui.core.design import (THESIS_TABLE1, THESIS_TABLE2, configure, depth_of_field,
                               field_of_view)


def test_table2_outputs_from_table1_inputs():
    c = configure(THESIS_TABLE1)
    t2 = THESIS_TABLE2
    # FOV values are printed to the millimetre, DOF to 0.1 mm
    assert c.camera.fov_h_mm == pytest.approx(t2["camera_fov"][0], abs=1.0)
    assert c.camera.fov_v_mm == pytest.approx(t2["camera_fov"][1], abs=1.0)
    assert c.projector.fov_h_mm == pytest.approx(t2["projector_fov"][0], abs=1.0)
    assert c.projector.fov_v_mm == pytest.approx(t2["projector_fov"][1], abs=1.0)
    assert c.camera.dof_mm == pytest.approx(t2["camera_dof"], abs=0.05)
    assert c.projector.dof_mm == pytest.approx(t2["projector_dof"], abs=0.05)
    # the camera axis reaches the part at Zp (eq. 8) and the near/far limits bracket Wd
    assert c.M_mm * math.sin(math.radians(THESIS_TABLE1.alpha_deg)) == pytest.approx(356.0)
    for comp in (c.camera, c.projector):
        assert comp.near_limit_mm < comp.working_distance_mm < comp.far_limit_mm


def test_layout_equations_are_consistent_triangle():
    c = configure(THESIS_TABLE1)
    W, L = THESIS_TABLE1.width_mm, THESIS_TABLE1.length_mm
    D = math.hypot(W, L)
    # eq. 10 is the law of cosines of the triangle (D, P, M) built by eq. 9
    tau = math.radians(c.tau_deg)
    assert c.M_mm ** 2 == pytest.approx(D ** 2 + c.P_mm ** 2 - 2 * D * c.P_mm * math.cos(tau))
    # eq. 11/13: with H = P tan(beta) the camera needs no vertical tilt
    flat = replace(THESIS_TABLE1, height_mm=c.P_mm * math.tan(math.radians(5.0)))
    c2 = configure(flat)
    assert c2.gamma_deg == pytest.approx(0.0, abs=1e-9)
    assert c2.camera.working_distance_mm == pytest.approx(c2.M_mm)
    # eq. 12
    assert c.projector.working_distance_mm == pytest.approx(c.P_mm / math.cos(math.radians(5)))


def test_dof_formula_matches_thin_lens_hyperfocal():
    # standard thin-lens limits: s(H-f)/(H+s-2f), s(H-f)/(H-s) with H = f^2/(Nc) + f
    s, f, n, c = 500.0, 25.0, 8.0, 0.01
    H = f * f / (n * c) + f
    dn, df, dof = depth_of_field(s, f, n, c)
    assert dn == pytest.approx(s * (H - f) / (H + s - 2 * f))
    assert df == pytest.approx(s * (H - f) / (H - s))
    assert dof == pytest.approx(df - dn)
    # stopping down widens the DOF
    assert depth_of_field(s, f, 16.0, c)[2] > dof
    assert field_of_view(370.0, 640, 0.0074, 16.0) == pytest.approx(370 * 640 * 0.0074 / 16)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="hyperfocal"):
        depth_of_field(1e6, 16.0, 4.0, 0.0074)
    with pytest.raises(ValueError, match="focal length"):
        depth_of_field(300.0, 0.0, 4.0, 0.0074)
    with pytest.raises(ValueError, match="alpha"):
        configure(replace(THESIS_TABLE1, alpha_deg=0.0))
    with pytest.raises(ValueError, match="coincide"):
        configure(replace(THESIS_TABLE1, width_mm=0.0, length_mm=0.0))
