"""Evaluation experiments and the acceptance test at full settings on the twin.

Prints, in this process (figures on a shared machine are contended):

* plane z sweep, thesis settings (+-3 mm, 0.1 mm steps, 200 x 200 px centre ROI), macro
  640x480: Table 4 figures (max/min/mean RMS error and std) and seconds per position;
* shiny step block (specular 0.5, shininess 200): coverage, saturated fraction, median
  point error and step heights, single exposure vs HDR (0.05, 0.2, 1);
* per-point depth uncertainty: predicted vs measured scatter of 16 repeated plane scans
  (macro 320x240 and micro 256x256), ratio per quartile of the predicted sigma;
* VDI/VDE 2634-2 acceptance: macro 640x480 and micro 512x512 (defocus off), PF/PS/SD/F
  against the profile limits and total seconds.

    .venv/bin/python benchmarks/bench_evaluate.py [--skip-acceptance] [--positions 61]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from slgui.cli.cmd_acceptance import PROFILES, twin_measurers  # noqa: E402
from slgui.cli.cmd_evaluate import step_block_twin  # noqa: E402
from slgui.cli.twin_runs import TwinScanner, make_twin  # noqa: E402
from slgui.core.evaluate.acceptance import MeasuringVolume, run_acceptance  # noqa: E402
from slgui.core.evaluate.plane_z import plane_z_sweep, thesis_offsets  # noqa: E402
from slgui.core.evaluate.uncertainty import depth_uncertainty  # noqa: E402
from slgui.core.pipeline import reconstruct  # noqa: E402
from slgui.sim import scenes  # noqa: E402


def plane_z(n_positions: int) -> None:
    twin = make_twin("macro", "640x480")
    sc = TwinScanner(twin)
    plane = scenes.plane(point=(0.0, 0.0, 356.0))
    offs = thesis_offsets()
    if n_positions < len(offs):
        offs = offs[np.linspace(0, len(offs) - 1, n_positions).round().astype(int)]

    def measure(o):
        res, view = sc.scan(plane, o)
        return res.points, res.valid, view.scene.truth("plane")

    t = time.perf_counter()
    r = plane_z_sweep(measure, offs, roi_size=(200, 200))
    dt = (time.perf_counter() - t) / len(offs)
    s = r.summary()
    print(f"== plane z sweep: {s['positions']} positions over +-3 mm, 200x200 px ROI "
          f"({dt:.2f} s per position)")
    print(f"  RMS error max/min/mean {s['rms_max'] * 1e3:.2f}/{s['rms_min'] * 1e3:.2f}/"
          f"{s['rms_mean'] * 1e3:.2f} um; std {s['std_max'] * 1e3:.2f}/{s['std_min'] * 1e3:.2f}/"
          f"{s['std_mean'] * 1e3:.2f} um")


def hdr() -> None:
    import argparse as _a

    args = _a.Namespace(profile="macro", camera="640x480", seed=0, preset="multifreq",
                        miscalibrate=0.0, rig=None, specular=0.5, shininess=200.0)
    print("== shiny step block: single exposure vs HDR (0.05, 0.2, 1)")
    for label, exps in (("single", None), ("HDR", [0.05, 0.2, 1.0])):
        t = time.perf_counter()
        r, s = step_block_twin(args, exps)
        hs = ", ".join(f"{x.name} {x.measured_mm:.4f}" if np.isfinite(x.measured_mm)
                       else f"{x.name} n/m" for x in r.steps)
        print(f"  {label:6s}: coverage {100 * s['coverage']:.1f} %, saturated "
              f"{100 * s['saturated']:.1f} %, median |error| {s['median_error_mm'] * 1e3:.1f} um, "
              f"p95 {s['p95_error_mm'] * 1e3:.1f} um; heights {hs} ({time.perf_counter() - t:.1f} s)")


def uncertainty() -> None:
    print("== per-point depth uncertainty: measured / predicted scatter per quartile")
    for profile, cam in (("macro", "320x240"), ("micro", (256, 256))):
        kw = {"defocus": False} if profile == "micro" else {}
        twin = make_twin(profile, cam, **kw)
        sc = TwinScanner(twin)
        z0 = scenes.MICRO_STANDOFF_MM if profile == "micro" else scenes.STANDOFF_MM
        plane = scenes.plane(point=(0.0, 0.0, z0), tilt=(4.0, -6.0),
                             texture=lambda x, y, f: 0.25 + 0.6 * (np.tanh(x / (0.2 * z0)) + 1) / 2)
        view = twin.view(plane)
        zs, pred = [], None
        for k in range(16):
            frames = twin.capture_set(view, sc.ps, rng=200 + k)
            res = reconstruct(sc.rig, sc.ps, frames, sc.options)
            zs.append(np.where(res.valid, res.points[..., 2], np.nan))
            if pred is None:
                pred = depth_uncertainty(sc.rig, res.corr, twin.sensor.noise_var_dn, ps=sc.ps,
                                         frames=frames)
        Z = np.stack(zs)
        ok = np.isfinite(Z).all(0) & np.isfinite(pred.sigma_z)
        meas = np.std(Z, 0, ddof=1)
        p = pred.sigma_z
        edges = np.quantile(p[ok], [0, 0.25, 0.5, 0.75, 1])
        ratios, figs = [], []
        for lo, hi in zip(edges[:-1], edges[1:]):
            b = ok & (p >= lo) & (p <= hi)
            m, q = np.sqrt(np.mean(meas[b] ** 2)), np.sqrt(np.mean(p[b] ** 2))
            ratios.append(m / q)
            figs.append(f"{q * 1e3:.3g}")
        print(f"  {profile}: predicted sigma_z per quartile {'/'.join(figs)} um, measured/"
              f"predicted {'/'.join(f'{x:.3f}' for x in ratios)}")


def acceptance() -> None:
    print("== VDI/VDE 2634-2 acceptance on the twin (profile limits)")
    for rig in ("macro", "micro"):
        prof = PROFILES[rig]
        kw = {"defocus": False} if rig == "micro" else {}
        cam = prof["camera"] if rig == "macro" else (512, 512)
        twin = make_twin(rig, cam, **kw)
        sc = TwinScanner(twin)
        t = time.perf_counter()
        ms, mb, mp = twin_measurers(sc, prof["artefacts"], prof["plane_size"])
        res = run_acceptance(MeasuringVolume(*prof["volume"]), prof["artefacts"], prof["limits"],
                             ms, mb, mp)
        parts = [f"{q} {d['value'] * 1e3:+.3g} um (limit {d['limit'] * 1e3:.3g})"
                 for q, d in res.summary().items()]
        print(f"  {rig}: {', '.join(parts)} -> {'PASS' if res.passed else 'FAIL'} "
              f"({time.perf_counter() - t:.0f} s, {len(res.rows)} rows)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--positions", type=int, default=61, help="plane positions (thesis 61)")
    ap.add_argument("--skip-acceptance", action="store_true")
    a = ap.parse_args()
    t0 = time.perf_counter()
    plane_z(a.positions)
    hdr()
    uncertainty()
    if not a.skip_acceptance:
        acceptance()
    print(f"total {time.perf_counter() - t0:.0f} s (machine shared: figures are contended)")


if __name__ == "__main__":
    main()
