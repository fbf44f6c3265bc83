"""``slgui acceptance --sim [--rig macro|micro] --report OUT.html``: VDI/VDE 2634-2 test.

Probing error form/size (PF, PS) from a sphere at >= 10 positions, sphere-spacing error
(SD) from a ball bar at 7 positions and flatness error (F) from a plane at 6 positions,
with the standard's 0.3 % outlier allowance, on the digital twin of either rig; writes an
HTML report and a PDF next to it naming each quantity, its value and its limit.

The limits (MPE) default to the twin profile's specification below; ``--mpe`` overrides
them. On the micro twin the scans are taken all in focus (defocus off), standing in for
the focus-fused captures of the micro measuring technique (thesis 5.5).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from ..core.evaluate.acceptance import Artefacts, Limits, MeasuringVolume, run_acceptance
from ..io.atomic import atomic_write_text

__all__ = ["register", "PROFILES", "twin_measurers", "acceptance_report"]

# measuring volume, artefacts and the specification (MPE) of each twin profile, in mm
PROFILES = {
    "macro": {"volume": ((80.0, 60.0, 30.0), (0.0, 0.0, 356.0)),
              "artefacts": Artefacts(sphere_diameter=15.0, ballbar_length=40.0,
                                     ballbar_diameter=10.0, plane_length=60.0),
              "plane_size": (60.0, 40.0), "camera": "640x480",
              "limits": Limits(pf=0.25, ps=0.06, sd=0.10, f=0.30)},
    "micro": {"volume": ((0.40, 0.40, 0.10), (0.0, 0.0, 20.0)),
              "artefacts": Artefacts(sphere_diameter=0.08, ballbar_length=0.20,
                                     ballbar_diameter=0.05, plane_length=0.30),
              "plane_size": (0.30, 0.24), "camera": "512x512",
              "limits": Limits(pf=0.001, ps=0.0005, sd=0.0005, f=0.001)},
}


def _rot_from_x(d: np.ndarray) -> np.ndarray:
    """Rotation taking +x onto unit vector ``d`` (Rodrigues)."""
    x = np.array([1.0, 0.0, 0.0])
    v = np.cross(x, d)
    s, c = np.linalg.norm(v), float(x @ d)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([-1.0, -1.0, 1.0])
    k = v / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def _erode(m: np.ndarray, px: int = 1) -> np.ndarray:
    return cv2.erode(m.astype(np.uint8), np.ones((2 * px + 1, 2 * px + 1), np.uint8)).astype(bool)


def twin_measurers(scanner, art: Artefacts, plane_size, log=None):
    """``measure_sphere``, ``measure_ballbar``, ``measure_plane`` on the twin (segmentation
    by the scene's region masks, eroded by one pixel: silhouette pixels are trimmed as a
    scanner's edge filter does)."""
    from ..sim import scenes

    def sphere(c):
        sc = scenes.sphere(center=tuple(c), radius=art.sphere_diameter / 2)
        res, view = scanner.scan(sc)
        m = _erode(view.scene.region_mask(view, "sphere")) & res.valid
        return res.points[m]

    def ballbar(c, d):
        bb = scenes.ball_bar(center=(0.0, 0.0, 0.0), length=art.ballbar_length,
                             radius=art.ballbar_diameter / 2,
                             rod_radius=art.ballbar_diameter / 8)
        R = _rot_from_x(np.asarray(d, float))
        bb = bb.moved(R=R, t=np.asarray(c, float))
        res, view = scanner.scan(bb)
        a = _erode(view.scene.region_mask(view, "ball_a")) & res.valid
        b = _erode(view.scene.region_mask(view, "ball_b")) & res.valid
        return res.points[a], res.points[b]

    def plane(c, n):
        w, h = plane_size
        sc = scenes.plane(point=tuple(c), normal=tuple(n), extent=(-w / 2, w / 2, -h / 2, h / 2))
        res, view = scanner.scan(sc)
        m = _erode(view.scene.region_mask(view, "plane")) & res.valid
        return res.points[m]

    return sphere, ballbar, plane


def _limits_arg(s: str) -> Limits:
    try:
        pf, ps, sd, f = (float(x) for x in s.split(","))
    except ValueError:
        raise ValueError(f"--mpe must be PF,PS,SD,F in mm, got {s!r}") from None
    if min(pf, ps, sd, f) <= 0:
        raise ValueError("--mpe limits must be positive")
    return Limits(pf, ps, sd, f)


_NAMES = {"PF": "Probing error, form (PF)", "PS": "Probing error, size (PS)",
          "SD": "Sphere-spacing error (SD)", "F": "Flatness measurement error (F)"}


def acceptance_report(result, meta: dict, title: str = "Acceptance test (VDI/VDE 2634 part 2)"):
    from ..io.report import Report
    from .evaluate_plots import plot_acceptance

    verdict = "PASS" if result.passed else "FAIL"
    rep = Report(title, subtitle=f"{meta.get('rig', '')} - overall result: {verdict}", meta=meta)
    s = rep.section("Summary")
    rows = []
    for q, d in result.summary().items():
        rows.append([_NAMES[q], f"{d['value'] * 1e3:+.2f} µm" if q in ("PS", "SD")
                     else f"{d['value'] * 1e3:.2f} µm", f"{d['limit'] * 1e3:.2f} µm",
                     d["positions"], "PASS" if d["passed"] else "FAIL"])
    s.table(["quantity", "value (worst position)", "limit (MPE)", "positions", "result"], rows)
    vol, art = result.volume, result.artefacts
    s.kv({"measuring volume (mm)": " x ".join(f"{v:g}" for v in vol.size),
          "volume centre (mm)": ", ".join(f"{v:g}" for v in vol.center),
          "L0, volume diagonal (mm)": vol.L0,
          "sphere diameter (mm)": f"{art.sphere_diameter:g} ({art.sphere_diameter / vol.L0:.2f} L0)",
          "ball bar length (mm)": f"{art.ballbar_length:g} ({art.ballbar_length / vol.L0:.2f} L0)",
          "ball diameter (mm)": art.ballbar_diameter,
          "plane length (mm)": f"{art.plane_length:g} ({art.plane_length / vol.L0:.2f} L0)",
          "outlier allowance": "0.3 % of the points per fit"}, title="Test set-up")
    s.text("PF: range of radial deviations from the least-squares sphere (free radius). "
           "PS: measured minus calibrated diameter. SD: measured minus calibrated ball-centre "
           "distance. F: range of signed distances from the least-squares plane. Each is the "
           "worst value over its positions; limits are the system's maximum permissible errors.")
    for note in result.notes:
        s.text(f"Note: {note}")
    for q in result.quantities:
        sec = rep.section(_NAMES[q])
        rr = [r for r in result.rows if r.quantity == q]
        sec.table(["position", "pose (mm)", f"{q} (µm)", "limit (µm)", "points", "excluded",
                   "result"],
                  [[r.position, r.pose, r.value * 1e3, r.limit * 1e3, r.points, r.excluded,
                    "PASS" if r.passed else "FAIL"] for r in rr])
        sec.figure(plot_acceptance(result, q), f"{q} per position against its limit")
    return rep


def run(args: argparse.Namespace) -> int:
    from .twin_runs import TwinScanner, make_twin, perturbed_rig

    if not args.sim:
        raise ValueError("acceptance runs on the digital twin: pass --sim (real artefact "
                         "scans are evaluated with slgui.core.evaluate.acceptance)")
    prof = PROFILES[args.rig]
    report = Path(args.report) if args.report else None
    if report is not None and report.suffix.lower() not in (".html", ".htm"):
        raise ValueError(f"--report must end in .html, got {report.name}")
    if report is not None and not report.parent.exists():
        raise FileNotFoundError(f"output folder does not exist: {report.parent}")
    if args.spheres < 10:
        raise ValueError("VDI/VDE 2634-2 needs at least 10 sphere positions (--spheres)")
    kw = {"defocus": False} if args.rig == "micro" else {}
    twin = make_twin(args.rig, args.camera or prof["camera"], args.seed, **kw)
    rig = twin.rig
    if args.rig_file:
        from ..io.rigfile import load_rig

        rig = load_rig(args.rig_file)
    if args.miscalibrate:
        rig = perturbed_rig(rig, args.miscalibrate)
    scanner = TwinScanner(twin, args.preset, {}, rig)
    size, center = prof["volume"]
    vol = MeasuringVolume(size, center)
    art = prof["artefacts"]
    limits = _limits_arg(args.mpe) if args.mpe else prof["limits"]
    ms, mb, mp = twin_measurers(scanner, art, prof["plane_size"])
    tests = set(args.tests.split(","))
    unknown = tests - {"sphere", "ballbar", "plane"}
    if unknown:
        raise ValueError(f"--tests: unknown {sorted(unknown)} (use sphere,ballbar,plane)")

    def progress(what, i, n):
        print(f"  {what} {i}/{n}", flush=True)

    res = run_acceptance(vol, art, limits, ms if "sphere" in tests else None,
                         mb if "ballbar" in tests else None, mp if "plane" in tests else None,
                         n_spheres=args.spheres, progress=progress if args.verbose else None)
    for q, d in res.summary().items():
        unit = 1e3
        print(f"{_NAMES[q]}: {d['value'] * unit:+.2f} um (limit {d['limit'] * unit:.2f} um, "
              f"{d['positions']} positions) {'PASS' if d['passed'] else 'FAIL'}")
    print(f"overall: {'PASS' if res.passed else 'FAIL'} (L0 = {vol.L0:.4g} mm)")
    meta = {"rig": f"{args.rig} twin, camera {twin.rig.camera.width}x{twin.rig.camera.height}",
            "pattern preset": args.preset, "seed": args.seed,
            "calibration": args.rig_file or ("twin truth" if not args.miscalibrate
                                             else f"twin truth perturbed x{args.miscalibrate:g}")}
    if report is not None:
        rep = acceptance_report(res, meta)
        rep.write_html(report)
        pdf = report.with_suffix(".pdf")
        rep.write_pdf(pdf)
        print(f"wrote {report} and {pdf}")
    if args.json:
        atomic_write_text(args.json, json.dumps(res.to_dict(), indent=1, default=float) + "\n")
    return 0


def register(sub) -> None:
    from ..core.patterns import PRESETS

    p = sub.add_parser("acceptance", help="VDI/VDE 2634-2 acceptance test with report",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--sim", action="store_true", help="run on the digital twin")
    p.add_argument("--rig", choices=sorted(PROFILES), default="macro", help="twin profile")
    p.add_argument("--rig-file", help="reconstruct with this calibration instead of the truth")
    p.add_argument("--miscalibrate", type=float, default=0.0,
                   help="reconstruct with a perturbed calibration (error scale)")
    p.add_argument("--camera", help="twin camera WxH (default 640x480 / 512x512)")
    p.add_argument("--preset", default="multifreq", choices=sorted(PRESETS), help="patterns")
    p.add_argument("--seed", type=int, default=0, help="twin noise seed")
    p.add_argument("--spheres", type=int, default=10, help="sphere positions (>= 10)")
    p.add_argument("--tests", default="sphere,ballbar,plane", help="subset of the tests")
    p.add_argument("--mpe", help="limits PF,PS,SD,F in mm (default: the profile's spec)")
    p.add_argument("--report", help="HTML report to write (a PDF is written beside it)")
    p.add_argument("--json", help="write the results as JSON")
    p.add_argument("--verbose", action="store_true", help="print progress")
    p.set_defaults(func=run)
