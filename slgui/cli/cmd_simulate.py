"""``slgui simulate``: render the twin's camera frames of a pattern set for a given rig."""
from __future__ import annotations

import argparse

import cv2

from ..io.atomic import atomic_dir
from ..io.patternset import frame_files, load_pattern_set
from ..io.rigfile import load_rig


def register(sub) -> None:
    from ..sim.scenes import NAMES

    p = sub.add_parser("simulate", help="render camera frames of a pattern set on the twin",
                       description="Render what the camera of RIG.json sees when the pattern set "
                                   "is projected on a twin scene; frames are named like the "
                                   "pattern images, ready for 'slgui decode'.")
    p.add_argument("--rig", required=True, help="rig calibration JSON (the twin's true rig)")
    p.add_argument("--patterns", required=True, help="pattern folder (with manifest.json)")
    p.add_argument("--scene", required=True, choices=NAMES, help="part or target to render")
    p.add_argument("--out", required=True, help="output folder for the frames (new or empty)")
    p.add_argument("--profile", default="macro", choices=("macro", "micro"),
                   help="optics/sensor model and scene placement (default macro)")
    p.add_argument("--standoff", type=float, help="scene distance from the camera, mm")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..sim import TwinRig, scenes

    rig = load_rig(args.rig)
    ps = load_pattern_set(args.patterns)
    if (ps.width, ps.height) != (rig.projector.width, rig.projector.height):
        raise ValueError(f"pattern set is for a {ps.width}x{ps.height} projector but the rig "
                         f"projector is {rig.projector.width}x{rig.projector.height}")
    base = TwinRig.macro if args.profile == "macro" else TwinRig.micro
    twin = _twin_for(base, rig, args.seed)
    scene = scenes.make(args.scene, micro=args.profile == "micro", standoff=args.standoff)
    view = twin.view(scene)
    if not view.valid.any():
        raise ValueError(f"the rig's camera does not see the {args.scene} scene; set --standoff")
    frames = twin.capture_set(view, ps)
    files = frame_files(args.patterns)
    with atomic_dir(args.out) as tmp:
        for name, img in frames.items():
            fn = files[name].rsplit(".", 1)[0] + ".png"
            ok, buf = cv2.imencode(".png", img)
            if not ok:
                raise ValueError(f"cannot encode frame {name}")
            (tmp / fn).write_bytes(buf.tobytes())
    print(f"rendered {len(frames)} frames ({rig.camera.width}x{rig.camera.height}, "
          f"{view.valid.mean() * 100:.0f} % of pixels on the scene) to {args.out}")
    return 0


def _twin_for(base, rig, seed):
    """A twin with the optics/sensor model of a profile and ``rig`` as its true geometry
    (focus models keep the profile's working distances)."""
    twin = base(camera=(rig.camera.width, rig.camera.height),
                projector=(rig.projector.width, rig.projector.height), seed=seed)
    return twin.with_(rig=rig)
