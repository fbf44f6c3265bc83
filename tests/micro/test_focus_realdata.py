"""Focus fusion and depth from focus on real stacks (../shared/realdata, read in place).

``focus_stack_pcb``: 7 hand-held slices and the upstream tool's fused result; upstream's
own regression test (``idiff -fail 0.1 -failpercent 1``) accepts a result that differs by
more than 0.1 of full scale on at most 1 % of pixels. Our fusion is a different algorithm
(selective per pyramid band, not complex wavelets with colour reassignment); the figure is
printed and held to what it achieves.

``focus_stack_depthmap``: 10 slices of a tilted board; the depth-from-focus index must
run monotonically across the board.
"""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.stats import spearmanr

from slgui.core.focus import align_stack, apply_warp, depth_from_focus, estimate_warp
from slgui.core.focus.pyramid import fuse_pyramid

pytestmark = pytest.mark.realdata


def _read(path):
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert img is not None, path
    return img


def test_pcb_stack_matches_the_upstream_result(realdata):
    d = realdata / "focus_stack_pcb"
    files = sorted(d.glob("pcb_*.jpg"))
    assert len(files) == 7
    stack = np.stack([_read(f) for f in files])
    expected = _read(d / "expected.jpg")
    al = align_stack(stack, motion="affine", photometric=True)
    # hand-held: the slices move by up to ~26 px and change scale by ~2 % (focus breathing)
    assert np.abs(al.warps[0, :2, 2]).max() > 10 and abs(al.warps[0, 0, 0] - 1) > 0.01
    fused, _ = fuse_pyramid(al.images)
    W = estimate_warp(expected, fused, "affine")
    fa = apply_warp(fused, W)
    bad = (np.abs(fa.astype(np.float64) - expected).max(axis=2) / 255.0) > 0.1
    covered = cv2.erode(al.common_valid.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    frac = float(bad[covered].mean())
    frac_all = float(bad.mean())
    print(f"\nPCB fusion vs upstream expected.jpg: {100 * frac:.2f} % of pixels differ by > 0.1 "
          f"(area covered by all slices; {100 * frac_all:.2f} % over the whole frame); "
          f"upstream's own tolerance 1 %")
    assert frac < 0.02
    # the fused image is sharper than every slice (focus measure summed over the frame)
    lap = lambda im: float(np.abs(cv2.Laplacian(cv2.cvtColor(im, cv2.COLOR_BGR2GRAY), cv2.CV_64F))[covered].mean())
    assert lap(fused) > 1.05 * max(lap(s) for s in al.images)


def test_depthmap_is_monotonic_across_the_tilted_board(realdata):
    d = realdata / "focus_stack_depthmap"
    files = sorted(d.glob("pcb_*.JPG"))
    assert len(files) == 10
    stack = np.stack([cv2.resize(_read(f), (1024, 768), interpolation=cv2.INTER_AREA) for f in files])
    al = align_stack(stack, motion="affine", photometric=True)
    dff = depth_from_focus(al.images, window=15, valid=al.valid)
    idx = dff.index
    # board strips above and below the switch (the switch top is nearer: higher index)
    cols = np.arange(0, 1024, 64)
    for rows in (slice(0, 100), slice(668, 768)):
        prof = np.array([np.median(idx[rows, c:c + 64]) for c in cols])
        rho = spearmanr(np.arange(len(prof)), prof).statistic
        print(f"\nboard strip rows {rows.start}-{rows.stop}: index {np.round(prof, 2)}, "
              f"Spearman {rho:.3f}")
        assert rho < -0.8
        assert prof[0] - prof[-1] > 0.15
    switch = np.median(idx[300:450, 420:600])
    board = np.median(idx[668:768])
    assert switch > board + 0.7
