"""Micro-scale commands (thesis ch. 5-6 and Appendix A).

``slgui fuse --stack DIR --out FUSED.png [--index-map MAP.png]``
    focus-stack fusion of the images in DIR (aligned first unless ``--no-align``).
``slgui calibrate-micro --sim --out RIG.json``
    the full stage-moved dot-grid calibration on the micro twin -> rig file.
``slgui micro-plane``, ``slgui micro-dots``, ``slgui micro-coin`` (``--sim``)
    the thesis 6.3 experiments: print the result table, save a plot PNG.

The twin adapter :class:`TwinStackSource` drives :class:`slgui.sim.TwinRig` through the
micro library's :class:`~slgui.core.micro.acquire.StackSource` contract.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

__all__ = ["register", "TwinStackSource", "load_stack_dir"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".pgm")


# --------------------------------------------------------------------------- twin adapter
class TwinStackSource:
    """:class:`StackSource` over the twin: stage moves the scene, focus drives follow.

    At every stage position both focus drives are first refocused on the stage plane
    (``twin.focus_for``), then stepped together through ``offsets``. ``position`` moves
    the part laterally (camera frame x, y in mm: the coin segments). ``world_pose``:
    the true pose (R, t) of the calibration grid at stage 0 (grid -> camera), passed on
    as ground truth of the world frame.
    """

    def __init__(self, twin, scene, world_pose=None):
        self.twin = twin
        self.scene = scene
        self.world_pose = world_pose
        self.camera_shape = tuple(twin.camera_shape)
        self.projector_shape = tuple(twin.projector_shape)
        self._moved = {}

    def _scene_at(self, position):
        key = (float(position[0]), float(position[1]))
        if key == (0.0, 0.0):
            return self.scene
        if key not in self._moved:
            self._moved[key] = self.scene.moved(t=(key[0], key[1], 0.0))
        return self._moved[key]

    def capture_stack(self, ps, stage_z, offsets, position=(0.0, 0.0)):
        from ..core.micro.acquire import FocusStack

        scene = self._scene_at(position)
        view = self.twin.view(scene, float(stage_z))
        fc, fp = self.twin.focus_for(float(stage_z))
        offs = np.asarray(offsets, np.float64).ravel()
        levels = tuple(self.twin.capture_set(view, ps, focus=fc + o, proj_focus=fp + o) for o in offs)
        truth = {"points": view.points, "valid": view.valid,
                 "offset": np.array([position[0], position[1], 0.0]) + self.twin.stage_offset(stage_z)}
        if self.world_pose is not None:
            truth["world_pose"] = self.world_pose
        if "features" in view.scene.truth_keys:
            truth["features"] = np.asarray(view.scene.truth("features"))
        return FocusStack(stage_z=float(stage_z), offsets=offs, levels=levels,
                          position=tuple(position), truth=truth)


# --------------------------------------------------------------------------- fuse
def load_stack_dir(folder, pattern: str = "*") -> tuple[list[str], list[np.ndarray]]:
    """Images of a stack folder matching ``pattern`` in name order (colour kept); errors
    name the problem."""
    import cv2

    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"stack folder not found: {folder}")
    files = sorted(p for p in folder.glob(pattern) if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
    if len(files) < 2:
        raise ValueError(f"focus stack in {folder} needs at least 2 images, found {len(files)}")
    imgs = []
    for p in files:
        data = np.fromfile(p, dtype=np.uint8)
        img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
        if img is None:
            raise ValueError(f"image unreadable or corrupt: {p}")
        if img.ndim == 3 and img.shape[2] == 4:
            img = img[..., :3]
        imgs.append(img)
    shapes = {(im.shape[1], im.shape[0]) for im in imgs}
    if len(shapes) > 1:
        raise ValueError(f"focus stack images have mixed sizes: {sorted(shapes)}")
    kinds = {(im.ndim, im.dtype.str) for im in imgs}
    if len(kinds) > 1:
        raise ValueError("focus stack mixes grey/colour or 8/16-bit images")
    return [p.name for p in files], imgs


def _cmd_fuse(args) -> int:
    from ..core.focus import align_stack, depth_from_focus, fuse_pyramid, select_focus
    from ..io.images import write_image

    out = Path(args.out)
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise ValueError(f"output must be an image file ({', '.join(IMAGE_SUFFIXES)}), got {out.name}")
    if not out.parent.exists():
        raise FileNotFoundError(f"output folder does not exist: {out.parent}")
    names, imgs = load_stack_dir(args.stack, args.glob)
    stack = np.stack(imgs)
    valid = None
    if not args.no_align:
        al = align_stack(stack, motion=args.motion, photometric=True)
        stack, valid = al.images, al.valid
    if args.method == "pyramid":
        fused, _ = fuse_pyramid(stack, n_levels=args.levels, window=args.window)
    else:
        sel = select_focus(stack, window=args.window, valid=valid)
        fused = sel.fuse(stack)
    write_image(out, fused)
    print(f"fused {len(names)} slices ({names[0]} .. {names[-1]}) -> {out}")
    if args.index_map:
        dm = depth_from_focus(stack, window=args.window, valid=valid)
        k = len(names)
        scale = (65535.0 if Path(args.index_map).suffix.lower() in (".png", ".tif", ".tiff")
                 else 255.0) / max(k - 1, 1)
        dtype = np.uint16 if scale * (k - 1) > 255 else np.uint8
        m = np.clip(np.rint(dm.index * scale), 0, np.iinfo(dtype).max).astype(dtype)
        write_image(args.index_map, m)
        print(f"depth-from-focus index map (0..{k - 1} scaled by {scale:g}) -> {args.index_map}")
    return 0


# --------------------------------------------------------------------------- twin set-up
def _twin(args):
    from ..sim import TwinRig

    kw = {}
    if getattr(args, "no_noise", False):
        kw["noise"] = False
    if getattr(args, "jitter", 0.0):
        kw["jitter_px"] = float(args.jitter)
    if getattr(args, "focus_tilt", 0.0):
        kw["camera_focus_tilt"] = (0.0, float(args.focus_tilt))
    return TwinRig.micro(camera=args.camera, projector=getattr(args, "projector", None),
                         seed=args.seed, **kw)


def _specs(twin):
    from ..core.micro import DeviceSpec

    mic = twin.rig.extra.get("microscope", {})
    cam_px = mic.get("camera", {}).get("pixel_mm", 0.0055)
    prj_px = mic.get("projector", {}).get("pixel_mm", 0.0108)
    f_m_c = mic.get("camera", {}).get("f_m", 10.0)
    f_m_p = mic.get("projector", {}).get("f_m", 10.0)
    h, w = twin.camera_shape
    # reduced-resolution twins keep the optics: the pixel footprint grows
    full_w = 2048
    cam_px = cam_px * full_w / w
    ph, pw = twin.projector_shape
    prj_px = prj_px * 1024 / pw
    return DeviceSpec(w, h, cam_px, f_m_c), DeviceSpec(pw, ph, prj_px, f_m_p)


def _common_twin_args(p):
    p.add_argument("--sim", action="store_true", required=True,
                   help="run on the micro digital twin (the only source so far)")
    p.add_argument("--camera", default="256x256", help="twin camera resolution, same optics "
                   "(default 256x256 for speed; the thesis camera is 2048x2048)")
    p.add_argument("--projector", default=None, help="twin DMD resolution (default 1024x768)")
    p.add_argument("--levels", type=int, default=5, help="focus levels per position (thesis: 28)")
    p.add_argument("--focus-step", type=float, default=0.004, help="focus step, mm (default 0.004)")
    p.add_argument("--focus-tilt", type=float, default=2.0,
                   help="camera focal-plane tilt, deg (the plane is never all in focus; default 2)")
    p.add_argument("--jitter", type=float, default=0.0, help="vibration jitter, projector px")
    p.add_argument("--no-noise", action="store_true", help="noise-free twin")
    p.add_argument("--preset", default="multifreq-xy", help="pattern set (needs u and v)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--grid-tolerance", type=float, default=0.0,
                   help="dot position error of the twin's grid, mm (Edmund spec: 0.001)")


def _grid(args):
    from ..sim import scenes

    tol = float(getattr(args, "grid_tolerance", 0.0) or 0.0)
    if tol < 0:
        raise ValueError(f"grid tolerance must be >= 0 mm, got {tol}")
    return scenes.make("dot-grid", micro=True, tolerance=tol)


def _pattern_set(name, twin):
    from ..core.patterns import make_preset

    ph, pw = twin.projector_shape
    return make_preset(name, pw, ph)


def _decode_options(twin):
    from ..core.decode import DecodeOptions

    return DecodeOptions(sensor_bits=int(twin.sensor.bit_depth))


def _calibrate_twin(args, twin, out=None):
    from ..core.micro import calibrate_micro, collect_reference, focus_offsets, stage_positions

    ps = _pattern_set(args.preset, twin)
    src = TwinStackSource(twin, _grid(args))
    stages = stage_positions(args.positions, args.stage_step)
    offs = focus_offsets(args.levels, args.focus_step)

    out = sys.stdout if out is None else out

    def progress(k, n, det):
        print(f"  plane {k + 1}/{n}: {det.n} dots"
              f"{' (bias corrected, max %.3f px)' % det.max_bias if det.bias_corrected else ''}",
              file=out, flush=True)

    vol = collect_reference(src, ps, stages, offs, max_dots=args.max_dots,
                            options=_decode_options(twin), progress=progress)
    cam, prj = _specs(twin)
    cal = calibrate_micro(vol.table, cam, prj)
    return cal, vol


def _cmd_calibrate(args) -> int:
    from ..io.rigfile import save_rig

    out = Path(args.out)
    if not out.parent.exists():
        raise FileNotFoundError(f"output folder does not exist: {out.parent}")
    twin = _twin(args)
    print(f"micro twin {twin.camera_shape[1]}x{twin.camera_shape[0]}, {args.positions} stage "
          f"positions x {args.levels} focus levels, preset {args.preset}")
    cal, vol = _calibrate_twin(args, twin)
    print(cal.summary())
    rig = cal.rig()
    save_rig(rig, out, name="micro-twin")
    print(f"rig file -> {out}")
    return 0


# --------------------------------------------------------------------------- register
def register(subparsers) -> None:
    p = subparsers.add_parser("fuse", help="fuse a focus stack into one all-in-focus image",
                              description="Focus-stack fusion (thesis Appendix A): align the "
                              "slices (ECC), select per pixel/band the sharpest, blend.")
    p.add_argument("--stack", required=True, help="folder of the slice images (name order)")
    p.add_argument("--glob", default="*", help="only the files matching this pattern, e.g. 'pcb_*.jpg'")
    p.add_argument("--out", required=True, help="fused image (.png, .tif, .jpg)")
    p.add_argument("--index-map", help="also write the depth-from-focus slice index map "
                   "(sub-slice index scaled to the full 8/16-bit range of the file)")
    p.add_argument("--method", choices=("pyramid", "pixel"), default="pyramid",
                   help="pyramid (per band, default) or pixel (per pixel, thesis selection)")
    p.add_argument("--window", type=int, default=9, help="focus-measure window (odd px)")
    p.add_argument("--levels", type=int, default=5, help="pyramid levels")
    p.add_argument("--motion", default="affine",
                   choices=("translation", "scale", "euclidean", "affine", "homography"))
    p.add_argument("--no-align", action="store_true", help="slices are already aligned")
    p.set_defaults(func=_cmd_fuse)

    p = subparsers.add_parser("calibrate-micro", help="stage-moved dot-grid calibration of "
                              "the micro system (thesis 6.2)")
    _common_twin_args(p)
    p.add_argument("--out", required=True, help="rig file to write (.json)")
    p.add_argument("--positions", type=int, default=20, help="stage positions (thesis: 20)")
    p.add_argument("--stage-step", type=float, default=0.01, help="stage step, mm (thesis: 0.01)")
    p.add_argument("--max-dots", type=int, default=30, help="dots per plane (thesis: 30)")
    p.set_defaults(func=_cmd_calibrate)

    _register_experiments(subparsers)


# --------------------------------------------------------------------------- experiments
def _save_plot(fig, path) -> None:
    from ..io.report import save_figure_png

    save_figure_png(fig, path, dpi=110)


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _plot_plane(tab, path) -> None:
    plt = _figure()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    s = tab.column("stage_mm")
    ax.plot(s, tab.column("rms_z_um"), "o-", label="RMS z error")
    ax.plot(s, tab.column("std_z_um"), "s--", label="std z error")
    ax.set_xlabel("stage position (mm)")
    ax.set_ylabel("z error (um)")
    ax.set_title(f"flat plane, z error (twin); mean RMS {tab.summary['mean_rms_z_um']:.3f} um "
                 f"(thesis hw: {tab.summary['thesis_mean_rms_z_um']} um)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    _save_plot(fig, path)
    plt.close(fig)


def _plot_dots(tab, path) -> None:
    plt = _figure()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    s = tab.column("stage_mm")
    ax.plot(s, tab.column("rms_x_um"), "o-", label="RMS x")
    ax.plot(s, tab.column("rms_y_um"), "s-", label="RMS y")
    ax.plot(s, tab.column("std_x_um"), "o:", label="std x")
    ax.plot(s, tab.column("std_y_um"), "s:", label="std y")
    ax.set_xlabel("stage position (mm)")
    ax.set_ylabel("dot-centre error (um)")
    ax.set_title(f"dot grid x/y error (twin); thesis hw: y RMS {tab.summary['thesis_rms_y_um']} um",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    _save_plot(fig, path)
    plt.close(fig)


def _plot_coin(tab, path) -> None:
    plt = _figure()
    W = tab.extras["world"]
    step = max(1, len(W) // 60000)
    P = W[::step]
    fig, ax = plt.subplots(figsize=(5.2, 6.4))
    sc = ax.scatter(P[:, 0], P[:, 1], c=P[:, 2] * 1e3, s=0.5, cmap="viridis", rasterized=True)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm, world)")
    ax.set_ylabel("y (mm, world)")
    ax.set_title(f"coin relief, {len(tab.rows)} segments merged ({len(W)} points)", fontsize=9)
    fig.colorbar(sc, ax=ax, label="z (um)")
    _save_plot(fig, path)
    plt.close(fig)


def _experiment_rig(args, twin):
    from ..io.rigfile import load_rig

    if args.rig:
        rig = load_rig(args.rig)
        if "microscope" not in rig.extra or "camera" not in rig.extra["microscope"] \
                or "R" not in rig.extra["microscope"]["camera"]:
            raise ValueError(f"{args.rig}: not a micro calibration (run 'slgui calibrate-micro')")
        if rig.camera.shape != twin.camera_shape:
            raise ValueError(f"{args.rig}: camera is {rig.camera.width}x{rig.camera.height}, the twin "
                             f"{twin.camera_shape[1]}x{twin.camera_shape[0]} (use the same --camera)")
        return rig
    print("no --rig given: calibrating the twin first (thesis 6.2)")
    cal, _ = _calibrate_twin(args, twin)
    print(cal.summary())
    return cal.rig()


def _check_plot_path(path) -> Path:
    p = Path(path)
    if p.suffix.lower() != ".png":
        raise ValueError(f"plot must be a .png file, got {p.name}")
    if not p.parent.exists():
        raise FileNotFoundError(f"output folder does not exist: {p.parent}")
    return p


def _cmd_plane(args) -> int:
    from ..core.micro import focus_offsets, stage_positions
    from ..core.micro.experiments import plane_experiment

    plot = _check_plot_path(args.plot)
    twin = _twin(args)
    rig = _experiment_rig(args, twin)
    src = TwinStackSource(twin, _grid(args))
    ps = _pattern_set(args.measure_preset, twin)
    tab = plane_experiment(src, rig, ps, stage_positions(args.steps, args.step),
                           focus_offsets(args.levels, args.focus_step), _decode_options(twin))
    print(tab.format())
    _plot_plane(tab, plot)
    print(f"plot -> {plot}")
    return 0


def _cmd_dots(args) -> int:
    from ..core.micro import focus_offsets, stage_positions
    from ..core.micro.experiments import dot_xy_experiment

    plot = _check_plot_path(args.plot)
    twin = _twin(args)
    rig = _experiment_rig(args, twin)
    src = TwinStackSource(twin, _grid(args))
    ps = _pattern_set(args.preset, twin)
    tab = dot_xy_experiment(src, rig, ps, stage_positions(args.steps, args.step),
                            focus_offsets(args.levels, args.focus_step), _decode_options(twin))
    print(tab.format())
    _plot_dots(tab, plot)
    print(f"plot -> {plot}")
    return 0


def _cmd_coin(args) -> int:
    from ..core.micro import focus_offsets
    from ..core.micro.experiments import coin_experiment
    from ..sim import scenes

    plot = _check_plot_path(args.plot)
    if args.ply and not Path(args.ply).parent.exists():
        raise FileNotFoundError(f"output folder does not exist: {Path(args.ply).parent}")
    twin = _twin(args)
    rig = _experiment_rig(args, twin)
    grid = _grid(args)
    src = TwinStackSource(twin, scenes.make("coin", micro=True), world_pose=grid.truth("board_pose"))
    ps = _pattern_set(args.measure_preset, twin)
    tab = coin_experiment(src, rig, ps, offsets=focus_offsets(args.levels, args.focus_step),
                          options=_decode_options(twin), nominal_error=args.nominal_error)
    print(tab.format())
    _plot_coin(tab, plot)
    print(f"plot -> {plot}")
    if args.ply:
        from ..io.pointcloud import write_ply

        write_ply(args.ply, tab.extras["merged"])
        print(f"merged cloud -> {args.ply}")
    return 0


def _register_experiments(subparsers) -> None:
    def common(p, needs_xy=False):
        _common_twin_args(p)
        p.add_argument("--rig", help="micro rig file from 'slgui calibrate-micro' (same --camera); "
                       "default: calibrate the twin first")
        p.add_argument("--plot", required=True, help="plot PNG to write")
        p.add_argument("--positions", type=int, default=20, help="calibration stage positions")
        p.add_argument("--stage-step", type=float, default=0.01, help="calibration stage step, mm")
        p.add_argument("--max-dots", type=int, default=30, help="calibration dots per plane")
        if not needs_xy:
            p.add_argument("--measure-preset", default="multifreq", help="measurement pattern set")

    p = subparsers.add_parser("micro-plane", help="thesis 6.3.1: flat plane moved in z, z RMS/std")
    common(p)
    p.add_argument("--steps", type=int, default=21, help="plane positions (0 .. 0.2 mm: 21)")
    p.add_argument("--step", type=float, default=0.01, help="plane step, mm")
    p.set_defaults(func=_cmd_plane)

    p = subparsers.add_parser("micro-dots", help="thesis 6.3.1: dot grid moved in z, x/y RMS")
    common(p, needs_xy=True)
    p.add_argument("--steps", type=int, default=21, help="grid positions (0 .. 0.2 mm: 21)")
    p.add_argument("--step", type=float, default=0.01, help="grid step, mm")
    p.set_defaults(func=_cmd_dots)

    p = subparsers.add_parser("micro-coin", help="thesis 6.3.2: coin relief in 3 segments, merged")
    common(p)
    p.add_argument("--nominal-error", type=float, default=0.03,
                   help="error (mm) of the part moves told to the registration")
    p.add_argument("--ply", help="also write the merged point cloud (.ply)")
    p.set_defaults(func=_cmd_coin)
