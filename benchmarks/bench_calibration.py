"""Projector-camera calibration solve time (corner detection excluded).

Board corners of ``--poses`` (default 20) poses of an 11x8, 7 mm chessboard are projected
exactly through the macro twin's true rig (640x480 camera, 1024x768 DLP projector) and
perturbed by ``--noise`` px; then, median of ``--repeat`` runs, in this process:

* the full solve (``calibrate_rig``: Zhang for the camera and for the projector as an
  inverse camera, stereo start, joint bundle adjustment with the sparse Jacobian) -
  target <= 5 s for 20 poses;
* the joint bundle adjustment alone, sparse Jacobian (``jac_sparsity``), and the same
  problem with dense finite differences as the baseline (ratio);
* errors of the result against the true rig.

    .venv/bin/python benchmarks/bench_calibration.py [--poses 20] [--repeat 3] [--noise 0.05]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from slgui.core.calibration import LensModel, PoseData, calibrate_rig  # noqa: E402
from slgui.core.calibration.bundle import Observations, bundle_adjust, rodrigues  # noqa: E402
from slgui.core.calibration.stereo import mean_extrinsics  # noqa: E402
from slgui.core.rig import rotation_angle_deg  # noqa: E402
from slgui.sim import TwinRig, scenes  # noqa: E402


def make_poses(rig, n, noise, seed=1):
    board = scenes.checkerboard(11, 8, square=7.0)
    obj = np.asarray(board.truth("object_points"), float)
    rng = np.random.default_rng(seed)
    out = []
    for R, t in scenes.board_poses(board, n=4 * n, seed=seed, lateral=10, depth_range=60,
                                   max_tilt_deg=45):
        X = obj @ R.T + t
        c = rig.camera.project(X)
        p = rig.projector.project(rig.to_projector(X))
        if not (np.all((c > 5) & (c < [634, 474])) and np.all((p > 5) & (p < [1018, 762]))):
            continue
        out.append(PoseData(f"p{len(out)}", obj, c + rng.normal(0, noise, c.shape),
                            p + rng.normal(0, noise, p.shape)))
        if len(out) == n:
            break
    return out


def timed(fn, repeat):
    ts, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--noise", type=float, default=0.05)
    a = ap.parse_args(argv)
    rig = TwinRig.macro(camera="640x480").rig
    poses = make_poses(rig, a.poses, a.noise)
    n_pts = sum(len(p.obj) for p in poses)
    print(f"{len(poses)} poses, {n_pts} corners per device, noise {a.noise} px")

    t_full, rc = timed(lambda: calibrate_rig(poses, (640, 480), (1024, 768)), a.repeat)
    ba = rc.bundle
    print(f"full solve (Zhang x2 + stereo + joint BA): median {t_full:.3f} s "
          f"(target <= 5 s: {'ok' if t_full <= 5 else 'MISSED'})")

    # the joint refinement alone, from the same start, sparse vs dense Jacobian
    cam0, prj0 = rc.camera_alone, rc.projector_alone
    pidx = rc.projector_pose_index
    Rc = rodrigues(cam0.rvecs[pidx])
    Rp = rodrigues(prj0.rvecs)
    Rrel = Rp @ np.transpose(Rc, (0, 2, 1))
    Trel = prj0.tvecs - np.einsum("nij,nj->ni", Rrel, cam0.tvecs[pidx])

    R0, T0 = mean_extrinsics(Rrel, Trel)
    cam_obs = Observations(np.concatenate([np.full(len(p.obj), i) for i, p in enumerate(poses)]),
                           np.concatenate([p.obj for p in poses]),
                           np.concatenate([p.camera for p in poses]))
    proj_obs = Observations(cam_obs.pose, cam_obs.obj, np.concatenate([p.projector for p in poses]))

    def ba_run(sparse):
        return bundle_adjust(cam0.lens, prj0.lens, R0, T0, cam0.rvecs, cam0.tvecs, cam_obs,
                             proj_obs, LensModel(), LensModel(), sparse=sparse)

    t_sp, r_sp = timed(lambda: ba_run(True), a.repeat)
    t_de, r_de = timed(lambda: ba_run(False), max(1, a.repeat // 2))
    n_par = 2 * 9 + 6 + 6 * len(poses)
    print(f"joint BA alone ({n_par} unknowns, {2 * 2 * n_pts} residuals): sparse "
          f"{t_sp:.3f} s ({r_sp.n_iterations} evaluations), dense baseline {t_de:.3f} s "
          f"({r_de.n_iterations}); dense / sparse = {t_de / t_sp:.1f}x")
    print(f"same optimum: stereo RMS sparse {r_sp.stereo_rms:.6f} vs dense {r_de.stereo_rms:.6f} px")
    df = lambda g, r: 100 * max(abs(g.fx / r.fx - 1), abs(g.fy / r.fy - 1))   # noqa: E731
    dp = lambda g, r: max(abs(g.cx - r.cx), abs(g.cy - r.cy))                 # noqa: E731
    print(f"vs truth: camera focal {df(ba.camera, rig.camera):.4f} %, pp {dp(ba.camera, rig.camera):.2f} px; "
          f"projector focal {df(ba.projector, rig.projector):.4f} %, pp "
          f"{dp(ba.projector, rig.projector):.2f} px; R {rotation_angle_deg(ba.R, rig.R):.4f} deg; "
          f"T {np.abs(ba.T - rig.T).max():.4f} mm; RMS camera {ba.camera_rms:.4f}, "
          f"projector {ba.projector_rms:.4f} px")
    return 0


if __name__ == "__main__":
    sys.exit(main())
