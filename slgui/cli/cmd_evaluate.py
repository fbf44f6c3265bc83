"""``slgui evaluate plane-z|step-block|stability|xy-grid``: the thesis' evaluation experiments.

Each runs on the digital twin (``--sim``, exact ground truth) or on captured scans
(``--rig`` + ``--patterns`` + folders of frames), prints a summary, and optionally writes
the plot (``--plot OUT.png``) and the numbers (``--json OUT.json``).

Folders of real scans: ``--scans DIR`` holds one sub-folder of frames per stage position
(plane-z, xy-grid: named by the offset in mm, e.g. ``-0.5``) or per time (stability:
named by seconds since the first scan).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.evaluate.plane_z import (expected_planes_from_stage, plane_z_sweep,
                                     thesis_offsets)
from ..core.evaluate.stability import analyze_stability, run_stability
from ..core.evaluate.step_block import analyze_step_block
from ..core.evaluate.xy_grid import grid_model, xy_grid_sweep
from ..core.patterns import PRESETS
from ..io.atomic import atomic_write_text

__all__ = ["register", "numbered_folders", "write_outputs", "add_twin_args", "scanner_from_args"]


# -- shared argument groups -----------------------------------------------------------------
def add_twin_args(p, preset="multifreq") -> None:
    g = p.add_argument_group("digital twin")
    g.add_argument("--sim", action="store_true", help="run on the digital twin")
    g.add_argument("--profile", choices=("macro", "micro"), default="macro", help="twin rig")
    g.add_argument("--camera", default=None, help="twin camera WxH (default 640x480 / 512x512)")
    g.add_argument("--seed", type=int, default=0, help="twin noise seed")
    g.add_argument("--preset", default=preset, choices=sorted(PRESETS), help="pattern preset")
    g.add_argument("--defocus", action="store_true",
                   help="render depth-of-field blur (micro: off by default, standing in for "
                        "focus-fused captures; its DOF is ~4 um)")
    g.add_argument("--miscalibrate", type=float, default=0.0,
                   help="reconstruct with a mis-calibrated rig (scale of the calibration error)")


def add_real_args(p) -> None:
    g = p.add_argument_group("captured scans")
    g.add_argument("--rig", help="rig calibration JSON (real scans; optional with --sim)")
    g.add_argument("--patterns", help="pattern folder (manifest.json) of the captures")
    g.add_argument("--sensor-bits", type=int, help="camera bit depth of 16-bit containers")


def add_out_args(p) -> None:
    p.add_argument("--plot", help="write the plot (PNG)")
    p.add_argument("--json", help="write the results (JSON)")


def scanner_from_args(args, **kw):
    from ..io.rigfile import load_rig
    from .twin_runs import TwinScanner, make_twin, perturbed_rig

    twin_kw = dict(kw.pop("twin_kw", {}))
    twin_kw.setdefault("defocus", bool(getattr(args, "defocus", False)))
    twin = make_twin(args.profile, args.camera, args.seed, **twin_kw)
    rig = load_rig(args.rig) if getattr(args, "rig", None) else twin.rig
    if args.miscalibrate:
        rig = perturbed_rig(rig, args.miscalibrate)
    return TwinScanner(twin, kw.pop("preset", args.preset), kw.pop("preset_kw", {}), rig, **kw)


def numbered_folders(root) -> list[tuple[float, Path]]:
    """Sub-folders of ``root`` whose names are numbers, sorted by value."""
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"scans folder not found: {root}")
    out = []
    for d in root.iterdir():
        if d.is_dir():
            try:
                out.append((float(d.name), d))
            except ValueError:
                continue
    if not out:
        raise ValueError(f"{root}: no sub-folders named by a number (stage offset or time)")
    return sorted(out)


def _real_scan(args, folder):
    from ..core.decode import DecodeOptions
    from ..core.pipeline import ReconstructOptions, reconstruct
    from ..io.patternset import frame_files, load_frames, load_pattern_set
    from ..io.rigfile import load_rig

    if not args.rig or not args.patterns:
        raise ValueError("real scans need --rig and --patterns (or use --sim)")
    rig = load_rig(args.rig)
    ps = load_pattern_set(args.patterns)
    frames = load_frames(folder, ps, files=frame_files(args.patterns))
    return reconstruct(rig, ps, frames, ReconstructOptions(decode=DecodeOptions(
        sensor_bits=args.sensor_bits))), rig


def write_outputs(args, result: dict, fig=None) -> None:
    from .evaluate_plots import save_png

    if getattr(args, "json", None):
        atomic_write_text(args.json, json.dumps(result, indent=1, default=_jsonable) + "\n")
    if getattr(args, "plot", None) and fig is not None:
        save_png(fig, args.plot)


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _need_mode(args, scans_attr="scans"):
    real = getattr(args, scans_attr, None) or getattr(args, "frames", None)
    if args.sim == bool(real):
        raise ValueError("choose --sim or captured scans (--scans/--frames)")


def _roi(args):
    if args.roi is None:
        return None, None
    if "x" in args.roi:
        w, h = (int(v) for v in args.roi.lower().split("x"))
        return None, (w, h)
    return float(args.roi), None


# -- plane-z ----------------------------------------------------------------------------------
def run_plane_z(args) -> int:
    from .evaluate_plots import plot_plane_z

    _need_mode(args)
    frac, size = _roi(args)
    if args.sim:
        from ..sim import scenes

        sc = scanner_from_args(args)
        z0 = scenes.MICRO_STANDOFF_MM if args.profile == "micro" else scenes.STANDOFF_MM
        plane = scenes.plane(point=(0.0, 0.0, z0))
        offs = thesis_offsets(args.range, args.step)

        def measure(o):
            res, view = sc.scan(plane, o)
            return res.points, res.valid, view.scene.truth("plane")
    else:
        folders = numbered_folders(args.scans)
        offs = [o for o, _ in folders]
        scans = {o: _real_scan(args, d)[0] for o, d in folders}
        ref = scans[min(offs, key=abs)]
        planes = dict(zip(offs, expected_planes_from_stage(
            ref.points[ref.valid], [o - min(offs, key=abs) for o in offs])))

        def measure(o):
            return scans[o].points, scans[o].valid, planes[o]
    res = plane_z_sweep(measure, offs, frac, size)
    s = res.summary()
    print(f"plane z sweep, {s['positions']} positions: RMS error max {s['rms_max'] * 1e3:.3g} / "
          f"min {s['rms_min'] * 1e3:.3g} / mean {s['rms_mean'] * 1e3:.3g} um; std max "
          f"{s['std_max'] * 1e3:.3g} / min {s['std_min'] * 1e3:.3g} / mean "
          f"{s['std_mean'] * 1e3:.3g} um")
    write_outputs(args, res.to_dict(), plot_plane_z(res))
    return 0


# -- step block -------------------------------------------------------------------------------
def _parse_floats(s: str, what: str) -> list[float]:
    try:
        v = [float(x) for x in s.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"{what} must be comma-separated numbers, got {s!r}") from None
    if not v:
        raise ValueError(f"{what} is empty")
    return v


def step_block_twin(args, hdr=None):
    """Scan the twin's step block (specular if asked); returns (StepBlockResult, ScanResult, view)."""
    from ..sim import scenes

    sc = scanner_from_args(args, hdr_exposures=hdr)
    kw = {"specular": args.specular, "shininess": args.shininess} if args.specular else {}
    block = scenes.make("step-block", micro=args.profile == "micro", **kw)
    res, view = sc.scan(block)
    cert = dict(view.scene.truth("step_heights"))
    masks = {n: view.scene.region_mask(view, n) for n in cert}
    base = view.scene.region_mask(view, "base")
    out = analyze_step_block(res.points, res.valid, cert, base_mask=base, step_masks=masks,
                             allow_missing=True)
    truth_valid = view.valid
    err = np.linalg.norm(res.points - view.points, axis=-1)[res.valid & truth_valid]
    stats = {"coverage": float(res.valid[truth_valid].mean()),
             "median_error_mm": float(np.median(err)) if err.size else float("nan"),
             "p95_error_mm": float(np.percentile(err, 95)) if err.size else float("nan"),
             "saturated": float(res.corr.masks["saturated"][truth_valid].mean())}
    return out, stats


def run_step_block(args) -> int:
    from .evaluate_plots import plot_step_block

    _need_mode(args)
    results, report = {}, {}
    if args.sim:
        r1, s1 = step_block_twin(args)
        results["single exposure"] = r1
        report["single exposure"] = {**r1.to_dict(), **s1}
        if args.hdr:
            exps = _parse_floats(args.hdr, "--hdr")
            r2, s2 = step_block_twin(args, exps)
            results[f"HDR {len(exps)} exposures"] = r2
            report[f"HDR {len(exps)} exposures"] = {**r2.to_dict(), **s2}
    else:
        if not args.certified:
            raise ValueError("real step block needs --certified heights (e.g. 1.0,2.5,5.0)")
        res, _ = _real_scan(args, args.frames)
        cert = {f"step_{h:g}": h for h in _parse_floats(args.certified, "--certified")}
        r1 = analyze_step_block(res.points, res.valid, cert)
        results["scan"] = r1
        report["scan"] = {**r1.to_dict(), "coverage": res.coverage}
    for label, r in results.items():
        extra = report[label]
        cov = f", coverage {100 * extra['coverage']:.1f} %" if "coverage" in extra else ""
        err = (f", median |error| {extra['median_error_mm'] * 1e3:.3g} um"
               if "median_error_mm" in extra else "")
        print(f"{label}{cov}{err}")
        for s in r.steps:
            if not np.isfinite(s.measured_mm):
                print(f"  {s.name}: certified {s.certified_mm:g} mm, NOT MEASURED "
                      f"({s.n_points} valid points)")
                continue
            print(f"  {s.name}: certified {s.certified_mm:g} mm, measured {s.measured_mm:.4f} mm "
                  f"(error {s.error_mm * 1e3:+.1f} um, {s.error_pct:.2f} %, std "
                  f"{s.std_mm * 1e3:.3g} um, {s.n_points} points)")
    write_outputs(args, report, plot_step_block(results))
    return 0


# -- stability --------------------------------------------------------------------------------
def run_stability_cmd(args) -> int:
    from .evaluate_plots import plot_stability

    _need_mode(args)
    if args.sim:
        from ..sim import scenes

        sc = scanner_from_args(args)
        z0 = scenes.MICRO_STANDOFF_MM if args.profile == "micro" else scenes.STANDOFF_MM
        plane = scenes.plane(point=(0.0, 0.0, z0))
        clock = [0.0]

        def scan(t):
            res, view = sc.scan(plane, args.offset)
            return res.points, res.valid, view.scene.truth("plane")

        res = run_stability(scan, args.interval, args.duration, clock=lambda: clock[0],
                            sleep=lambda dt: clock.__setitem__(0, clock[0] + dt))
    else:
        folders = numbered_folders(args.scans)
        scans = [_real_scan(args, d)[0] for _, d in folders]
        res = analyze_stability([t for t, _ in folders], [(r.points, r.valid) for r in scans])
    s = res.summary()
    print(f"stability: {s['scans']} scans over {s['duration_s'] / 60:.1f} min, RMS deviation "
          f"from the first scan mean {s['dev_rms_mean'] * 1e3:.3g} um (max "
          f"{s['dev_rms_max'] * 1e3:.3g} um), max drift {s['drift_max'] * 1e3:.3g} um"
          + (f", RMS error {s['error_rms_mean'] * 1e3:.3g} um" if "error_rms_mean" in s else ""))
    write_outputs(args, res.to_dict(), plot_stability(res))
    return 0


# -- xy grid ----------------------------------------------------------------------------------
def _grid_arg(s: str) -> tuple[int, int]:
    try:
        c, r = (int(v) for v in s.lower().split("x"))
    except ValueError:
        raise ValueError(f"--grid must be COLSxROWS, got {s!r}") from None
    return c, r


def run_xy_grid(args) -> int:
    from ..core.evaluate.circles import detect_circle_grid, surface_points_at
    from .evaluate_plots import plot_xy_grid

    _need_mode(args)
    cols, rows = _grid_arg(args.grid)
    if args.pitch is None:
        args.pitch = 0.04 if args.profile == "micro" else 6.0
    model = grid_model(cols, rows, args.pitch)
    if args.sim:
        from ..sim import scenes
        from .twin_runs import grid_centres_3d

        sc = scanner_from_args(args)
        micro = args.profile == "micro"
        dist = scenes.MICRO_STANDOFF_MM if micro else scenes.STANDOFF_MM
        target = scenes.circle_grid(cols, rows, args.pitch, args.pitch / 2, asymmetric=False,
                                    distance=dist)
        half = args.range if args.range is not None else (0.1 if micro else 30.0)
        step = args.step if args.step is not None else (0.01 if micro else 10.0)
        offs = thesis_offsets(half, step)

        def measure(o):
            meas, truth, _ = grid_centres_3d(sc, target, o, cols, rows)
            return meas, truth
        res = xy_grid_sweep(measure, offs)
    else:
        folders = numbered_folders(args.scans)

        def measure(o):
            d = dict(folders)[o]
            scan, rig = _real_scan(args, d)
            px = detect_circle_grid(scan.texture, cols, rows)
            sp = float(np.median(np.linalg.norm(np.diff(px.reshape(rows, cols, 2), axis=1), -1)))
            return surface_points_at(rig, scan.points, scan.valid, px, 0.75 * sp), None
        res = xy_grid_sweep(measure, [o for o, _ in folders], model=model)
    s = res.summary()
    print(f"circle grid {cols}x{rows}, {s['positions']} positions, {s['points']} centres: RMS "
          f"x {s['rms_x'] * 1e3:.3g} um (std {s['std_x'] * 1e3:.3g}), y {s['rms_y'] * 1e3:.3g} um "
          f"(std {s['std_y'] * 1e3:.3g}), z {s['rms_z'] * 1e3:.3g} um")
    write_outputs(args, res.to_dict(), plot_xy_grid(res))
    return 0


def register(sub) -> None:
    p = sub.add_parser("evaluate", help="evaluation experiments (thesis 4.1-4.2)",
                       description="Thesis evaluation experiments on the twin or on captured scans.")
    ev = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", required=True)

    q = ev.add_parser("plane-z", help="plane moved in z: RMS error and std per position (fig. 34)")
    add_twin_args(q)
    add_real_args(q)
    q.add_argument("--scans", help="folder of sub-folders named by stage offset (mm)")
    q.add_argument("--range", type=float, default=3.0, help="half range in mm (default 3)")
    q.add_argument("--step", type=float, default=0.1, help="step in mm (default 0.1)")
    q.add_argument("--roi", default="0.5",
                   help="central ROI: fraction of each side or WxH pixels (thesis 200x200)")
    add_out_args(q)
    q.set_defaults(func=run_plane_z)

    q = ev.add_parser("step-block", help="certified step block heights (Table 5); --hdr for "
                                         "shiny parts")
    add_twin_args(q)
    add_real_args(q)
    q.add_argument("--frames", help="folder of captured frames (real step block)")
    q.add_argument("--certified", help="certified heights in mm, e.g. 1.0,2.5,5.0")
    q.add_argument("--specular", type=float, default=0.0,
                   help="twin: specular lobe weight of the block (shiny metal: 0.5)")
    q.add_argument("--shininess", type=float, default=200.0, help="twin: specular exponent")
    q.add_argument("--hdr", help="also scan with these exposures merged, e.g. 0.05,0.2,1")
    add_out_args(q)
    q.set_defaults(func=run_step_block)

    q = ev.add_parser("stability", help="repeated plane scans every dt over T (fig. 38)")
    add_twin_args(q)
    add_real_args(q)
    q.add_argument("--scans", help="folder of sub-folders named by time (s)")
    q.add_argument("--interval", type=float, default=300.0, help="seconds between scans (5 min)")
    q.add_argument("--duration", type=float, default=7200.0, help="total seconds (120 min)")
    q.add_argument("--offset", type=float, default=0.0, help="twin: stage offset of the plane")
    add_out_args(q)
    q.set_defaults(func=run_stability_cmd)

    q = ev.add_parser("xy-grid", help="lateral x/y error from a circle grid")
    add_twin_args(q)
    add_real_args(q)
    q.add_argument("--scans", help="folder of sub-folders named by stage offset (mm)")
    q.add_argument("--grid", default="12x10", help="circles COLSxROWS (default 12x10)")
    q.add_argument("--pitch", type=float, default=None,
                   help="circle spacing in mm (default 6 macro, 0.04 micro)")
    q.add_argument("--range", type=float, default=None, help="twin: half range of z (mm)")
    q.add_argument("--step", type=float, default=None, help="twin: z step (mm)")
    add_out_args(q)
    q.set_defaults(func=run_xy_grid)
