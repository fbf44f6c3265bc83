"""``slgui decode``: captured frames + pattern manifest + rig -> point cloud (PLY/STL)."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..core.decode import DecodeOptions
from ..core.pipeline import ReconstructOptions, reconstruct
from ..io.export import EXPORT_SUFFIXES, export_scan
from ..io.patternset import frame_files, load_frames, load_pattern_set
from ..io.rigfile import load_rig


def register(sub) -> None:
    p = sub.add_parser("decode", help="decode captured frames into a point cloud",
                       description="Decode camera frames (named exactly like the pattern images) "
                                   "with the pattern manifest and the rig calibration; write the "
                                   "point cloud in mm in the camera frame.")
    p.add_argument("--rig", required=True, help="rig calibration JSON")
    p.add_argument("--patterns", required=True, help="pattern folder (with manifest.json)")
    p.add_argument("--frames", required=True, help="folder of captured frames")
    p.add_argument("--out", required=True, help="output .ply (points) or .stl (mesh)")
    p.add_argument("--sensor-bits", type=int, help="camera bit depth when frames are 16-bit containers")
    p.add_argument("--method", choices=("plane", "rays"), default="plane",
                   help="triangulate with one projector coordinate (plane) or both (rays)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.suffix.lower() not in EXPORT_SUFFIXES:
        raise ValueError(f"--out must end in .ply or .stl, got {out.name}")
    rig = load_rig(args.rig)
    ps = load_pattern_set(args.patterns)
    frames = load_frames(args.frames, ps, files=frame_files(args.patterns))
    opts = ReconstructOptions(decode=DecodeOptions(sensor_bits=args.sensor_bits), method=args.method)
    res = reconstruct(rig, ps, frames, opts)
    counts = export_scan(out, res.points, res.valid, res.texture, res.corr.quality,
                         res.corr.sensor_max)
    print(f"{counts['points']} points, coverage {100 * res.coverage:.1f} % of "
          f"{res.valid.size} pixels -> {out}")
    return 0
