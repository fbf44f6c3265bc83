"""What pose to add next: advice from the session's live figures (Qt-free).

Zhang-style calibration needs several poses, tilted in different directions, whose
corners together reach the corners of the camera *and* the projector image (distortion
and the principal point are only fixed where features were seen). The advice names the
emptiest part of each image, asks for tilt when the boards are nearly parallel, and says
when the set is good enough to solve.
"""
from __future__ import annotations

import numpy as np

__all__ = ["MIN_POSES", "GOOD_POSES", "GOOD_TILT_DEG", "GOOD_CELLS", "advice", "region_name"]

MIN_POSES = 3            # the solver's minimum
GOOD_POSES = 8
GOOD_TILT_DEG = 20.0     # largest angle between board normals
GOOD_CELLS = 0.6         # share of coverage-grid cells holding a corner


def region_name(counts: np.ndarray) -> str:
    """Where the fewest features are: 'top-left', 'centre', 'bottom', ... (3 x 3 regions);
    among equally empty regions the one farthest from the features' centroid."""
    c = np.asarray(counts, float)
    gy, gx = c.shape
    ys = np.array_split(np.arange(gy), 3)
    xs = np.array_split(np.arange(gx), 3)
    yy, xx = np.mgrid[0:gy, 0:gx]
    tot = c.sum()
    cy, cx = ((yy * c).sum() / tot, (xx * c).sum() / tot) if tot else ((gy - 1) / 2, (gx - 1) / 2)
    names_v, names_h = ("top", "", "bottom"), ("left", "", "right")
    best, where = None, "centre"
    for i, ry in enumerate(ys):
        for j, rx in enumerate(xs):
            if not len(ry) or not len(rx):
                continue
            v = c[np.ix_(ry, rx)].sum()
            dist = float(np.hypot(ry.mean() - cy, rx.mean() - cx))
            key = (v, -dist)
            if best is None or key < best:
                best = key
                where = "-".join(n for n in (names_v[i], names_h[j]) if n) or "centre"
    return where


def advice(session) -> list[str]:
    """Short sentences, most important first."""
    act = [p for p in session.active if p.n_camera >= 6]
    n = len(act)
    out = []
    if n < MIN_POSES:
        out.append(f"{n} usable pose{'s' if n != 1 else ''}: capture at least {MIN_POSES - n} "
                   f"more to solve ({GOOD_POSES}+ recommended).")
    cov = session.coverage() if n else {}
    tilt = session.tilt_range_deg() if n >= 2 else 0.0
    if n >= 2 and tilt < GOOD_TILT_DEG:
        out.append(f"Boards are nearly parallel (tilt range {tilt:.0f}°): tilt the board "
                   f"about another axis by {GOOD_TILT_DEG:.0f}°+.")
    for dev in ("camera", "projector"):
        c = cov.get(dev)
        if c is not None and c.cell_fraction < GOOD_CELLS:
            out.append(f"{dev.capitalize()} image {100 * c.cell_fraction:.0f} % covered: move "
                       f"the board towards the {region_name(c.counts)} of the {dev} image.")
    weak = [p.name for p in act if p.projector is not None
            and p.n_projector < session.options.min_projector_points]
    if weak:
        out.append(f"{', '.join(weak)}: too few projector correspondences (shadow or out of "
                   "the projected area).")
    if n >= GOOD_POSES and (not cov or all(c.cell_fraction >= GOOD_CELLS for c in cov.values())) \
            and tilt >= GOOD_TILT_DEG:
        return [f"{n} poses, good coverage and tilt: ready to solve (Next)."]
    if n >= MIN_POSES:
        out.append(f"{n} poses: enough to solve; more poses where advised improve the result.")
    return out
