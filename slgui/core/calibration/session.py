"""Calibration session: add board poses one at a time, inspect them, solve, drop, re-solve.

Both ``slgui calibrate`` and the GUI wizard drive calibration through this object::

    s = CalibrationSession(BoardSpec.parse("checker:9x7:15"), pattern_set=ps)
    rec = s.add_pose(frames, name="pose_01")     # detect board, decode, projector corners
    rec.camera_points, rec.projector_points, rec.warnings, s.coverage()
    result = s.solve()                           # camera, projector, stereo + joint BA
    result.rig, result.camera_rms, result.per_view
    s.set_enabled("pose_01", False); result = s.solve()

A pose is the board captured under the whole pattern set: the board is found in the
white frame (or the decoded mean image) and its corners get projector coordinates from
the decoded maps (:mod:`slgui.core.calibration.projector`). Camera-only views (no
patterns) and externally decoded poses can be added too.
"""
from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.spatial import cKDTree

from ..lens import Lens
from ..patterns.spec import PatternSet
from ..rig import Rig
from .boards import BoardSpec
from .camera import DeviceCalibration, calibrate_device
from .closed_form import max_tilt_difference_deg, plane_homographies
from .coverage import Coverage, coverage, hull_fraction
from .detect import BoardNotFoundError, Detection, detect_board
from .model import LensModel
from .projector import CORNER_METHODS, ProjectorPoints, patch_half_size, projector_points
from .stereo import PoseData, RigCalibration, calibrate_rig

__all__ = ["CalibrationOptions", "PoseRecord", "SessionResult", "CalibrationSession",
           "BOARD_SOURCES"]

BOARD_SOURCES = ("auto", "white", "mean")


@dataclass(frozen=True)
class CalibrationOptions:
    camera_model: LensModel = LensModel()
    projector_model: LensModel = LensModel()
    corner_method: str = "homography"        # projector corners: homography | direct
    patch_half_size: int | None = None       # local homography patch (default: from spacing)
    min_patch_fraction: float = 0.2          # decoded share of a patch a corner needs
    board_source: str = "auto"               # auto | white | mean
    loss: str = "soft_l1"                    # robust loss of the joint refinement
    loss_scale_px: float = 1.0
    min_projector_points: int = 6            # per pose, to constrain the projector
    subpix_max_half: int = 11                # cornerSubPix half-window cap; 0 = none
    subpix_blur_px: float = 0.0              # refine corners on a smoothed image (sigma)
    coverage_grid: tuple[int, int] = (8, 6)
    decode_options: object = None            # slgui.core.decode.DecodeOptions

    def __post_init__(self):
        if self.corner_method not in CORNER_METHODS:
            raise ValueError(f"unknown projector-corner method {self.corner_method!r}; "
                             f"choose from {', '.join(CORNER_METHODS)}")
        if self.board_source not in BOARD_SOURCES:
            raise ValueError(f"board source must be one of {', '.join(BOARD_SOURCES)}")
        if not 0 < self.min_patch_fraction <= 1:
            raise ValueError("min_patch_fraction must be within (0, 1]")

    def to_dict(self) -> dict:
        return {"camera_model": self.camera_model.to_dict(),
                "projector_model": self.projector_model.to_dict(),
                "corner_method": self.corner_method, "patch_half_size": self.patch_half_size,
                "board_source": self.board_source, "subpix_max_half": self.subpix_max_half,
                "subpix_blur_px": self.subpix_blur_px, "loss": self.loss,
                "loss_scale_px": self.loss_scale_px}


@dataclass(eq=False)
class PoseRecord:
    """One pose and its live figures (errors filled in by :meth:`CalibrationSession.solve`)."""

    name: str
    detection: Detection
    projector: ProjectorPoints | None
    board_source: str
    enabled: bool = True
    warnings: list[str] = field(default_factory=list)
    camera_hull_fraction: float = 0.0
    projector_hull_fraction: float = 0.0
    camera_plane_rms: float = float("nan")      # homography fit of the corners, px
    projector_plane_rms: float = float("nan")
    camera_rms: float = float("nan")            # after solve
    projector_rms: float = float("nan")
    outlier: bool = False

    @property
    def camera_points(self) -> np.ndarray:
        return self.detection.points

    @property
    def projector_points(self) -> np.ndarray | None:
        return None if self.projector is None else self.projector.points

    @property
    def n_camera(self) -> int:
        return self.detection.n

    @property
    def n_projector(self) -> int:
        return 0 if self.projector is None else self.projector.n_ok

    def pose_data(self) -> PoseData:
        return PoseData(self.name, self.detection.object_points, self.detection.points,
                        None if self.projector is None else self.projector.points)

    def summary(self) -> dict:
        d = {"name": self.name, "enabled": self.enabled, "board_source": self.board_source,
             "camera_points": self.n_camera, "projector_points": self.n_projector,
             "camera_hull_fraction": round(self.camera_hull_fraction, 4),
             "projector_hull_fraction": round(self.projector_hull_fraction, 4),
             "camera_plane_rms_px": _r(self.camera_plane_rms),
             "projector_plane_rms_px": _r(self.projector_plane_rms),
             "camera_rms_px": _r(self.camera_rms), "projector_rms_px": _r(self.projector_rms),
             "outlier": self.outlier}
        if self.warnings:
            d["warnings"] = list(self.warnings)
        return d


def _r(x: float, nd: int = 5):
    return None if x is None or not np.isfinite(x) else round(float(x), nd)


@dataclass(frozen=True, eq=False)
class SessionResult:
    """What :meth:`CalibrationSession.solve` found; ``rig`` is None for camera-only solves."""

    camera: Lens
    projector: Lens | None
    rig: Rig | None
    camera_rms: float
    projector_rms: float
    stereo_rms: float
    per_view: list[dict]
    names: tuple[str, ...]
    rig_calibration: RigCalibration | None = None
    camera_calibration: DeviceCalibration | None = None
    metadata: dict = field(default_factory=dict)

    @property
    def outlier_views(self) -> list[str]:
        return [v["name"] for v in self.per_view if v["outlier"]]


def _plane_rms(obj: np.ndarray, pts: np.ndarray) -> float:
    m = np.isfinite(pts).all(axis=1)
    if m.sum() < 6:
        return float("nan")
    H = plane_homographies([obj[m]], [pts[m]])[0]
    q = obj[m, :2] @ H[:, :2].T + H[:, 2]
    r = q[:, :2] / q[:, 2:3] - pts[m]
    return float(np.sqrt(np.mean(np.sum(r * r, axis=1))))


def _spacing_px(points: np.ndarray) -> float:
    if len(points) < 2:
        return 40.0
    d, _ = cKDTree(points).query(points, k=2)
    return float(np.median(d[:, 1]))


class CalibrationSession:
    """Poses of one board for a camera (and projector); see the module docstring."""

    def __init__(self, board: BoardSpec, pattern_set: PatternSet | None = None,
                 options: CalibrationOptions | None = None,
                 camera_size: tuple[int, int] | None = None,
                 projector_size: tuple[int, int] | None = None):
        if not isinstance(board, BoardSpec):
            board = BoardSpec.parse(str(board))
        self.board = board
        self.pattern_set = pattern_set
        self.options = options or CalibrationOptions()
        self.camera_size = None if camera_size is None else (int(camera_size[0]), int(camera_size[1]))
        if projector_size is None and pattern_set is not None:
            projector_size = (pattern_set.width, pattern_set.height)
        self.projector_size = None if projector_size is None else (int(projector_size[0]),
                                                                   int(projector_size[1]))
        self.poses: list[PoseRecord] = []
        self.last_result: SessionResult | None = None

    # -- poses ---------------------------------------------------------------------------
    def _name(self, name: str | None) -> str:
        name = name or f"pose_{len(self.poses):02d}"
        if any(p.name == name for p in self.poses):
            raise ValueError(f"a pose named {name!r} is already in the session")
        return name

    def _check_size(self, shape: tuple[int, ...], name: str, what: str) -> None:
        size = (int(shape[1]), int(shape[0]))
        if self.camera_size is None:
            self.camera_size = size
        elif size != self.camera_size:
            raise ValueError(f"pose {name!r}: {what} is {size[0]}x{size[1]} but the session's "
                             f"camera images are {self.camera_size[0]}x{self.camera_size[1]}")

    def _detect(self, image: np.ndarray, name: str, source: str) -> Detection:
        return detect_board(image, self.board, self.options.subpix_max_half,
                            what=f"pose {name!r} ({source})",
                            subpix_blur=self.options.subpix_blur_px)

    def add_camera_view(self, image: np.ndarray, name: str | None = None) -> PoseRecord:
        """A board view for the camera only (no patterns)."""
        name = self._name(name)
        img = np.asarray(image)
        self._check_size(img.shape[:2], name, "the image")
        det = self._detect(img, name, "image")
        return self._append(PoseRecord(name, det, None, "image"))

    def add_pose(self, frames: dict, name: str | None = None) -> PoseRecord:
        """Board captured under the session's pattern set: ``{frame name: image}``."""
        from ..decode import decode, frames_as_dict

        if self.pattern_set is None:
            raise ValueError("this session has no pattern set; use add_camera_view for "
                             "camera-only views")
        name = self._name(name)
        ps = self.pattern_set
        if not isinstance(frames, dict):
            frames = frames_as_dict(ps, frames)
        missing = [n for n in ps.names if n not in frames]
        if missing:
            raise ValueError(f"pose {name!r}: {len(missing)} of {len(ps.names)} frames missing "
                             f"({', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''})")
        first = None
        for n in ps.names:
            a = np.asarray(frames[n])
            if a.ndim != 2:
                raise ValueError(f"pose {name!r}: frame {n!r} must be a 2-D grey image, got "
                                 f"shape {a.shape}")
            if first is None:
                first = n
                self._check_size(a.shape, name, f"frame {n!r}")
            elif a.shape != np.asarray(frames[first]).shape:
                raise ValueError(f"pose {name!r}: frame {n!r} is {a.shape[1]}x{a.shape[0]} but "
                                 f"{first!r} is {self.camera_size[0]}x{self.camera_size[1]}")
        src = self.options.board_source
        white = ps.find("white")
        det = None
        errors = []
        if src in ("auto", "white") and white is not None:
            try:
                det, used = self._detect(frames[white.name], name, "white frame"), "white"
            except BoardNotFoundError as e:
                errors.append("white frame")
                if src == "white":
                    raise e
        elif src == "white":
            raise ValueError(f"pose {name!r}: the pattern set has no white frame; use board "
                             "source 'mean' or 'auto'")
        corr = decode(ps, {n: frames[n] for n in ps.names}, self.options.decode_options)
        if det is None:
            try:
                det, used = self._detect(corr.mean, name, "mean image"), "mean"
            except BoardNotFoundError:
                errors.append("mean image")
                raise BoardNotFoundError(f"pose {name!r}: {self.board} board not found in the "
                                         f"{' or the '.join(errors)}") from None
        return self._add_decoded(name, det, used, corr.u, corr.v, corr.valid)

    def add_decoded_pose(self, image: np.ndarray, u: np.ndarray, v: np.ndarray,
                         valid: np.ndarray | None = None, name: str | None = None) -> PoseRecord:
        """A pose whose projector maps were decoded elsewhere: board image + ``u``/``v`` maps."""
        name = self._name(name)
        img = np.asarray(image)
        self._check_size(img.shape[:2], name, "the board image")
        for what, m in (("u map", u), ("v map", v)):
            if np.shape(m) != img.shape[:2]:
                raise ValueError(f"pose {name!r}: {what} is {np.shape(m)}, image is {img.shape[:2]}")
        if self.projector_size is None:
            raise ValueError("projector size unknown: give projector_size or a pattern set")
        det = self._detect(img, name, "board image")
        return self._add_decoded(name, det, "image", u, v, valid)

    def _add_decoded(self, name, det, source, u, v, valid) -> PoseRecord:
        o = self.options
        spacing = _spacing_px(det.points)
        half = o.patch_half_size or patch_half_size(spacing)
        pp = projector_points(u, v, det.points, method=o.corner_method, half_size=half,
                              valid=valid, min_fraction=o.min_patch_fraction,
                              projector_size=self.projector_size)
        return self._append(PoseRecord(name, det, pp, source))

    def _append(self, rec: PoseRecord) -> PoseRecord:
        obj = rec.detection.object_points
        rec.camera_hull_fraction = hull_fraction(rec.camera_points, self.camera_size)
        rec.camera_plane_rms = _plane_rms(obj, rec.camera_points)
        if rec.projector is not None:
            rec.projector_hull_fraction = hull_fraction(rec.projector.points[rec.projector.ok],
                                                        self.projector_size)
            rec.projector_plane_rms = _plane_rms(obj, rec.projector.points)
            n, k = rec.n_camera, rec.n_projector
            if k < n:
                rec.warnings.append(f"{n - k} of {n} corners have no projector correspondence "
                                    "(shadow, low modulation or outside the projector)")
            if k < self.options.min_projector_points:
                rec.warnings.append("too few projector correspondences: this pose only "
                                    "constrains the camera")
        if rec.camera_hull_fraction < 0.05:
            rec.warnings.append(f"board covers only {100 * rec.camera_hull_fraction:.1f} % of the "
                                "camera image; bring it closer")
        self.poses.append(rec)
        self.last_result = None
        return rec

    # -- editing -----------------------------------------------------------------------------
    def pose(self, name: str) -> PoseRecord:
        for p in self.poses:
            if p.name == name:
                return p
        raise ValueError(f"no pose named {name!r} in the session")

    def set_enabled(self, name: str, enabled: bool = True) -> None:
        self.pose(name).enabled = bool(enabled)
        self.last_result = None

    def remove(self, name: str) -> None:
        self.poses.remove(self.pose(name))
        self.last_result = None

    @property
    def active(self) -> list[PoseRecord]:
        return [p for p in self.poses if p.enabled]

    # -- live figures -------------------------------------------------------------------------
    def coverage(self) -> dict[str, Coverage]:
        act = self.active
        out = {}
        if self.camera_size is not None:
            out["camera"] = coverage([p.camera_points for p in act], self.camera_size,
                                     self.options.coverage_grid)
        if self.projector_size is not None and any(p.projector is not None for p in act):
            out["projector"] = coverage([p.projector_points for p in act
                                         if p.projector is not None], self.projector_size,
                                        self.options.coverage_grid)
        return out

    def tilt_range_deg(self) -> float:
        """Largest angle between the active boards' normals (0 = all parallel: degenerate)."""
        act = [p for p in self.active if p.n_camera >= 6]
        if len(act) < 2:
            return 0.0
        Hs = plane_homographies([p.detection.object_points for p in act],
                                [p.camera_points for p in act])
        return max_tilt_difference_deg(Hs, self.camera_size)

    # -- solving -----------------------------------------------------------------------------
    def solve(self, camera_only: bool = False, camera_lens: Lens | None = None) -> SessionResult:
        """Calibrate from the enabled poses; updates each pose's errors and outlier flag.

        ``camera_only`` calibrates just the camera. ``camera_lens`` holds the camera
        intrinsics fixed (a prior calibration) in the projector-camera solve.
        """
        act = [p for p in self.active if p.n_camera >= 6]
        if len(act) < 3:
            raise ValueError(f"{len(act)} usable poses; at least 3 are needed to calibrate")
        for p in self.poses:
            p.camera_rms = p.projector_rms = float("nan")
            p.outlier = False
        o = self.options
        with_proj = not camera_only and any(p.projector is not None for p in act)
        if not with_proj:
            cal = calibrate_device([p.detection.object_points for p in act],
                                   [p.camera_points for p in act], self.camera_size,
                                   o.camera_model, "camera", initial=camera_lens)
            for p, e, out in zip(act, cal.per_view_rms, cal.outliers):
                p.camera_rms, p.outlier = float(e), bool(out)
            res = SessionResult(camera=cal.lens, projector=None, rig=None, camera_rms=cal.rms,
                                projector_rms=float("nan"), stereo_rms=float("nan"),
                                per_view=[p.summary() for p in act],
                                names=tuple(p.name for p in act), camera_calibration=cal)
            res = replace(res, metadata=self._metadata(res))
            self.last_result = res
            return res
        rc = calibrate_rig([p.pose_data() for p in act], self.camera_size, self.projector_size,
                           o.camera_model, o.projector_model, loss=o.loss,
                           f_scale=o.loss_scale_px, camera_lens=camera_lens,
                           min_projector_points=o.min_projector_points)
        ba = rc.bundle
        for i, p in enumerate(act):
            p.camera_rms = float(ba.camera_view_rms[i])
            p.projector_rms = float(ba.projector_view_rms[i])
            p.outlier = bool(rc.camera_outliers[i] or rc.projector_outliers[i])
        res = SessionResult(camera=ba.camera, projector=ba.projector, rig=None,
                            camera_rms=ba.camera_rms, projector_rms=ba.projector_rms,
                            stereo_rms=ba.stereo_rms, per_view=[p.summary() for p in act],
                            names=rc.names, rig_calibration=rc)
        meta = self._metadata(res)
        rig = Rig(camera=ba.camera, projector=ba.projector, R=ba.R, T=ba.T,
                  extra={"calibration": meta})
        res = replace(res, rig=rig, metadata=meta)
        self.last_result = res
        return res

    def _metadata(self, res: SessionResult) -> dict:
        cov = {k: v.to_dict() for k, v in self.coverage().items()}
        m = {"date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
             "method": "zhang + projector as inverse camera + joint bundle adjustment",
             "board": self.board.to_dict(), "options": self.options.to_dict(),
             "n_poses": len(res.names), "poses": res.per_view,
             "outlier_views": res.outlier_views,
             "camera_rms_px": _r(res.camera_rms), "projector_rms_px": _r(res.projector_rms),
             "stereo_rms_px": _r(res.stereo_rms), "coverage": cov,
             "tilt_range_deg": _r(self.tilt_range_deg(), 2)}
        rc = res.rig_calibration
        if rc is not None:
            m["separate"] = {"camera": rc.camera_alone.to_dict(),
                             "projector": rc.projector_alone.to_dict()}
            m["std"] = {k: _r(v, 6) for k, v in rc.bundle.std.items()}
            m["bundle"] = {"evaluations": rc.bundle.n_iterations, "success": rc.bundle.success}
        elif res.camera_calibration is not None:
            m["camera"] = res.camera_calibration.to_dict()
        if self.pattern_set is not None:
            m["pattern_preset"] = self.pattern_set.preset
        return m

    def leave_one_out(self, camera_lens: Lens | None = None) -> dict:
        """Re-solve without each enabled pose in turn: spread of both lenses' K and of T.

        Returns ``{"poses": [...per left-out pose...], "spread": {"camera.fx": std, ...},
        "range": {...max - min...}}``. Session state (enabled flags, last result) is kept.
        """
        names = [p.name for p in self.active]
        if len(names) < 4:
            raise ValueError("leave-one-out needs at least 4 enabled poses")
        saved = self.last_result
        rows = []
        try:
            for nm in names:
                self.pose(nm).enabled = False
                try:
                    r = self.solve(camera_lens=camera_lens)
                finally:
                    self.pose(nm).enabled = True
                row = {"left_out": nm, "stereo_rms_px": r.stereo_rms}
                for dev, lens in (("camera", r.camera), ("projector", r.projector)):
                    if lens is None:
                        continue
                    row.update({f"{dev}.fx": lens.fx, f"{dev}.fy": lens.fy,
                                f"{dev}.cx": lens.cx, f"{dev}.cy": lens.cy})
                if r.rig is not None:
                    row.update({f"T.{a}": float(t) for a, t in zip("xyz", r.rig.T)})
                rows.append(row)
        finally:
            if saved is not None:
                self.solve(camera_lens=camera_lens,
                           camera_only=saved.rig is None)
        keys = [k for k in rows[0] if k not in ("left_out",)]
        spread = {k: float(np.std([r[k] for r in rows])) for k in keys}
        rng = {k: float(np.ptp([r[k] for r in rows])) for k in keys}
        return {"poses": rows, "spread": spread, "range": rng}
