"""``slgui patterns``: write a self-describing pattern set (images + manifest)."""
from __future__ import annotations

import argparse

from ..core.patterns import PRESETS, make_preset
from ..io.lutfile import load_lut
from ..io.patternset import write_pattern_set


def register(sub) -> None:
    p = sub.add_parser("patterns", help="write a pattern set (images + manifest.json)",
                       description="Write the frames of a pattern preset for a W x H projector "
                                   "into a new folder, with a manifest from which decoding needs "
                                   "nothing else.")
    p.add_argument("--out", required=True, help="output folder (must not exist or be empty)")
    p.add_argument("--width", type=int, default=1024, help="projector width in pixels (default 1024)")
    p.add_argument("--height", type=int, default=768, help="projector height in pixels (default 768)")
    p.add_argument("--preset", default="multifreq", choices=sorted(PRESETS),
                   help="pattern preset (default multifreq: 4-step 1-8-64 fringes)")
    p.add_argument("--steps", type=int, help="phase steps N >= 3 (presets with phase sets)")
    p.add_argument("--angle", type=float, help="fringe angle in degrees for single-axis presets")
    p.add_argument("--lut", help="intensity LUT file (JSON) to pre-distort phase frames")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.width <= 0 or args.height <= 0:
        raise ValueError(f"projector size must be positive, got {args.width}x{args.height}")
    params = {}
    if args.steps is not None:
        if args.preset == "graycode":
            raise ValueError("the graycode preset has no phase steps")
        params["steps"] = args.steps
    if args.angle is not None:
        if args.preset in ("graycode", "thesis-xy", "multifreq-xy"):
            raise ValueError(f"--angle applies to single-axis presets, not {args.preset}")
        params["angle_deg"] = args.angle
    ps = make_preset(args.preset, args.width, args.height, **params)
    if args.lut:
        lut, _meta = load_lut(args.lut)
        if lut.bit_depth != ps.bit_depth:
            raise ValueError(f"LUT {args.lut} is for {lut.bit_depth}-bit patterns, the set is {ps.bit_depth}-bit")
        ps = ps.with_lut(lut.to_dict())
    write_pattern_set(ps, args.out)
    print(f"wrote {len(ps.frames)} frames of preset {ps.preset} ({ps.description}) for a "
          f"{ps.width}x{ps.height} projector to {args.out}")
    return 0
