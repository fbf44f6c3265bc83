"""``slgui scan --sim``: full scan of a known part on the digital twin, with its accuracy."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..core.accuracy import point_accuracy
from ..core.patterns import PRESETS, make_preset
from ..core.decode import DecodeOptions
from ..core.pipeline import ReconstructOptions, reconstruct
from ..io.export import EXPORT_SUFFIXES, export_scan


def register(sub) -> None:
    from ..sim.scenes import NAMES

    p = sub.add_parser("scan", help="scan a part (on the digital twin with --sim)",
                       description="Project a pattern set on the twin's scene, decode and "
                                   "triangulate it, and print the accuracy against the exact "
                                   "ground truth (RMS, coverage).")
    p.add_argument("--sim", action="store_true", required=True,
                   help="use the digital twin (the only rig the command line drives)")
    p.add_argument("--scene", default="step-block", choices=NAMES, help="part to scan (default step-block)")
    p.add_argument("--profile", default="macro", choices=("macro", "micro"), help="twin rig (default macro)")
    p.add_argument("--camera", default=None,
                   help="camera: 640x480 (default) or 2048x2048 on the macro rig, or WxH to rescale")
    p.add_argument("--preset", default="multifreq", choices=sorted(PRESETS), help="pattern preset")
    p.add_argument("--seed", type=int, default=0, help="noise seed (reproducible)")
    p.add_argument("--out", help="write the cloud (.ply) or mesh (.stl)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..sim import TwinRig, scenes

    if args.out and Path(args.out).suffix.lower() not in EXPORT_SUFFIXES:
        raise ValueError(f"--out must end in .ply or .stl, got {Path(args.out).name}")
    if args.profile == "macro":
        twin = TwinRig.macro(camera=args.camera or "640x480", seed=args.seed)
    else:
        twin = TwinRig.micro(camera=args.camera or (512, 512), seed=args.seed)
    scene = scenes.make(args.scene, micro=args.profile == "micro")
    view = twin.view(scene)
    ps = make_preset(args.preset, *twin.rig.projector.shape[::-1])
    frames = twin.capture_set(view, ps)
    res = reconstruct(twin.rig, ps, frames,
                      ReconstructOptions(decode=DecodeOptions(sensor_bits=twin.sensor.bit_depth)))
    acc = point_accuracy(res.points, res.valid, view.points, view.valid)
    print(f"twin {args.profile} {twin.rig.camera.width}x{twin.rig.camera.height}, scene "
          f"{args.scene}, preset {ps.preset}: {acc.line()}")
    if args.out:
        counts = export_scan(args.out, res.points, res.valid, res.texture, res.corr.quality,
                             res.corr.sensor_max)
        kind = f"{counts['triangles']} triangles" if counts["triangles"] else f"{counts['points']} points"
        print(f"wrote {kind} to {args.out}")
    return 0
