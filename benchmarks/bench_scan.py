"""Speed of a six-frame scan (3-step x two frequencies, thesis eqs 3-7) on a 2048x2048 camera.

Prints the median milliseconds of frames -> unwrapped phase -> triangulated point map for
  * slgui's fused numba kernel (``slgui.core.fast.fast_scan``),
  * the general slgui path (``slgui.core.pipeline.reconstruct``; plain numpy),
  * OpenCV's structured_light SinusoidalPattern (PSP phase map + its spatial unwrapping,
    no triangulation) when opencv-contrib is importable (``benchmarks/run-with-opencv-contrib``),
and the ratios against them, all measured in this process on the same frames.
Target: <= 40 ms (a 160 fps camera delivers a six-frame scan every 37.5 ms).

    .venv/bin/python benchmarks/bench_scan.py [--size 2048] [--repeat 15]
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

import cv2
import numpy as np

from slgui.core.fast import fast_scan
from slgui.core.lens import Lens
from slgui.core.patterns import make_preset, render_frame
from slgui.core.pipeline import reconstruct
from slgui.core.rig import Rig


def scene(size: int, seed: int = 0):
    """The macro twin's geometry at ``size`` x ``size``: a tilted plane with a 5 mm bump,
    rendered by sampling the patterns at the exact projector coordinates (+ noise)."""
    from slgui.sim import TwinRig

    twin = TwinRig.macro(camera=(size, size) if size != 2048 else "2048x2048")
    rig = twin.rig
    rig = rig.with_(projector=rig.projector.with_(dist=np.zeros(5)))
    rays = rig.camera.pixel_rays
    d = np.concatenate([rays, np.ones(rays.shape[:2] + (1,))], -1)
    n = np.array([0.05, 0.1, 1.0])
    n /= np.linalg.norm(n)
    t = (n @ np.array([0, 0, 356.0])) / (d @ n)
    bump = 5.0 * np.exp(-((rays[..., 0] / 0.05) ** 2 + (rays[..., 1] / 0.05) ** 2))
    X = (t - bump)[..., None] * d
    uv = rig.projector.project(rig.to_projector(X)).astype(np.float32)
    ps = make_preset("thesis", rig.projector.width, rig.projector.height)
    rng = np.random.default_rng(seed)
    frames = {}
    for f in ps.frames:
        img = cv2.remap(render_frame(ps, f.name).astype(np.float32), uv[..., 0], uv[..., 1],
                        cv2.INTER_LINEAR, borderValue=0)
        frames[f.name] = np.clip(15 + 0.75 * img + rng.normal(0, 1.5, img.shape), 0, 255).astype(np.uint8)
    return rig, ps, frames


def median_ms(fn, repeat: int) -> float:
    fn()                                        # warm-up (JIT, caches)
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1000 * statistics.median(ts)


def opencv_psp(ps, frames):
    sl = getattr(cv2, "structured_light", None)
    if sl is None:
        return None
    params = cv2.structured_light_SinusoidalPattern_Params()
    params.width, params.height = ps.width, ps.height
    params.nbrOfPeriods = 5
    params.shiftValue = float(2 * math.pi / 3)
    params.methodId = cv2.structured_light.PSP
    params.horizontal = False
    params.setMarkers = False
    sp = cv2.structured_light.SinusoidalPattern_create(params)
    imgs = [frames[n] for n in ps.channels[0].stages[-1].frames]
    size = imgs[0].shape[::-1]

    def run():
        wrapped, shadow = sp.computePhaseMap(imgs)
        return sp.unwrapPhaseMap(wrapped, size, shadowMask=shadow)
    return run


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=2048)
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args(argv)
    import numba

    rig, ps, frames = scene(args.size)
    stack = np.stack([frames[n] for n in ps.names])
    print(f"camera {args.size}x{args.size}, {len(ps.frames)} frames ({ps.description}), "
          f"{numba.get_num_threads()} numba threads, {os.cpu_count()} CPUs")
    t_fast = median_ms(lambda: fast_scan(rig, ps, stack), args.repeat)
    res = fast_scan(rig, ps, stack)
    t_gen = median_ms(lambda: reconstruct(rig, ps, frames), max(3, args.repeat // 5))
    print(f"  slgui fused kernel       {t_fast:8.1f} ms  ({res.valid.mean() * 100:.1f} % pixels valid)"
          f"  target <= 40 ms: {'met' if t_fast <= 40 else 'NOT met'}")
    print(f"  slgui general (numpy)    {t_gen:8.1f} ms  ratio {t_gen / t_fast:6.1f}x")
    ocv = opencv_psp(ps, frames)
    if ocv is None:
        print("  OpenCV SinusoidalPattern  not importable (needs opencv-contrib: "
              "benchmarks/run-with-opencv-contrib)")
    else:
        t_ocv = median_ms(ocv, max(1, args.repeat // 5))
        print(f"  OpenCV PSP + unwrap      {t_ocv:8.1f} ms  ratio {t_ocv / t_fast:6.1f}x "
              f"(phase only, no triangulation)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
