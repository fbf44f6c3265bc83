"""Digital-twin rendering speed: geometry once per view, then milliseconds per frame.

For each configuration (macro 640x480, macro 2048x2048, micro 2048x2048 with defocus on
both devices, and the small test sizes 160x120 / 320x240) this prints, median of
``--repeat`` runs in this process:

* the view build (ray casting, shadow rays, radiometry; cached per scene pose);
* one frame (``capture``: projector response, pattern sampling with pixel integration,
  blur, noise, quantisation) and one frame of a ``capture_set`` (response cached per set);
* the ratio (reference time / twin time) against a plain numpy/OpenCV reference of the
  same per-frame work (response LUT, cv2.remap of the sub-sample maps, average, normal
  noise) - what the fused numba kernels buy; and the cost of exact Poisson shot noise
  against the default hybrid (exact below 64 e-).

    .venv/bin/python benchmarks/bench_sim.py [--repeat 7] [--quick]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2  # noqa: E402

from slgui.core.patterns import make_preset, render_frame  # noqa: E402
from slgui.sim import TwinRig, scenes  # noqa: E402


def timed(fn, repeat):
    ts = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def numpy_reference(twin, view, cmd, rng):
    """The same per-frame work in plain numpy/OpenCV: response LUT, cv2.remap of every
    sub-sample (bilinear, float maps - note OpenCV interpolates at 1/32 px), weights,
    per-pixel average, ambient, then normal shot+read noise, full well, gain, rounding."""
    H, W = view.shape
    S = view.su.shape[1]
    light = twin.response.lut(8)[cmd]
    samp = cv2.remap(light, view.su.reshape(H, W * S), view.sv.reshape(H, W * S),
                     cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    irr = (samp.reshape(H * W, S) * view.sw).mean(axis=1) + twin.ambient * view.amb
    s = twin.sensor
    lam = irr * s.white_e + s.dark_current_e
    e = lam + np.sqrt(lam + s.read_noise_e ** 2) * rng.standard_normal(lam.shape, dtype=np.float32)
    dn = np.minimum(e, s.full_well_e) / s.gain + s.black_dn
    return np.clip(np.rint(dn), 0, s.max_dn).astype(s.dtype).reshape(H, W)


def bench(label, twin, scene, repeat, micro=False):
    ps = make_preset("multifreq", *twin.rig.projector.shape[::-1])
    cmd = render_frame(ps, "u2_s1")
    t_view, view = timed(lambda: twin.view(scene.moved(t=(0, 0, 0))), max(1, repeat // 3))
    twin.capture(view, cmd)                                   # warm (numba, caches)
    t_frame, _ = timed(lambda: twin.capture(view, cmd), repeat)
    names = list(ps.names)[:6]
    twin.capture_set(view, ps, names=names)
    t_set, _ = timed(lambda: twin.capture_set(view, ps, names=names), max(1, repeat // 2))
    rng = np.random.default_rng(0)
    t_ref, _ = timed(lambda: numpy_reference(twin, view, cmd, rng), repeat)
    exact = twin.with_(shot="poisson")
    ev = exact.view(scene)
    exact.capture(ev, cmd)
    t_pois, _ = timed(lambda: exact.capture(ev, cmd), max(1, repeat // 2))
    h, w = twin.camera_shape
    print(f"{label:34s} {w:4d}x{h:<4d} ss={view.supersample}  view {t_view * 1e3:8.0f} ms  "
          f"frame {t_frame * 1e3:7.1f} ms  set/frame {t_set / len(names) * 1e3:7.1f} ms  "
          f"numpy-ref {t_ref * 1e3:7.1f} ms (ratio {t_ref / t_frame:4.1f})  "
          f"exact-Poisson {t_pois * 1e3:7.1f} ms")
    return t_frame


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="skip the 2048x2048 configurations")
    args = ap.parse_args(argv)
    plane = scenes.plane(tilt=(5.0, 10.0))
    print("median wall-clock times (2-core machine; figures are contended when shared)")
    bench("macro 160x120 (tests)", TwinRig.macro(camera=(160, 120)), plane, args.repeat)
    bench("macro 320x240 (tests)", TwinRig.macro(camera=(320, 240)), plane, args.repeat)
    bench("macro 640x480 (GE680)", TwinRig.macro(), plane, args.repeat)
    bench("macro 640x480 step block", TwinRig.macro(), scenes.step_block(), args.repeat)
    if not args.quick:
        bench("macro 2048x2048 (Adimec)", TwinRig.macro(camera="2048x2048"), plane, args.repeat)
        micro = TwinRig.micro()
        bench("micro 2048x2048 defocus on", micro, scenes.dot_grid(), max(3, args.repeat // 2))
        bench("micro 256x256 defocus on", TwinRig.micro(camera=(256, 256)), scenes.dot_grid(),
              args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
