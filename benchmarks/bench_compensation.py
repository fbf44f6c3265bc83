"""Error compensation at thesis settings on the macro twin (640x480 unless --camera).

Prints, in this process:

* phase-error LUT (4.3.1): plane RMS / flatness before and after, thesis 3-step patterns,
  with the twin's gamma 2.2 and with an S-shaped non-sinusoidal response;
* optimal fringe angle (eq. 19, twin projector rolled 9 deg as the thesis rig) and the
  5 mm block height error at vertical / optimal / pessimal fringes (thesis Table 6:
  3.92 %, 1.39 %, 95.06 %);
* overall XYZ compensation (eqs. 23-26): 12 x 10 circle grid, 10 mm steps over 100 mm,
  validation at 2 mm steps over 10 mm, a mis-calibrated rig; per-axis RMS and improvement
  for the thesis' 8-nearest IDW and the thin-plate spline (thesis Table 11: 87/55/28 %);
* speed of applying the XYZ table to a 640x480 point map: median of --repeat runs for
  IDW (k = 8 KD-tree) and the baked TPS grid, ratio TPS/IDW.

    .venv/bin/python benchmarks/bench_compensation.py [--camera 640x480] [--repeat 5] [--quick]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from slgui.cli.cmd_compensate import angle_experiment, phase_experiment, xyz_experiment  # noqa: E402
from slgui.cli.twin_runs import TwinScanner, make_twin, perturbed_rig, rolled_projector  # noqa: E402
from slgui.core.evaluate.plane_z import thesis_offsets  # noqa: E402
from slgui.sim import scenes  # noqa: E402

S_CURVE = (0.5 - 0.5 * np.cos(np.pi * np.linspace(0, 1, 65))) ** 1.5


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--camera", default="640x480")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="fewer reference planes (20 mm steps)")
    a = ap.parse_args()
    t0 = time.perf_counter()

    print("== phase-error LUT (thesis 3-step 5+1 fringe patterns), plane RMS / flatness, um")
    for label, kw in (("gamma 2.2", {}), ("S-curve response", {"response_curve": S_CURVE})):
        twin = make_twin("macro", a.camera, **kw)
        r = phase_experiment(TwinScanner(twin, "thesis"),
                             scenes.plane(point=(0, 0, 356.0), tilt=(5, 8)),
                             scenes.plane(point=(0, 0, 360.0), tilt=(-4, 3)))
        b, f = r["before"], r["after"]
        print(f"  {label:17s} RMS {b.rms * 1e3:8.1f} -> {f.rms * 1e3:7.1f}  flatness "
              f"{b.flatness * 1e3:8.1f} -> {f.flatness * 1e3:7.1f}  "
              f"({100 * (1 - f.rms / b.rms):.1f} % lower)")

    print("== optimal fringe angle (eq. 19), 5 mm block, thesis patterns at each angle, "
          "linearised projector")
    twin = rolled_projector(make_twin("macro", a.camera, gamma=1.0), 9.0)   # linearised
    r = angle_experiment(TwinScanner(twin, "multifreq-xy"),
                         scenes.square_block(center=(0, 0, 356.0), size=30.0, height=5.0),
                         scenes.plane(point=(0, 0, 356.0)),
                         lambda ang: TwinScanner(twin, "thesis", {"angle_deg": ang}))
    fa = r["angle"]
    print(f"  optimal {fa.thesis_angle_deg:+.2f} deg from horizontal (thesis 81), pessimal "
          f"{fa.thesis_pessimal_deg:+.2f} (thesis -8)")
    thesis = {"vertical": 3.92, "optimal": 1.39, "pessimal": 95.06}
    for row in r["rows"]:
        print(f"  {row['label']:8s} height {row['measured_mm']:.3f} mm, error "
              f"{row['error_pct']:6.2f} % (std {row['std_mm']:.2f} mm)  thesis {thesis[row['label']]} %")

    print("== overall XYZ compensation, mis-calibrated rig, 12x10 grid (6 mm pitch)")
    twin = make_twin("macro", a.camera)
    sc = TwinScanner(twin, "multifreq", rig=perturbed_rig(twin.rig))
    ref = thesis_offsets(50.0, 20.0 if a.quick else 10.0)
    val = thesis_offsets(5.0, 2.0)
    val = val[~np.isin(np.round(val, 6), np.round(ref, 6))]
    for world in ("stage", "truth"):
        r = xyz_experiment(sc, 12, 10, 6.0, ref, val, world=world)
        print(f"  world={world}: {r['reference_points']} reference points at {len(ref)} "
              f"planes, {r['validation_points']} held-out points at {len(val)} planes")
        for m, d in r["methods"].items():
            imp = d["improvement"]
            print(f"    {m}: RMS x/y/z " + "/".join(f"{v * 1e3:.1f}" for v in imp["rms_before"])
                  + " -> " + "/".join(f"{v * 1e3:.1f}" for v in imp["rms_after"])
                  + " um, improvement " + "/".join(f"{v:.0f}" for v in imp["improvement_pct"])
                  + " % (thesis 87/55/28 %)")
    tables = {m: d["table"] for m, d in r["methods"].items()}

    print(f"== applying the XYZ table to a {a.camera} point map (median of {a.repeat})")
    res, _ = sc.scan(scenes.plane(point=(0, 0, 356.0), extent=(-30, 30, -25, 25)))
    P = np.where(res.valid[..., None], res.points, np.nan).astype(np.float64)
    times = {}
    for m, tb in tables.items():
        tb.correction(P[:2, :2])            # build the KD-tree / baked grid once
        ts = []
        for _ in range(a.repeat):
            t = time.perf_counter()
            tb.apply(P, outside="keep")
            ts.append(time.perf_counter() - t)
        times[m] = statistics.median(ts)
        print(f"  {m}: {times[m] * 1e3:.1f} ms for {int(res.valid.sum())} points")
    print(f"  ratio tps/idw: {times['tps'] / times['idw']:.2f}")
    print(f"total {time.perf_counter() - t0:.0f} s (machine shared: figures are contended)")


if __name__ == "__main__":
    main()
