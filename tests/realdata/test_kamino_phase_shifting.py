"""Real captures: kamino410/phase-shifting object1 (display-camera rig, 1920x1080 display).

Frame layout (README): 3-step at periods 200/3 and 100 px on x then y, Gray code of OpenCV's
GrayCodePattern(20, 11) in 100 px cells (5 column + 4 row bits with inverses), white, black.
Decoded through a manifest built here: Gray code -> heterodyne beat (200 px) -> 100 px ->
66.7 px, the same decoder the product uses.
"""
import math

import numpy as np
import pytest

from slgui.core.decode import decode
from slgui.core.patterns.spec import Channel, FrameSpec, PatternSet, Stage
from slgui.io.images import read_grey

pytestmark = pytest.mark.realdata

STEP = 200
P1, P2 = STEP / 3, STEP / 2
SHIFTS = (-2 * math.pi / 3, 0.0, 2 * math.pi / 3)


def kamino_pattern_set() -> PatternSet:
    frames, counter = [], iter(range(32))

    def name():
        return f"pat{next(counter):02d}"

    def phase(angle, period):
        return [FrameSpec(name=name(), kind="phase", angle_deg=angle, period=period, shift=d) for d in SHIFTS]

    def gray(angle, nbits):
        out = []
        for b in range(nbits - 1, -1, -1):
            out.append(FrameSpec(name=name(), kind="gray", angle_deg=angle, bit=b, nbits=nbits, cell=100))
            out.append(FrameSpec(name=name(), kind="gray", angle_deg=angle, bit=b, nbits=nbits, cell=100, inverse=True))
        return out

    x1, x2, y1, y2 = phase(0, P1), phase(0, P2), phase(90, P1), phase(90, P2)
    gx, gy = gray(0, 5), gray(90, 4)
    white, black = FrameSpec(name=name(), kind="white"), FrameSpec(name=name(), kind="black")
    frames = x1 + x2 + y1 + y2 + gx + gy + [white, black]

    def names(fs):
        return tuple(f.name for f in fs)

    def chain(g, n, a, b):
        return (Stage(kind="gray", frames=names(g), cell=100, nbits=n),
                Stage(kind="heterodyne", sets=(names(a), names(b)), periods=(P1, P2),
                      set_shifts=(SHIFTS, SHIFTS)))

    return PatternSet(1920, 1080, tuple(frames),
                      (Channel("u", 0.0, chain(gx, 5, x1, x2)), Channel("v", 90.0, chain(gy, 4, y1, y2))))


@pytest.fixture(scope="module")
def decoded(realdata):
    folder = realdata / "kamino410_phase_shifting" / "object1"
    ps = kamino_pattern_set()
    frames = {f.name: read_grey(folder / f"{f.name}.png") for f in ps.frames}
    return decode(ps, frames), folder


def block_median(a, b=16):
    h, w = (a.shape[0] // b) * b, (a.shape[1] // b) * b
    blocks = a[:h, :w].reshape(h // b, b, w // b, b).swapaxes(1, 2).reshape(h // b, w // b, -1)
    full = np.isfinite(blocks).all(-1)
    med = np.full(full.shape, np.nan)
    med[full] = np.median(blocks[full], axis=-1)
    return med


def test_correspondence_covers_the_lit_display_area(decoded):
    c, _ = decoded
    assert c.shape == (1216, 1936)
    assert c.coverage > 0.5
    assert np.nanmin(c.u) > -0.5 and np.nanmax(c.u) < 1919.5
    assert np.nanmin(c.v) > -0.5 and np.nanmax(c.v) < 1079.5
    assert c.masks["shadow"].sum() > 0.2 * c.valid.size      # the unlit box face and borders


def test_correspondence_is_smooth_and_monotonic(decoded):
    c, _ = decoded
    mu, mv = block_median(c.u), block_median(c.v)
    du = np.diff(mu, axis=1)
    dv = np.diff(mv, axis=0)
    du, dv = du[np.isfinite(du)], dv[np.isfinite(dv)]
    assert du.size > 2000 and dv.size > 2000
    # display coordinates grow with camera coordinates (a few object edges aside)
    assert (du > 0).mean() > 0.98 and (dv > 0).mean() > 0.98
    # smooth: within 16x16 fully valid blocks the coordinate is nearly a plane
    h, w = c.u.shape
    u = c.u[: h // 16 * 16, : w // 16 * 16]
    blocks = u.reshape(h // 16, 16, w // 16, 16).swapaxes(1, 2).reshape(-1, 16, 16)
    full = np.isfinite(blocks).all(axis=(1, 2))
    yy, xx = np.mgrid[0:16, 0:16]
    Amat = np.c_[xx.ravel(), yy.ravel(), np.ones(256)]
    res = []
    for blk in blocks[full][::7]:
        coef, *_ = np.linalg.lstsq(Amat, blk.ravel(), rcond=None)
        res.append(np.std(blk.ravel() - Amat @ coef))
    # display pixels of residual: the gamma-encoded (non-sinusoidal) fringes give 3-step a
    # periodic phase error of about a pixel at this 66.7 px period (what the phase-error LUT
    # of thesis 4.3.1 removes); a wrong fringe order would be tens of pixels
    assert np.median(res) < 2.0 and np.percentile(res, 95) < 5.0


def test_agrees_with_the_upstream_visualisation(decoded):
    import cv2
    c, folder = decoded
    up = cv2.imread(str(folder / "vizualized.png")).astype(int)   # B = x mod 256, G = y mod 256
    upv = up.sum(-1) > 0
    both = c.valid & upv
    assert both.sum() > 0.9 * upv.sum()
    du = (np.rint(c.u[both]).astype(int) - up[..., 0][both] + 128) % 256 - 128
    dv = (np.rint(c.v[both]).astype(int) - up[..., 1][both] + 128) % 256 - 128
    assert (np.abs(du) <= 2).mean() > 0.999 and (np.abs(dv) <= 2).mean() > 0.999
