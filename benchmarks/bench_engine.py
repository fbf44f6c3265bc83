"""Acquisition engine figures: scan speed per acquisition mode against the direct library
path, cancel latency, GenTL grab rate, and a soak of many short scans (threads, memory).

All figures are measured in this process (ratios are to a baseline run here too):

* scan time, median of ``--repeat`` runs, for the hardware-timed, software-stepped and
  free-run engine scans of the macro twin, and the ratio to the library path
  (``twin.capture_set`` + ``reconstruct``) on the same twin;
* cancel latency (``cancel()`` -> ``RunFinished``) with the trigger paced in real time at
  the thesis' macro period (9800 us): median and max over ``--cancels`` runs;
* TLSimu (genicam 1.5.0) software-free-run grab rate through the GenTL driver;
* soak: ``--soak`` (default 1000) short scans in a row; threads before/after and the
  growth of the Python heap (tracemalloc) and of the process RSS between scan 100 and the
  last scan (target < 5 %).

    .venv/bin/python benchmarks/bench_engine.py [--camera 160x120] [--repeat 5] [--soak 1000]
"""
from __future__ import annotations

import argparse
import gc
import os
import statistics
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from slgui.core.patterns import make_preset  # noqa: E402
from slgui.core.pipeline import reconstruct  # noqa: E402
from slgui.engine import Engine, ScanSequence  # noqa: E402
from slgui.engine.events import FrameAcquired, RunFinished  # noqa: E402
from slgui.io.profiles import parse_profile  # noqa: E402


def _size(s: str) -> tuple[int, int]:
    w, h = s.lower().split("x")
    return int(w), int(h)


def profile(camera, projector, time_scale=0.0, seed=0):
    return parse_profile({
        "format": "slgui-rig-profile", "version": 1, "name": "bench",
        "twin": {"kind": "macro", "seed": seed, "scene": "plane", "exposure_ref_us": 4800.0,
                 "params": {"camera": list(camera), "projector": list(projector)}},
        "sync": {"exposure_us": 4800.0, "illumination_us": 4800.0, "pulse_width_us": 10.0,
                 "period_us": 9800.0},
        "camera": {"driver": "twin"}, "projector": {"driver": "twin"},
        "trigger": {"driver": "twin", "time_scale": time_scale}})


def rss_mb() -> float:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20
    except OSError:
        import resource
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def scan_speed(camera, projector, repeat):
    ps = make_preset("multifreq", *projector)
    with Engine() as eng:
        eng.connect(profile(camera, projector)).result(120)
        twin, view = eng.bench.twin, eng.bench.view()

        def library(out):
            for _ in range(repeat):
                t = time.perf_counter()
                reconstruct(twin.rig, ps, twin.capture_set(view, ps))
                out.append(time.perf_counter() - t)

        base, main_thread = [], []
        th = threading.Thread(target=library, args=(base,))   # the engine renders off the
        th.start()                                             # main thread too: same footing
        th.join()
        library(main_thread)
        b = statistics.median(base)
        print(f"library capture_set + reconstruct: {1e3 * b:8.1f} ms  (baseline, worker thread, "
              f"{len(ps.frames)} frames; {1e3 * statistics.median(main_thread):.1f} ms on the main thread)")
        for mode in ("hardware", "software", "freerun"):
            ts = []
            for _ in range(repeat):
                t = time.perf_counter()
                r = eng.run(ScanSequence(patterns=ps, sync=mode)).result(300)
                ts.append(time.perf_counter() - t)
                assert r.ok, r.message
            m = statistics.median(ts)
            print(f"engine {mode:<9} scan:              {1e3 * m:8.1f} ms  ratio {m / b:5.2f}  "
                  f"({len(ps.frames) / m:6.1f} frames/s)")


def cancel_latency(camera, projector, n):
    ps = make_preset("multifreq", *projector)
    lat, late = [], []
    with Engine() as eng:
        eng.connect(profile(camera, projector, time_scale=1.0)).result(120)
        for _ in range(n):
            frames, done = [], {}
            tok = eng.subscribe(lambda ev: frames.append(time.monotonic()) if isinstance(ev, FrameAcquired)
                                else done.setdefault("t", time.monotonic()) if isinstance(ev, RunFinished) else None)
            fut = eng.run(ScanSequence(patterns=ps, averages=4))
            while len(frames) < 6:
                time.sleep(0.001)
            t0 = time.monotonic()
            eng.cancel()
            fut.result(60)
            eng.unsubscribe(tok)
            lat.append(done["t"] - t0)
            late.append(sum(1 for t in frames if t > t0))
    print(f"cancel -> finished: median {1e3 * statistics.median(lat):.1f} ms, max {1e3 * max(lat):.1f} ms "
          f"(frame period 9.8 ms); frames after cancel: max {max(late)} over {n} runs")


def gentl_rate(frames=500):
    try:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "devices"))
        from gentl_producers import tlsimu_cti
        cti = tlsimu_cti()
    except Exception as e:
        print(f"GenTL TLSimu: not available ({e})")
        return
    from slgui.devices.gentl_camera import GenTLCamera
    with GenTLCamera([cti], serial="SN_InterfaceA_0") as cam:
        cam.start()
        cam.grab(2.0)
        t = time.perf_counter()
        for _ in range(frames):
            cam.grab(2.0)
        dt = time.perf_counter() - t
    print(f"GenTL TLSimu 512x512 Mono8 free run: {frames / dt:.0f} frames/s through the driver")


def soak(n, camera, projector):
    ps = make_preset("thesis", *projector)
    with Engine() as eng:
        eng.connect(profile(camera, projector)).result(120)
        eng.run(ScanSequence(patterns=ps)).result(60)
        gc.collect()
        threads0 = threading.active_count()
        tracemalloc.start()
        heap, rss = {}, {}
        t = time.perf_counter()
        for i in range(1, n + 1):
            r = eng.run(ScanSequence(patterns=ps)).result(60)
            if not r.ok:
                raise SystemExit(f"scan {i} failed: {r.message}")
            if i in (100, n) or i % 250 == 0:
                gc.collect()
                heap[i] = tracemalloc.get_traced_memory()[0] / 2 ** 20
                rss[i] = rss_mb()
        dt = time.perf_counter() - t
        threads1 = threading.active_count()
        tracemalloc.stop()
    k0 = 100 if n >= 100 else min(heap)
    print(f"soak: {n} scans of {len(ps.frames)} frames in {dt:.1f} s ({1e3 * dt / n:.1f} ms/scan)")
    print(f"  threads before {threads0}, after {threads1}")
    print(f"  python heap after scan {k0}: {heap[k0]:.2f} MB, after scan {n}: {heap[n]:.2f} MB "
          f"(growth {100 * (heap[n] - heap[k0]) / max(heap[k0], 1e-9):+.1f} %)")
    print(f"  process RSS after scan {k0}: {rss[k0]:.1f} MB, after scan {n}: {rss[n]:.1f} MB "
          f"(growth {100 * (rss[n] - rss[k0]) / rss[k0]:+.2f} %; target < 5 %)")
    print("  checkpoints (scan: heap MB / RSS MB): " +
          ", ".join(f"{i}: {heap[i]:.2f}/{rss[i]:.0f}" for i in sorted(heap)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--camera", default="160x120")
    ap.add_argument("--projector", default="256x192")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cancels", type=int, default=10)
    ap.add_argument("--soak", type=int, default=1000)
    a = ap.parse_args(argv)
    cam, proj = _size(a.camera), _size(a.projector)
    print(f"twin camera {cam[0]}x{cam[1]}, projector {proj[0]}x{proj[1]}; "
          f"{os.cpu_count()} CPUs (timings on a shared machine are contended)")
    scan_speed(cam, proj, a.repeat)
    cancel_latency(cam, proj, a.cancels)
    gentl_rate()
    if a.soak:
        soak(a.soak, cam, proj)


if __name__ == "__main__":
    main()
