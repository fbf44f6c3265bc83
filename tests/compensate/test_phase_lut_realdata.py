"""Phase-error LUT on real captures (kamino410 object1: 3-step fringes, gamma-pre-encoded
patterns on a real projector-camera pair). The flat cardboard wall behind the part shows
the periodic 3-step artefact (third harmonic of the 66.7 px fringe); a table built on the
upper half of the wall removes it from the held-out lower half."""
import sys
from pathlib import Path

import numpy as np
import pytest

from slgui.core.compensate.phase_lut import build_phase_lut, ideal_from_poly
from slgui.core.decode import decode
from slgui.io.images import read_grey

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "realdata"))
from test_kamino_phase_shifting import kamino_pattern_set  # noqa: E402

pytestmark = pytest.mark.realdata

WALL = (slice(40, 340), slice(420, 1060))     # rows, columns: flat wall above the sponge


@pytest.fixture(scope="module")
def decoded(realdata):
    folder = realdata / "kamino410_phase_shifting" / "object1"
    ps = kamino_pattern_set()
    frames = {f.name: read_grey(folder / f"{f.name}.png") for f in ps.frames}
    return ps, decode(ps, frames)


@pytest.mark.parametrize("channel", ["u", "v"])
def test_held_out_wall_ripple_removed(decoded, channel):
    ps, c = decoded
    wall = np.zeros(c.shape, bool)
    wall[WALL] = True
    m = wall & c.valid
    assert m.sum() > 0.9 * wall.sum()                 # the wall decodes everywhere
    rows = np.arange(c.shape[0])[:, None]
    build, held = m & (rows < 190), m & (rows >= 190)
    ideal = ideal_from_poly(c.coords[channel].astype(float), m, degree=4)
    lut = build_phase_lut(ps, c, ideal={channel: ideal}, mask=build, channels=(channel,),
                          nbins=64)
    t = lut.channels[channel]
    assert t.period == pytest.approx(200 / 3)
    spec = np.abs(np.fft.rfft(t.error))
    assert int(np.argmax(spec[1:])) + 1 == 3          # the 3-step gamma signature
    assert 4.0 < t.peak_to_peak_px < 12.0             # measured: ~7.6 px peak to peak
    before = np.nanstd((c.coords[channel] - ideal)[held])
    after = np.nanstd((lut.apply_with_pattern_set(c, ps).coords[channel] - ideal)[held])
    assert before > 2.0                               # measured: 2.7 px
    assert after < 0.25 * before                      # measured: 0.43 / 0.38 px
