import math

import numpy as np
import pytest

from slgui.core.patterns import (IntensityLUT, PRESETS, PatternSet, default_shifts, make_preset,
                                 render_frame, render_linear)
from slgui.core.patterns.graycode import from_gray, to_gray


def test_default_shifts_thesis_three_step():
    assert np.allclose(default_shifts(3), (-2 * math.pi / 3, 0.0, 2 * math.pi / 3))
    for n in (4, 5, 8):
        d = np.array(default_shifts(n))
        assert abs(np.exp(1j * d).sum()) < 1e-12 and len(d) == n
    with pytest.raises(ValueError):
        default_shifts(2)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_preset_round_trips_through_its_manifest(name):
    ps = make_preset(name, 1024, 768)
    m = ps.to_manifest()
    ps2 = PatternSet.from_manifest(m)
    assert ps2.to_manifest() == m
    assert ps2.names == ps.names
    assert len(ps.channels) >= 1


def test_phase_frame_matches_formula_at_any_angle():
    for angle in (0.0, 90.0, 81.0, -8.0):
        ps = make_preset("multifreq", 256, 128, angle_deg=angle) if angle not in (90.0,) else make_preset("multifreq-xy", 256, 128)
        f = next(fr for fr in ps.frames if fr.kind == "phase" and fr.angle_deg == angle and fr.period < 100)
        y = render_linear(f, 256, 128)
        r, c = 37, 101
        a = math.radians(angle)
        s = c * math.cos(a) + r * math.sin(a)
        assert y[r, c] == pytest.approx(0.5 + 0.5 * math.cos(2 * math.pi * s / f.period + f.shift))


def test_thesis_preset_is_5_and_1_fringe_three_step():
    ps = make_preset("thesis", 1024, 768)
    (ch,) = ps.channels
    assert [st.period for st in ch.stages] == [1024, 1024 / 5]
    assert all(len(st.frames) == 3 for st in ch.stages)
    assert len(ps.frames) == 6


def test_gray_code_frames_follow_opencv_layout():
    ps = make_preset("graycode", 1024, 768)
    names = ps.names
    assert names[:4] == ("ug_b9", "ug_b9i", "ug_b8", "ug_b8i")
    assert names[20:22] == ("vg_b9", "vg_b9i") and names[-2:] == ("white", "black")
    # column 613's code read from the frames equals its Gray code
    bits = [render_frame(ps, f"ug_b{b}")[0, 613] > 0 for b in range(9, -1, -1)]
    g = int("".join("1" if x else "0" for x in bits), 2)
    assert g == to_gray(613) and from_gray(g) == 613
    inv = render_frame(ps, "ug_b3i").astype(int) + render_frame(ps, "ug_b3")
    assert (inv == 255).all()


def test_gray_helpers_exhaustive():
    n = np.arange(1 << 12)
    assert (from_gray(to_gray(n)) == n).all()
    assert (np.bitwise_count(to_gray(n[1:]) ^ to_gray(n[:-1])) == 1).all()


def test_lut_gamma_pre_distortion_linearises_a_gamma_projector():
    lut = IntensityLUT(kind="gamma", gamma=2.2)
    y = np.linspace(0, 1, 256)
    cmd = lut.encode(y)
    out = (cmd / 255.0) ** 2.2
    assert np.abs(out - y).max() < 0.01
    ps = make_preset("thesis", 64, 8).with_lut(lut.to_dict())
    raw = render_frame(make_preset("thesis", 64, 8), "u1_s1")
    pre = render_frame(ps, "u1_s1")
    assert not np.array_equal(raw, pre)
    assert render_frame(ps, ps.names[0]).dtype == np.uint8


def test_lut_table_and_range_validation():
    t = np.sqrt(np.linspace(0, 1, 256)) * 255
    lut = IntensityLUT(kind="table", table=t, lo=40, hi=210)
    v = lut.encode_float(np.array([0.0, 1.0]))
    assert v[0] == pytest.approx(t[40]) and v[1] == pytest.approx(t[210])
    assert IntensityLUT.from_dict(lut.to_dict()).to_dict() == lut.to_dict()
    with pytest.raises(ValueError, match="256 entries"):
        IntensityLUT(kind="table", table=[0, 1])
    with pytest.raises(ValueError, match="non-decreasing"):
        IntensityLUT(kind="table", table=t[::-1])
    with pytest.raises(ValueError, match="lo < hi"):
        IntensityLUT(lo=200, hi=100)


def test_bad_manifests_are_rejected_with_reasons():
    m = make_preset("thesis", 64, 32).to_manifest()
    with pytest.raises(ValueError, match="format"):
        PatternSet.from_manifest({**m, "format": "other"})
    bad = dict(m)
    bad["channels"] = [dict(m["channels"][0])]
    bad["channels"][0]["stages"] = [dict(m["channels"][0]["stages"][0], frames=["nope", "u0_s1", "u0_s2"])]
    with pytest.raises(ValueError, match="not in set"):
        PatternSet.from_manifest(bad)
    with pytest.raises(ValueError, match="missing key"):
        PatternSet.from_manifest({k: v for k, v in m.items() if k != "width"})


def test_crt_preset_periods_are_coprime_units_covering_the_projector():
    ps = make_preset("crt", 1024, 768)
    (st,) = ps.channels[0].stages
    assert st.kind == "crt"
    assert st.resolved_period == pytest.approx(1024)
    assert [round(p / st.unit) for p in st.periods] == [23, 27]
    with pytest.raises(ValueError, match="relatively prime"):
        make_preset("crt", 1024, 768, l1=9, l2=27)
