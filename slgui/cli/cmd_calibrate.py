"""``slgui calibrate`` (projector-camera rig) and ``slgui calibrate-intensity`` (LUT).

``slgui calibrate --patterns DIR --poses DIR --board checker:9x7:15 --out rig.json``
    ``--poses`` holds one sub-folder per board pose with the captures named like the
    pattern images. Poses whose board is not found (or whose frames are missing or of
    the wrong size) are skipped with a message; fewer than three usable poses is an
    error and no file is written.

``slgui calibrate-intensity SWEEP_DIR --out lut.json [--verify DIR] [--drift DIR]``
    ``SWEEP_DIR`` holds the captures of uniform levels named ``lvlNNN.png`` (or
    ``lvlNNN_K.png`` for repeated frames, averaged), as the sweep pattern set of
    :class:`slgui.core.calibration.intensity.SweepPlan` names them. ``--verify`` is the
    same sweep re-captured with the LUT applied (residual, thesis Fig 26); ``--drift``
    holds sub-folders ``tMINUTES`` of repeated sweeps (thesis Figs 27-28). Writes the LUT
    file and a plot PNG.

``slgui intensity-sweep --out DIR [--step 5] [--lut lut.json]``
    writes the sweep's pattern folder (uniform levels ``lvlNNN``) to project.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

from ..core.calibration.boards import BoardSpec
from ..core.calibration.intensity import (LUT_KINDS, THESIS_RESIDUAL_TOL, SweepPlan,
                                          analyse_response, drift_analysis, linearity_residual,
                                          measure_response)
from ..core.calibration.model import LensModel
from ..core.calibration.projector import CORNER_METHODS
from ..core.calibration.session import BOARD_SOURCES, CalibrationOptions, CalibrationSession
from ..core.calibration.bundle import LOSSES
from ..io.atomic import atomic_write_bytes
from ..io.images import IMAGE_EXTS, read_grey
from ..io.lutfile import save_lut
from ..io.opencv_yaml import RIG_STYLES, load_camera_yaml, save_opencv_yaml
from ..io.report import figure_png
from ..io.patternset import frame_files, load_frames, load_pattern_set
from ..io.rigfile import load_rig, save_rig

__all__ = ["register", "run_calibrate", "run_calibrate_intensity", "run_intensity_sweep",
           "read_sweep_folder"]


def _say(msg: str) -> None:
    print(msg, file=sys.stderr)


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d+)[xX](\d+)", text.strip())
    if not m:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}")
    return int(m.group(1)), int(m.group(2))


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate", help="calibrate a projector-camera rig from board poses",
        description="Camera calibration, projector calibration as an inverse camera, stereo "
                    "extrinsics and joint bundle adjustment -> rig file.")
    p.add_argument("--patterns", required=True, help="pattern folder (manifest.json + images)")
    p.add_argument("--poses", required=True, help="folder with one sub-folder per board pose")
    p.add_argument("--board", required=True,
                   help="checker:COLSxROWS:SQUARE_MM | circles:COLSxROWS:PITCH_MM | "
                        "charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT | dots:COLSxROWS:PITCH_MM")
    p.add_argument("--out", required=True, help="rig file to write (JSON)")
    p.add_argument("--corners", choices=CORNER_METHODS, default="homography",
                   help="projector corners by local homography (Moreno-Taubin) or direct "
                        "sub-pixel sampling of the phase maps (default homography)")
    p.add_argument("--patch", type=int, default=None,
                   help="local-homography patch half-size in camera px (default: from spacing)")
    p.add_argument("--board-source", choices=BOARD_SOURCES, default="auto",
                   help="find the board in the white frame, the mean image, or either")
    p.add_argument("--corner-blur", type=float, default=0.0,
                   help="refine chessboard corners on an image smoothed by this sigma (px); "
                        "helps with aliased or noisy edges (default 0: OpenCV's refinement)")
    p.add_argument("--radial", type=int, choices=(0, 1, 2, 3), default=3,
                   help="camera radial distortion terms (default 3: k1 k2 k3)")
    p.add_argument("--zero-tangential", action="store_true", help="camera: no p1, p2")
    p.add_argument("--fix-aspect", action="store_true", help="camera: fix fy/fx")
    p.add_argument("--projector-model", default="full",
                   help="full | linear (thesis: no distortion) | radialN | radialN-notan")
    p.add_argument("--loss", choices=LOSSES, default="soft_l1", help="robust loss of the joint solve")
    p.add_argument("--loss-scale", type=float, default=1.0, help="robust loss scale, px")
    p.add_argument("--camera", default=None,
                   help="fix the camera intrinsics from a rig JSON or OpenCV camera YAML")
    p.add_argument("--yaml", default=None, help="also write OpenCV FileStorage (.yml/.xml)")
    p.add_argument("--yaml-style", choices=RIG_STYLES, default="procam")
    p.add_argument("--name", default=None, help="rig name stored in the file's metadata")
    p.add_argument("--leave-one-out", action="store_true",
                   help="also report the leave-one-pose-out spread of K and T")
    p.set_defaults(func=run_calibrate)

    q = subparsers.add_parser(
        "calibrate-intensity", help="camera-projector intensity response -> LUT + plot",
        description="Intensity calibration (thesis 3.2.1-3.2.2): response curve, linear "
                    "segment, linearising LUT, residual and drift.")
    q.add_argument("sweep", help="folder of sweep captures lvlNNN[_K].png")
    q.add_argument("--out", required=True, help="LUT file to write (JSON)")
    q.add_argument("--plot", default=None, help="plot PNG (default: next to --out)")
    q.add_argument("--kind", choices=LUT_KINDS, default="table",
                   help="table: measured inverse; linear: restrict to the linear segment; "
                        "gamma: fitted exponent")
    q.add_argument("--roi", type=_size, default=(200, 200), help="centre ROI WxH (default 200x200)")
    q.add_argument("--linear-tol", type=float, default=None,
                   help="max deviation (grey levels) inside the linear segment")
    q.add_argument("--verify", default=None, help="sweep re-captured with the LUT applied")
    q.add_argument("--tol", type=float, default=THESIS_RESIDUAL_TOL,
                   help="residual tolerance for --verify (default 2.5 grey levels)")
    q.add_argument("--drift", default=None, help="folder of tMINUTES sub-folders of sweeps")
    q.add_argument("--drift-levels", default=None,
                   help="levels for the drift report, e.g. 40,210 (default: lowest, highest)")
    q.set_defaults(func=run_calibrate_intensity)

    w = subparsers.add_parser(
        "intensity-sweep", help="write the uniform-level pattern folder of an intensity sweep",
        description="Pattern folder (images + manifest) of uniform levels lvlNNN for "
                    "calibrate-intensity; with --lut the levels go through that LUT (the "
                    "re-measurement of thesis Figs 25-26).")
    w.add_argument("--out", required=True, help="new pattern folder")
    w.add_argument("--projector", type=_size, default=(1024, 768), help="WxH (default 1024x768)")
    w.add_argument("--lo", type=int, default=0)
    w.add_argument("--hi", type=int, default=255)
    w.add_argument("--step", type=int, default=1)
    w.add_argument("--lut", default=None, help="LUT file to apply (verification sweep)")
    w.set_defaults(func=run_intensity_sweep)


# -- calibrate ---------------------------------------------------------------------------------
def _camera_prior(path: str):
    p = Path(path)
    if p.suffix.lower() == ".json":
        return load_rig(p).camera
    return load_camera_yaml(p)


def run_calibrate(args) -> int:
    board = BoardSpec.parse(args.board)
    ps = load_pattern_set(args.patterns)
    files = frame_files(args.patterns)
    poses_dir = Path(args.poses)
    if not poses_dir.is_dir():
        raise ValueError(f"poses folder not found: {poses_dir}")
    out = Path(args.out)
    if not out.parent.exists():
        raise ValueError(f"output folder does not exist: {out.parent}")
    opts = CalibrationOptions(
        camera_model=LensModel(radial=args.radial, tangential=not args.zero_tangential,
                               fix_aspect=args.fix_aspect),
        projector_model=LensModel.parse(args.projector_model), corner_method=args.corners,
        patch_half_size=args.patch, board_source=args.board_source,
        subpix_blur_px=args.corner_blur, loss=args.loss,
        loss_scale_px=args.loss_scale)
    prior = _camera_prior(args.camera) if args.camera else None
    session = CalibrationSession(board, ps, opts)
    subdirs = sorted(d for d in poses_dir.iterdir() if d.is_dir())
    if not subdirs:
        raise ValueError(f"no pose sub-folders in {poses_dir}")
    for d in subdirs:
        try:
            frames = load_frames(d, ps, files=files)
            rec = session.add_pose(frames, name=d.name)
        except ValueError as e:
            _say(f"slgui calibrate: skipping pose {d.name}: {str(e).splitlines()[0]}")
            continue
        print(f"pose {rec.name}: {rec.n_camera} corners, {rec.n_projector} with projector "
              f"coordinates (board in {rec.board_source} image)")
        for w in rec.warnings:
            print(f"  warning: {w}")
    n = len(session.poses)
    if n < 3:
        raise ValueError(f"only {n} usable pose(s) of {len(subdirs)}; at least 3 are needed")
    res = session.solve(camera_lens=prior)
    _print_result(session, res)
    if args.leave_one_out:
        _print_loo(session.leave_one_out(camera_lens=prior))
    rig = res.rig
    if prior is not None:
        rig.extra["calibration"]["camera_fixed_from"] = str(args.camera)
    save_rig(rig, out, name=args.name)
    print(f"wrote {out}")
    if args.yaml:
        save_opencv_yaml(rig, args.yaml, args.yaml_style)
        print(f"wrote {args.yaml}")
    return 0


def _print_result(session: CalibrationSession, res) -> None:
    rig = res.rig
    print(f"camera RMS {res.camera_rms:.4f} px, projector RMS {res.projector_rms:.4f} px, "
          f"stereo RMS {res.stereo_rms:.4f} px ({len(res.names)} poses)")
    for dev, lens in (("camera", rig.camera), ("projector", rig.projector)):
        d = ", ".join(f"{v:.5g}" for v in lens.dist)
        print(f"{dev:9s} {lens.width}x{lens.height}: fx {lens.fx:.3f} fy {lens.fy:.3f} "
              f"cx {lens.cx:.3f} cy {lens.cy:.3f} dist ({d})")
    ang = float(np.degrees(np.linalg.norm(_rvec(rig.R))))
    print(f"extrinsics: R {ang:.3f} deg, T ({', '.join(f'{t:.3f}' for t in rig.T)}) mm, "
          f"baseline {rig.baseline_mm:.3f} mm")
    for v in res.per_view:
        flag = "  OUTLIER" if v["outlier"] else ""
        print(f"  {v['name']}: camera {v['camera_rms_px']} px, projector "
              f"{v['projector_rms_px']} px{flag}")
    cov = session.coverage()
    print("coverage: " + ", ".join(f"{k} {100 * c.cell_fraction:.0f} % of cells, "
                                   f"{100 * c.hull_fraction:.0f} % of area"
                                   for k, c in cov.items()))
    if res.outlier_views:
        print(f"outlier views (consider dropping): {', '.join(res.outlier_views)}")


def _rvec(R):
    import cv2

    return cv2.Rodrigues(np.asarray(R))[0].ravel()


def _print_loo(loo: dict) -> None:
    print("leave-one-pose-out spread (std / range):")
    for k in sorted(loo["spread"]):
        print(f"  {k}: {loo['spread'][k]:.3f} / {loo['range'][k]:.3f}")


# -- calibrate-intensity -----------------------------------------------------------------------
_LVL = re.compile(r"(?:lvl|level)[_-]?(\d+)(?:[_-](\d+))?$", re.IGNORECASE)


def read_sweep_folder(folder: str | Path) -> dict[int, list[np.ndarray]]:
    """``{level: [frames]}`` from ``lvlNNN[_K].<image>`` files of ``folder``."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"sweep folder not found: {folder}")
    out: dict[int, list[np.ndarray]] = {}
    for p in sorted(folder.iterdir()):
        if p.suffix.lower() not in IMAGE_EXTS:
            continue
        m = _LVL.fullmatch(p.stem)
        if m:
            out.setdefault(int(m.group(1)), []).append(read_grey(p))
    if len(out) < 3:
        raise ValueError(f"{folder}: {len(out)} sweep levels found; need >= 3 images named "
                         "lvlNNN.png (or lvlNNN_K.png for repeats)")
    return out


def run_intensity_sweep(args) -> int:
    from ..io.lutfile import load_lut
    from ..io.patternset import write_pattern_set

    plan = SweepPlan.make(args.lo, args.hi, args.step)
    lut = load_lut(args.lut)[0].to_dict() if args.lut else None
    ps = plan.pattern_set(args.projector[0], args.projector[1], lut)
    write_pattern_set(ps, args.out)
    print(f"wrote {len(ps.frames)} sweep patterns ({plan.levels[0]}..{plan.levels[-1]} step "
          f"{args.step}{', through ' + args.lut if args.lut else ''}) to {args.out}")
    return 0


def _drift_folders(folder: str | Path) -> list[tuple[float, Path]]:
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"drift folder not found: {folder}")
    out = []
    for d in folder.iterdir():
        m = re.fullmatch(r"t(\d+(?:\.\d+)?)", d.name)
        if d.is_dir() and m:
            out.append((float(m.group(1)), d))
    if len(out) < 3:
        raise ValueError(f"{folder}: need >= 3 sub-folders tMINUTES (e.g. t000, t010, t020) "
                         f"of repeated sweeps, found {len(out)}")
    return sorted(out)


def run_calibrate_intensity(args) -> int:
    out = Path(args.out)
    if not out.parent.exists():
        raise ValueError(f"output folder does not exist: {out.parent}")
    plot = Path(args.plot) if args.plot else out.with_suffix(".png")
    curve = measure_response(read_sweep_folder(args.sweep), roi=args.roi)
    cal = analyse_response(curve, linear_tol=args.linear_tol)
    lut = cal.lut(args.kind)
    meta = {"kind": args.kind, "roi": list(args.roi), "analysis": cal.to_dict()}
    print(f"response: usable levels {cal.usable[0]:g}..{cal.usable[1]:g}, linear segment "
          f"{cal.linear[0]:g}..{cal.linear[1]:g} (slope {cal.slope:.4f}, max residual "
          f"{cal.linear_max_residual:.2f}), gamma {cal.gamma:.3f} (fit RMS {cal.gamma_rms:.2f})")
    for w in cal.warnings:
        print(f"  {w}")
    check = None
    if args.verify:
        vcurve = measure_response(read_sweep_folder(args.verify), roi=args.roi)
        check = linearity_residual(vcurve, tol=args.tol)
        meta["verify"] = check.to_dict()
        state = "within" if check.ok else "OUTSIDE"
        print(f"with LUT: residual max {check.max_abs:.2f}, RMS {check.rms:.2f} grey levels "
              f"({state} +-{args.tol:g}); within tolerance over levels {check.within}")
    drift = None
    if args.drift:
        tf = _drift_folders(args.drift)
        curves = [measure_response(read_sweep_folder(d), roi=args.roi) for _, d in tf]
        levels = None
        if args.drift_levels:
            try:
                levels = [float(v) for v in args.drift_levels.split(",")]
            except ValueError:
                raise ValueError(f"--drift-levels must be numbers like 40,210, got "
                                 f"{args.drift_levels!r}") from None
        drift = drift_analysis([t for t, _ in tf], curves, levels)
        meta["drift"] = drift.to_dict()
        for line in drift.verdicts():
            print(f"drift: {line}")
    png = _plot_png(cal, lut, check, drift)
    save_lut(lut, out, meta)
    atomic_write_bytes(plot, png)
    print(f"wrote {out} and {plot}")
    return 0


def _plot_png(cal, lut, check, drift) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    c = cal.curve
    fig = Figure(figsize=(11, 8), dpi=90)
    FigureCanvasAgg(fig)
    ax = fig.subplots(2, 2)
    a = ax[0, 0]
    a.plot(c.levels, c.mean, ".", ms=3, label="captured (ROI mean)")
    x = np.linspace(cal.linear[0], cal.linear[1], 50)
    a.plot(x, cal.slope * x + cal.intercept, "r-", lw=1.5, label="linear fit")
    a.axvspan(*cal.usable, color="0.9", label="usable range")
    a.axvspan(*cal.linear, color="#cfe8cf", label="linear segment")
    if cal.camera_saturation_level is not None:
        a.axvline(cal.camera_saturation_level, color="m", ls="--", label="camera saturation")
    a.set(xlabel="projected intensity", ylabel="captured intensity",
          title="camera-projector intensity response (Fig 24)")
    a.legend(fontsize=7)
    a = ax[0, 1]
    lv = np.arange(lut.max_level + 1)
    a.plot(lv, lut.encode_float(lv / lut.max_level), "k-")
    a.set(xlabel="desired linear level", ylabel="projector command", title=f"{lut.kind} LUT")
    a = ax[1, 0]
    if check is not None:
        a.plot(check.levels, check.residual, ".-", ms=3)
        a.axhline(check.tol, color="r", ls="--")
        a.axhline(-check.tol, color="r", ls="--")
        a.set(title="residual with LUT applied (Fig 26)")
    else:
        r = c.mean - (cal.slope * c.levels + cal.intercept)
        a.plot(c.levels, r, ".", ms=3)
        a.set(title="deviation from the linear fit (no LUT)")
    a.set(xlabel="projected level", ylabel="grey levels")
    a = ax[1, 1]
    if drift is not None:
        for i, lvl in enumerate(drift.levels):
            a.plot(drift.times_min, drift.error[i], "o-", ms=3, label=f"level {lvl:g}")
        a.legend(fontsize=7)
        a.set(xlabel="time (min)", ylabel="intensity error", title="noise over time (Figs 27-28)")
    else:
        a.plot(c.levels, c.spatial_std, ".", ms=3)
        a.set(xlabel="projected level", ylabel="ROI std (grey levels)", title="ROI noise")
    fig.tight_layout()
    return figure_png(fig, dpi=100, tight=False)
