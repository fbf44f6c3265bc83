"""Focus-fusion speed: 28 slices of 2048 x 2048 (thesis 6.2: 28 focus levels per position).

Measure + selection + blend (alignment excluded), median of ``--repeat`` runs, in this
process:

* the per-pixel selective fusion (``select_focus`` + ``FocusSelection.fuse``: box-filter
  normalised variance, streaming numba selection, reliability/halo clean-up, blend) -
  target <= 5 s;
* the per-band pyramid fusion (``fuse_pyramid``) for comparison;
* baseline: the same normalised-variance selection written plainly with
  ``scipy.ndimage.uniform_filter`` over the whole stack and ``argmax`` (ratio);
* window independence: the selection with a 9 px and a 31 px window (ratio ~ 1).

    .venv/bin/python benchmarks/bench_focus.py [--size 2048] [--slices 28] [--repeat 3]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np
from scipy import ndimage

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from slgui.core.focus import fuse_pyramid, select_focus  # noqa: E402


def make_stack(size: int, K: int, seed: int = 0) -> np.ndarray:
    """uint16 10-bit slices of a textured slope: each slice sharp on its own band."""
    rng = np.random.default_rng(seed)
    tex = cv2.GaussianBlur(rng.random((size, size)).astype(np.float32), (0, 0), 1.5)
    tex = (tex - tex.min()) / (tex.max() - tex.min())
    depth = np.linspace(0, K - 1, size, dtype=np.float32)[None, :]
    levels = [tex] + [cv2.GaussianBlur(tex, (0, 0), s) for s in (1.0, 2.0, 4.0, 8.0)]
    out = np.empty((K, size, size), np.uint16)
    for k in range(K):
        d = np.abs(depth - k)
        i = np.clip(d.astype(int), 0, len(levels) - 1)
        img = np.zeros((size, size), np.float32)
        for j in range(len(levels)):
            cols = (i[0] == j)
            img[:, cols] = levels[j][:, cols]
        out[k] = np.clip(100 + 800 * img + rng.normal(0, 4, img.shape), 0, 1023).astype(np.uint16)
    return out


def baseline_fusion(stack: np.ndarray, window: int) -> np.ndarray:
    """Plain scipy/numpy: normalised variance of every slice kept, argmax, gather."""
    F = np.empty(stack.shape, np.float32)
    for k, s in enumerate(stack):
        g = s.astype(np.float32)
        m = ndimage.uniform_filter(g, window)
        m2 = ndimage.uniform_filter(g * g, window)
        F[k] = np.maximum(m2 - m * m, 0) / np.maximum(m, 1e-3)
    idx = F.argmax(axis=0)
    return np.take_along_axis(stack, idx[None], axis=0)[0]


def timed(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=2048)
    ap.add_argument("--slices", type=int, default=28)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    stack = make_stack(args.size, args.slices)
    print(f"stack: {args.slices} x {args.size}x{args.size} uint16 ({stack.nbytes / 2**20:.0f} MiB), "
          f"cv2 threads {cv2.getNumThreads()}")
    small = stack[:3, :64, :64]
    select_focus(small).fuse(small)          # numba compile / cache load outside the timing
    fuse_pyramid(small)

    def pixel(window=9):
        select_focus(stack, window=window).fuse(stack)

    t_pixel = timed(pixel, args.repeat)
    t_pixel31 = timed(lambda: pixel(31), args.repeat)
    t_pyr = timed(lambda: fuse_pyramid(stack), max(1, args.repeat - 1))
    t_base = timed(lambda: baseline_fusion(stack, 9), 1)
    print(f"per-pixel fusion (measure + selection + blend), window 9 : {t_pixel:7.2f} s   "
          f"(target <= 5 s: {'met' if t_pixel <= 5 else 'NOT met'})")
    print(f"per-pixel fusion, window 31                              : {t_pixel31:7.2f} s   "
          f"(ratio to window 9: {t_pixel31 / t_pixel:.2f})")
    print(f"pyramid fusion (5 bands)                                  : {t_pyr:7.2f} s")
    print(f"baseline scipy uniform_filter + argmax                    : {t_base:7.2f} s   "
          f"(baseline / per-pixel: {t_base / t_pixel:.2f})")
    print(f"throughput: {args.slices * args.size ** 2 / t_pixel / 1e6:.0f} Mpx/s per-pixel fusion")
    return 0


if __name__ == "__main__":
    sys.exit(main())
