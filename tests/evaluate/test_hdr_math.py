"""HDR merge of multi-exposure captures (synthetic scene with a highlight and a dark patch)."""
import numpy as np
import pytest

from slgui.core.decode import decode
from slgui.core.hdr import decode_hdr, merge_exposures
from slgui.core.patterns import make_preset


def _scene(h=120, w=160):
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    U = 40 + 5.5 * xx + 0.1 * yy
    refl = np.full((h, w), 0.5)
    refl[20:60, 20:70] = 3.0              # specular highlight: saturates at exposure 1
    refl[70:110, 90:150] = 0.04           # dark dyed plastic: lost in noise at exposure 1
    return U, refl


def _capture(ps, U, refl, exposure, rng, full=255.0):
    out = {}
    for f in ps.frames:
        if f.kind == "phase":
            lin = f.offset + f.amplitude * np.cos(2 * np.pi * U / f.period + f.shift)
        else:
            lin = np.full(U.shape, 1.0 if f.kind == "white" else 0.0)
        e = refl * lin * exposure * 200.0 + 3.0
        img = e + rng.normal(0, 1.0, U.shape) * np.sqrt(1 + e / 10)
        out[f.name] = np.clip(np.rint(img), 0, full).astype(np.uint8)
    return out


@pytest.mark.parametrize("mode", ["select", "weighted"])
def test_hdr_recovers_highlight_and_dark_regions(mode):
    rng = np.random.default_rng(0)
    ps = make_preset("multifreq", 1024, 768, fringes=(1, 4, 16, 64))
    U, refl = _scene()
    exps = [0.25, 1.0, 8.0]
    caps = [_capture(ps, U, refl, t, rng) for t in exps]
    single = decode(ps, caps[1])
    assert single.masks["saturated"][20:60, 20:70].mean() > 0.9
    assert single.valid[70:110, 90:150].mean() < 0.5
    m = merge_exposures(caps, exps, mode=mode)
    corr = decode_hdr(ps, m)
    assert corr.coverage > single.coverage + 0.2
    assert corr.valid[20:60, 20:70].mean() > 0.95
    assert corr.valid[70:110, 90:150].mean() > 0.95
    err_hdr = np.abs(corr.u - U)[corr.valid]
    err_single = np.abs(single.u - U)[single.valid]
    assert np.median(err_hdr) <= 1.2 * np.median(err_single)
    assert np.percentile(err_hdr, 99) < 1.0
    if mode == "select":
        assert np.all(m.chosen[20:60, 20:70] == 0)        # the short exposure
        assert np.all(m.chosen[70:110, 90:150] == 2)      # the long exposure
    assert sum(m.usage().values()) == pytest.approx(1.0)


def test_never_unsaturated_pixels_are_flagged_and_bad_input():
    rng = np.random.default_rng(1)
    ps = make_preset("multifreq", 1024, 768)
    U, refl = _scene(40, 50)
    refl[:10, :10] = 200.0
    caps = [_capture(ps, U, refl, t, rng) for t in (0.5, 1.0)]
    m = merge_exposures(caps, [1.0, 0.5])                 # unsorted input is fine
    assert m.exposures == (0.5, 1.0)
    corr = decode_hdr(ps, m)
    assert m.saturated[:10, :10].all() and not corr.valid[:10, :10].any()
    assert corr.masks["saturated"][:10, :10].all()
    with pytest.raises(ValueError, match="captures for"):
        merge_exposures(caps, [1.0])
    with pytest.raises(ValueError, match="distinct"):
        merge_exposures(caps, [1.0, 1.0])
    with pytest.raises(ValueError, match="different frames"):
        merge_exposures([caps[0], {"x": caps[1]["white"]}], [1.0, 2.0])
    with pytest.raises(ValueError, match="mode"):
        merge_exposures(caps, [1.0, 2.0], mode="avg")
