"""Compensation tables survive the rig file and come back as pipeline corrections."""
import numpy as np
import pytest

from slgui.core.compensate import (PhaseErrorLUT, ChannelLUT, attach_compensation,
                                   build_xyz_compensation, compensation_of,
                                   corrections_from_rig)
from slgui.core.lens import Lens
from slgui.core.rig import Rig
from slgui.io.rigfile import load_rig, save_rig


def _rig():
    K = [[800, 0, 320], [0, 800, 240], [0, 0, 1]]
    Kp = [[1500, 0, 512], [0, 1500, 700], [0, 0, 1]]
    return Rig(Lens(640, 480, K), Lens(1024, 768, Kp), np.eye(3), [-120.0, 0, 10.0],
               extra={"metadata": {"rig": "t"}})


def _tables():
    rng = np.random.default_rng(0)
    W = rng.uniform([-40, -30, 330], [40, 30, 390], (200, 3))
    M = W + 0.01 * np.sin(W / 20)
    xyz = build_xyz_compensation(W, M, "tps", transform=(np.eye(3), np.zeros(3)),
                                 outside="nan")
    err = 0.01 * np.sin(3 * 2 * np.pi * (np.arange(64) + 0.5) / 64)
    lut = PhaseErrorLUT({"u": ChannelLUT(16.0, 4, 0.0, err, np.full(64, 100.0))})
    return lut, xyz


def test_roundtrip_through_rig_file(tmp_path):
    lut, xyz = _tables()
    rig = attach_compensation(_rig(), phase_lut=lut, xyz=xyz)
    save_rig(rig, tmp_path / "rig.json")
    back = load_rig(tmp_path / "rig.json")
    assert back.extra["metadata"]["rig"] == "t"
    lut2, xyz2 = compensation_of(back)
    np.testing.assert_allclose(lut2.channels["u"].error, lut.channels["u"].error, atol=1e-8)
    P = np.array([[0.0, 0.0, 360.0], [10.0, -5.0, 350.0]])
    np.testing.assert_allclose(xyz2.correction(P), xyz.correction(P), atol=1e-6)
    assert xyz2.outside == "nan"
    corr = corrections_from_rig(back)
    assert [type(c).__name__ for c in corr] == ["PhaseErrorLUT", "XYZCompensation"]
    assert hasattr(corr[0], "apply_correspondence") and hasattr(corr[1], "apply_points")
    # removing a table
    only_xyz = attach_compensation(back, phase_lut=None)
    assert [type(c).__name__ for c in corrections_from_rig(only_xyz)] == ["XYZCompensation"]
    assert corrections_from_rig(attach_compensation(only_xyz, xyz=None)) == []


def test_bad_compensation_block():
    rig = _rig().with_(extra={"compensation": {"mystery": {}}})
    with pytest.raises(ValueError, match="unknown compensation"):
        corrections_from_rig(rig)
    rig = _rig().with_(extra={"compensation": {"xyz": {"format": "x"}}})
    with pytest.raises(ValueError, match="format"):
        corrections_from_rig(rig)
