"""``slgui compensate build|apply|angle``: error compensation tables (thesis 4.3, 4.5).

* ``build phase`` -- phase-error LUT from a flat target (4.3.1); on the twin it also
  scans a second plane with and without the table and prints the plane RMS before/after.
* ``build xyz``   -- overall XYZ compensation (eqs. 23-26) from a circle grid moved by the
  stage (twin: reference planes every ``--step`` mm, validation on held-out positions,
  per-axis improvement as thesis Table 11), or from a reference table CSV.
* ``apply``       -- correct a point cloud (PLY) or reconstruct frames with the rig's tables.
* ``angle``       -- optimal/pessimal fringe angle (eq. 19) and the block height error at
  vertical, optimal and pessimal fringes (thesis Table 6).

The tables are stored in the rig file (``"compensation"`` key) written with ``--out``;
``slgui decode``/``scan`` and the GUI apply them automatically during reconstruction.
"""
from __future__ import annotations

import dataclasses

from pathlib import Path

import numpy as np

from ..core.compensate import (angle_sensitivity, attach_compensation, axis_improvement,
                               build_phase_lut, build_xyz_compensation, compensation_of,
                               optimal_angle_from_scans, wrap_angle)
from ..core.evaluate.plane_z import analyze_plane_position, central_roi, thesis_offsets
from ..core.evaluate.step_block import analyze_step_block
from ..core.evaluate.xy_grid import grid_model
from .cmd_evaluate import (_grid_arg, _real_scan, add_out_args, add_real_args, add_twin_args,
                           numbered_folders, scanner_from_args, write_outputs)

__all__ = ["register", "phase_experiment", "xyz_experiment", "angle_experiment",
           "read_reference_csv"]


def _save_rig(rig, out) -> None:
    from ..io.rigfile import save_rig

    if not out:
        return
    if Path(out).suffix.lower() != ".json":
        raise ValueError(f"--out must be a rig file ending in .json, got {Path(out).name}")
    save_rig(rig, out)
    print(f"wrote {out}")


# -- phase LUT ----------------------------------------------------------------------------------
def _centre_row_profile(res, plane):
    from ..core.evaluate.plane_z import plane_errors

    h = res.points.shape[0] // 2
    row = res.points[h]
    ok = res.valid[h]
    prof = np.full(row.shape[0], np.nan)
    prof[ok] = plane_errors(row[ok], *plane)
    return prof


def phase_experiment(scanner, build_plane, test_plane, ideal="plane", roi_fraction=0.8,
                     nbins: int = 128) -> dict:
    """Build a LUT on ``build_plane``, measure ``test_plane`` without and with it."""
    res, _ = scanner.scan(build_plane)
    lut = build_phase_lut(scanner.ps, res.corr, ideal=ideal, rig=scanner.rig, nbins=nbins)
    before, view = scanner.scan(test_plane)
    after, _ = scanner.with_compensation(phase_lut=lut).scan(test_plane)
    plane = view.scene.truth("plane")
    roi = central_roi(before.valid.shape, roi_fraction)
    b = analyze_plane_position(before.points, before.valid, plane, roi=roi)
    a = analyze_plane_position(after.points, after.valid, plane, roi=roi)
    return {"lut": lut, "before": b, "after": a, "coverage_before": before.coverage,
            "coverage_after": after.coverage,
            "profiles": {"uncompensated": _centre_row_profile(before, plane),
                         "compensated": _centre_row_profile(after, plane)}}


def run_build_phase(args) -> int:
    from .evaluate_plots import plot_phase_lut

    if args.sim:
        from ..sim import scenes

        sc = scanner_from_args(args, twin_kw=_response_kw(args))
        z0 = scenes.MICRO_STANDOFF_MM if args.profile == "micro" else scenes.STANDOFF_MM
        r = phase_experiment(sc, scenes.plane(point=(0, 0, z0), tilt=(5.0, 8.0)),
                             scenes.plane(point=(0, 0, z0 + 0.01 * z0), tilt=(-4.0, 3.0)),
                             ideal=args.ideal, nbins=args.bins)
        lut, rig = r["lut"], sc.rig
        b, a = r["before"], r["after"]
        print(f"phase-error LUT ({', '.join(f'{n}: {c.peak_to_peak_px:.3g} px p-p' for n, c in lut.channels.items())}); "
              f"validation plane RMS {b.rms * 1e3:.3g} um -> {a.rms * 1e3:.3g} um "
              f"({100 * (1 - a.rms / b.rms):.1f} % lower), flatness {b.flatness * 1e3:.3g} -> "
              f"{a.flatness * 1e3:.3g} um")
        out = {"before": b.to_dict(), "after": a.to_dict(), "lut": lut.to_dict()}
        fig = plot_phase_lut(lut, r["profiles"])
    else:
        from ..io.patternset import load_pattern_set

        if not args.frames:
            raise ValueError("build phase needs --sim or --frames of a flat target")
        res, rig = _real_scan(args, args.frames)
        ps = load_pattern_set(args.patterns)
        lut = build_phase_lut(ps, res.corr, ideal=args.ideal, rig=rig, nbins=args.bins)
        print("phase-error LUT: " + ", ".join(f"{n}: {c.peak_to_peak_px:.3g} px peak-to-peak"
                                              for n, c in lut.channels.items()))
        out = {"lut": lut.to_dict()}
        fig = plot_phase_lut(lut)
    write_outputs(args, out, fig)
    _save_rig(attach_compensation(rig, phase_lut=lut), args.out)
    return 0


def _response_kw(args) -> dict:
    kw = {}
    if getattr(args, "gamma", None) is not None:
        kw["gamma"] = args.gamma
    if getattr(args, "s_curve", False):
        x = np.linspace(0.0, 1.0, 65)
        kw["response_curve"] = (0.5 - 0.5 * np.cos(np.pi * x)) ** 1.5
    return kw


# -- XYZ ------------------------------------------------------------------------------------------
def read_reference_csv(path) -> tuple[np.ndarray, np.ndarray]:
    """Reference table: header then rows ``X,Y,Z,Xs,Ys,Zs`` (world, measured; mm)."""
    text = Path(path).read_text(encoding="utf-8")
    rows = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if len(rows) < 2:
        raise ValueError(f"{path}: reference table is empty")
    try:
        data = np.array([[float(v) for v in ln.split(",")] for ln in rows[1:]])
    except ValueError:
        raise ValueError(f"{path}: rows must be 6 comma-separated numbers X,Y,Z,Xs,Ys,Zs") from None
    if data.ndim != 2 or data.shape[1] != 6:
        raise ValueError(f"{path}: rows must be 6 comma-separated numbers X,Y,Z,Xs,Ys,Zs")
    return data[:, :3], data[:, 3:]


def xyz_experiment(scanner, cols, rows, pitch, ref_offsets, val_offsets, methods=("idw", "tps"),
                   world="stage", stage_z0=None):
    """Reference volume from a circle grid on the stage; validation on held-out positions.

    ``world="stage"`` (thesis): world = nominal grid + stage offset, transform fitted
    (eq. 23); the held-out positions are compared with the same transform.
    ``world="truth"``: the twin's true centre positions (the sensor frame), no transform.
    """
    from ..sim import scenes
    from .twin_runs import grid_centres_3d

    dist = stage_z0 if stage_z0 is not None else scenes.STANDOFF_MM
    target = scenes.circle_grid(cols, rows, pitch, pitch / 2, asymmetric=False, distance=dist)
    model = grid_model(cols, rows, pitch)

    def collect(offs):
        W, M, T = [], [], []
        for z in offs:
            meas, truth, _ = grid_centres_3d(scanner, target, float(z), cols, rows)
            W.append(model + [0.0, 0.0, float(z)])
            M.append(meas)
            T.append(truth)
        return map(np.concatenate, (W, M, T))

    W, M, T = collect(ref_offsets)
    Wv, Mv, Tv = collect(val_offsets)
    out = {"reference_points": int(np.isfinite(M).all(1).sum()),
           "validation_points": int(np.isfinite(Mv).all(1).sum()), "methods": {}}
    for method in methods:
        if world == "truth":
            comp = build_xyz_compensation(T, M, method=method, transform=(np.eye(3), np.zeros(3)))
            ref = Tv
        else:
            comp = build_xyz_compensation(W, M, method=method)
            ref = Wv @ comp.R.T + comp.T
        C = comp.apply(Mv, outside="nan")
        out["methods"][method] = {"table": comp, "improvement": axis_improvement(ref, Mv, C),
                                  "covered": float(np.isfinite(C).all(1).mean())}
    return out


def run_build_xyz(args) -> int:
    from .evaluate_plots import plot_xyz_compensation

    cols, rows = _grid_arg(args.grid)
    if args.pitch is None:
        args.pitch = 0.04 if args.profile == "micro" else 6.0
    methods = [args.method] if args.method != "both" else ["idw", "tps"]
    if args.sim:
        if args.miscalibrate == 0.0 and not args.rig:
            args.miscalibrate = 1.0      # a perfect twin calibration leaves nothing to fix
        sc = scanner_from_args(args)
        micro = args.profile == "micro"
        half = args.range if args.range is not None else (0.1 if micro else 50.0)
        step = args.step if args.step is not None else (0.02 if micro else 10.0)
        vhalf = args.validate_range if args.validate_range is not None else (0.01 if micro else 5.0)
        vstep = args.validate_step if args.validate_step is not None else (0.004 if micro else 2.0)
        ref = thesis_offsets(half, step)
        val = thesis_offsets(vhalf, vstep)
        val = val[~np.isin(np.round(val, 6), np.round(ref, 6))]
        if args.profile == "micro":
            from ..sim import scenes
            z0 = scenes.MICRO_STANDOFF_MM
        else:
            z0 = None
        r = xyz_experiment(sc, cols, rows, args.pitch, ref, val, methods, args.world, z0)
        print(f"reference volume: {r['reference_points']} points at {len(ref)} positions; "
              f"validation: {r['validation_points']} points at {len(val)} positions")
        rows_plot, out = {}, {}
        for m, d in r["methods"].items():
            imp = d["improvement"]
            rows_plot[m] = imp
            out[m] = {k: v for k, v in imp.items()}
            print(f"  {m}: RMS x/y/z {_xyz(imp['rms_before'])} -> {_xyz(imp['rms_after'])} um, "
                  f"improvement {'/'.join(f'{v:.0f}' for v in imp['improvement_pct'])} % "
                  f"(thesis Table 11: 87/55/28 %)")
        table = r["methods"][methods[-1]]["table"]
        rig = sc.rig
        write_outputs(args, out, plot_xyz_compensation(rows_plot))
    else:
        if args.reference:
            W, M = read_reference_csv(args.reference)
        else:
            if not args.scans:
                raise ValueError("build xyz needs --sim, --reference CSV or --scans of the grid")
            from ..core.evaluate.circles import detect_circle_grid, surface_points_at

            model = grid_model(cols, rows, args.pitch)
            Ws, Ms = [], []
            for z, d in numbered_folders(args.scans):
                scan, rig_ = _real_scan(args, d)
                px = detect_circle_grid(scan.texture, cols, rows)
                sp = float(np.median(np.linalg.norm(np.diff(px.reshape(rows, cols, 2), axis=1), -1)))
                Ms.append(surface_points_at(rig_, scan.points, scan.valid, px, 0.75 * sp))
                Ws.append(model + [0.0, 0.0, z])
            W, M = np.concatenate(Ws), np.concatenate(Ms)
        table = build_xyz_compensation(W, M, method=methods[-1])
        print(f"xyz table: {len(table.measured)} reference points, transform RMS "
              f"{table.transform_rms * 1e3:.3g} um, errors RMS x/y/z "
              f"{_xyz(np.sqrt(np.mean(table.errors ** 2, 0)))} um")
        if not args.rig:
            raise ValueError("--rig is needed to store the table (the rig it corrects)")
        from ..io.rigfile import load_rig

        rig = load_rig(args.rig)
    table.outside = args.outside
    _save_rig(attach_compensation(rig, xyz=table), args.out)
    return 0


def _xyz(v) -> str:
    return "/".join(f"{x * 1e3:.3g}" for x in v)


# -- apply ----------------------------------------------------------------------------------------
def run_apply(args) -> int:
    from ..io.export import EXPORT_SUFFIXES, export_scan
    from ..io.rigfile import load_rig

    rig = load_rig(args.rig)
    lut, xyz = compensation_of(rig)
    if lut is None and xyz is None:
        raise ValueError(f"{args.rig} holds no compensation table (run 'slgui compensate build')")
    out = Path(args.out)
    if args.points:
        from ..io.pointcloud import read_ply, write_ply

        if xyz is None:
            raise ValueError("correcting a point cloud needs an xyz table in the rig file "
                             "(the phase LUT applies to frames: use --patterns/--frames)")
        if out.suffix.lower() != ".ply":
            raise ValueError("--out must be .ply when correcting a point cloud")
        d = read_ply(args.points)
        if not {"x", "y", "z"} <= set(d):
            raise ValueError(f"{args.points}: PLY has no x, y, z vertex fields")
        P = np.stack([d["x"], d["y"], d["z"]], 1).astype(np.float64)
        C = xyz.apply(P, outside=args.outside)
        keep = np.isfinite(C).all(1)
        grey = np.stack([d[k] for k in ("red", "green", "blue")], 1)[keep] if "red" in d else None
        write_ply(out, C[keep], colors=grey, comments=("slgui compensated", "units mm"))
        print(f"corrected {int(keep.sum())} of {len(P)} points -> {out}")
        return 0
    if not (args.patterns and args.frames):
        raise ValueError("give --points IN.ply, or --patterns and --frames to reconstruct")
    if out.suffix.lower() not in EXPORT_SUFFIXES:
        raise ValueError(f"--out must end in .ply or .stl, got {out.name}")
    if xyz is not None:
        xyz.outside = args.outside
        rig = attach_compensation(rig, xyz=xyz)
    args.rig_obj = rig
    from ..core.decode import DecodeOptions
    from ..core.pipeline import ReconstructOptions, reconstruct
    from ..io.patternset import frame_files, load_frames, load_pattern_set

    ps = load_pattern_set(args.patterns)
    frames = load_frames(args.frames, ps, files=frame_files(args.patterns))
    res = reconstruct(rig, ps, frames, ReconstructOptions(decode=DecodeOptions(
        sensor_bits=args.sensor_bits)))
    counts = export_scan(out, res.points, res.valid, res.texture, res.corr.quality,
                         res.corr.sensor_max)
    print(f"{counts['points']} compensated points -> {out}")
    return 0


# -- optimal fringe angle --------------------------------------------------------------------------
def angle_experiment(scanner_xy, block, plane, scanner_for_angle, region_top="top",
                     region_base="base", height=None) -> dict:
    """Eq. 19 from plane/block scans, then the block height at vertical/optimal/pessimal."""
    rp, _ = scanner_xy.scan(plane)
    rb, _ = scanner_xy.scan(block)
    fa = optimal_angle_from_scans(rp.corr, rb.corr)
    rows = []
    for label, ang in (("vertical", 0.0), ("optimal", fa.pattern_angle_deg),
                       ("pessimal", fa.pessimal_pattern_angle_deg)):
        sc = scanner_for_angle(ang)
        # Table 6 measures the block at the pessimal angle on purpose: keep the grazing,
        # ill-conditioned rays the pipeline normally drops (min_angle_deg)
        sc.options = dataclasses.replace(sc.options, min_angle_deg=0.0)
        r, v = sc.scan(block)
        h = height if height is not None else float(v.scene.truth("height"))
        top = v.scene.region_mask(v, region_top)
        base = v.scene.region_mask(v, region_base)
        res = analyze_step_block(r.points, r.valid, {"top": h}, base_mask=base,
                                 step_masks={"top": top}, allow_missing=True)
        st = res.steps[0]
        rows.append({"label": label, "angle_deg": ang,
                     "thesis_angle_deg": wrap_angle(90.0 - ang),
                     "sensitivity": angle_sensitivity(ang, fa.du, fa.dv),
                     "measured_mm": st.measured_mm, "error_mm": st.error_mm,
                     "error_pct": st.error_pct, "std_mm": st.std_mm, "points": st.n_points})
    return {"angle": fa, "rows": rows}


def run_angle(args) -> int:
    from .evaluate_plots import plot_angle
    from .twin_runs import TwinScanner, rolled_projector

    if not args.sim:
        if not (args.plane and args.block and args.patterns):
            raise ValueError("angle needs --sim, or --patterns (u and v fringes) with --plane "
                             "and --block frame folders")
        rp, _ = _real_scan(args, args.plane)
        rb, _ = _real_scan(args, args.block)
        fa = optimal_angle_from_scans(rp.corr, rb.corr)
        print(_angle_line(fa))
        write_outputs(args, {"angle": fa.to_dict()})
        return 0
    from ..sim import scenes

    from .twin_runs import make_twin, perturbed_rig

    # the thesis linearised its projector first (intensity calibration, 3.2.1)
    twin = make_twin(args.profile, args.camera, args.seed, gamma=args.gamma)
    if args.roll:
        twin = rolled_projector(twin, args.roll)
    rig = perturbed_rig(twin.rig, args.miscalibrate) if args.miscalibrate else twin.rig
    sxy = TwinScanner(twin, args.angle_preset, {}, rig)
    z0 = scenes.STANDOFF_MM
    block = scenes.square_block(center=(0, 0, z0), size=30.0, height=5.0)
    plane = scenes.plane(point=(0, 0, z0))
    r = angle_experiment(sxy, block, plane,
                         lambda a: TwinScanner(twin, args.preset, {"angle_deg": a}, sxy.rig))
    print(_angle_line(r["angle"]))
    thesis = {"vertical": 3.92, "optimal": 1.39, "pessimal": 95.06}
    for row in r["rows"]:
        print(f"  {row['label']:8s} fringes at {row['angle_deg']:+7.2f} deg (thesis convention "
              f"{row['thesis_angle_deg']:+6.1f}), sensitivity {row['sensitivity']:.3f}: height "
              f"{row['measured_mm']:.3f} mm, error {row['error_pct']:.2f} % (std "
              f"{row['std_mm']:.3f} mm; thesis Table 6: {thesis[row['label']]} %)")
    write_outputs(args, {"angle": r["angle"].to_dict(), "rows": r["rows"]}, plot_angle(r["rows"]))
    return 0


def _angle_line(fa) -> str:
    return (f"optimal fringe angle {fa.pattern_angle_deg:+.2f} deg (slgui pattern angle; "
            f"{fa.thesis_angle_deg:+.1f} deg from the horizontal as eq. 19 reports it), "
            f"pessimal {fa.pessimal_pattern_angle_deg:+.2f} deg ({fa.thesis_pessimal_deg:+.1f}); "
            f"vertical fringes keep {100 * fa.vertical_sensitivity:.1f} % of the sensitivity "
            f"({fa.n_pixels} pixels)")


def register(sub) -> None:
    p = sub.add_parser("compensate", help="error compensation tables (thesis 4.3, 4.5)",
                       description=__doc__.split("\n\n")[0])
    cs = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    b = cs.add_parser("build", help="build a compensation table into a rig file")
    bs = b.add_subparsers(dest="table", metavar="TABLE", required=True)

    q = bs.add_parser("phase", help="phase-error LUT from a flat target (4.3.1)")
    add_twin_args(q, preset="thesis")
    add_real_args(q)
    q.add_argument("--frames", help="captured frames of a flat target")
    q.add_argument("--ideal", choices=("plane", "poly"), default="plane",
                   help="ideal phase: fitted plane through the rig (default) or a smooth surface")
    q.add_argument("--bins", type=int, default=128, help="phase bins of the table")
    q.add_argument("--gamma", type=float, default=None, help="twin: projector gamma (default 2.2)")
    q.add_argument("--s-curve", action="store_true", help="twin: non-sinusoidal S-shaped response")
    q.add_argument("--out", help="rig file to write with the table (JSON)")
    add_out_args(q)
    q.set_defaults(func=run_build_phase)

    q = bs.add_parser("xyz", help="overall XYZ compensation from a circle grid (eqs. 23-26)")
    add_twin_args(q)
    add_real_args(q)
    q.add_argument("--scans", help="folder of grid scans named by stage offset (mm)")
    q.add_argument("--reference", help="reference table CSV: X,Y,Z,Xs,Ys,Zs per row")
    q.add_argument("--grid", default="12x10", help="circles COLSxROWS (default 12x10)")
    q.add_argument("--pitch", type=float, default=None,
                   help="circle spacing in mm (default 6 macro, 0.04 micro)")
    q.add_argument("--method", choices=("idw", "tps", "both"), default="both",
                   help="idw: thesis 8-nearest weighting; tps: smooth spline (stored: the last)")
    q.add_argument("--range", type=float, default=None, help="twin: reference half range (mm)")
    q.add_argument("--step", type=float, default=None, help="twin: reference step (mm)")
    q.add_argument("--validate-range", type=float, default=None, help="twin: validation half range")
    q.add_argument("--validate-step", type=float, default=None, help="twin: validation step")
    q.add_argument("--world", choices=("stage", "truth"), default="stage",
                   help="twin: world from the stage and eq. 23 (thesis) or the exact truth")
    q.add_argument("--outside", choices=("raise", "keep", "nan"), default="raise",
                   help="stored policy for points outside the reference volume")
    q.add_argument("--out", help="rig file to write with the table (JSON)")
    add_out_args(q)
    q.set_defaults(func=run_build_xyz)

    q = cs.add_parser("apply", help="apply the rig's tables to a cloud or to frames")
    q.add_argument("--rig", required=True, help="rig file with compensation tables")
    q.add_argument("--points", help="point cloud to correct (PLY, camera frame, mm)")
    q.add_argument("--patterns", help="pattern folder (to reconstruct frames)")
    q.add_argument("--frames", help="captured frames folder")
    q.add_argument("--sensor-bits", type=int, help="camera bit depth of 16-bit containers")
    q.add_argument("--outside", choices=("raise", "keep", "nan"), default="raise",
                   help="points outside the reference volume: error (default), keep, drop")
    q.add_argument("--out", required=True, help="output .ply (or .stl when reconstructing)")
    q.set_defaults(func=run_apply)

    q = cs.add_parser("angle", help="optimal fringe angle (eq. 19) and Table 6 heights")
    add_twin_args(q, preset="thesis")
    add_real_args(q)
    q.add_argument("--angle-preset", default="multifreq-xy", help="u+v preset for eq. 19")
    q.add_argument("--roll", type=float, default=9.0,
                   help="twin: projector roll (deg) giving the thesis' 9 deg epipolar tilt")
    q.add_argument("--gamma", type=float, default=1.0,
                   help="twin: projector gamma (default 1 = linearised, as the thesis)")
    q.add_argument("--plane", help="frames of the reference plane (real)")
    q.add_argument("--block", help="frames of the raised block (real)")
    add_out_args(q)
    q.set_defaults(func=run_angle)
