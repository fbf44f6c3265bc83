"""The digital twin: a true rig plus optics, projector, sensor, stage and focus models.

``TwinRig.macro()`` / ``TwinRig.micro()`` build the thesis set-ups (numbers and their
sources in :mod:`slgui.sim.profiles`). ``twin.view(scene, stage_z)`` computes and caches
the geometry of one scene pose; ``twin.capture(view, pattern)`` renders one camera frame
and ``twin.capture_set(view, ps)`` every frame of a pattern set, each an independent
noise draw. ``twin.with_(...)`` returns a copy with overrides (noise, gamma, ambient, bit
depth, blur, defocus, jitter, sizes ...; see :data:`OVERRIDES`).

Randomness: each capture without an explicit ``rng`` takes the next child of the twin's
``SeedSequence(seed)``, so a fresh twin with the same seed replays the same frames.
"""
from __future__ import annotations

import hashlib
import json
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..core.patterns import PatternSet, render_frame
from ..core.rig import Rig
from . import profiles
from .optics import FocusModel, depth_of_field
from .render import optical_image
from .response import ProjectorResponse
from .sensor import SensorModel
from .view import View, build_view

__all__ = ["TwinRig", "OVERRIDES"]

_VIEW_CACHE_SAMPLES = 10_000_000     # cached views hold ~60 bytes per camera sub-sample

_SENSOR_KEYS = {f.name for f in fields(SensorModel)} | {"shot_noise"}
_RESPONSE_KEYS = {"gamma": "gamma", "projector_black": "black", "dead_zone": "dead_zone",
                  "saturation": "saturation", "response_curve": "curve"}
OVERRIDES = ("sensor fields: " + ", ".join(sorted(_SENSOR_KEYS)) +
             "; response: " + ", ".join(_RESPONSE_KEYS) +
             "; twin: supersample, ambient, projector_bits, projector_blur_px, camera_blur_px, "
             "projector_pixel, fill_factor, jitter_px, vignetting, stage_axis, seed, "
             "response, sensor, camera_focus, projector_focus, rig (true geometry); "
             "shortcuts: noise (False = no shot/read noise), defocus (bool, both devices), "
             "camera / projector (sizes: rescale the optics), camera_focus_tilt, "
             "projector_focus_tilt (deg about x, y), camera_na, projector_na, wavelength")


def _rng(rng) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, (int, np.integer, np.random.SeedSequence)):
        return np.random.default_rng(rng)
    raise ValueError(f"rng must be None, an int seed, a SeedSequence or a numpy Generator, got {type(rng).__name__}")


@dataclass(frozen=True, eq=False)
class TwinRig:
    rig: Rig
    sensor: SensorModel
    response: ProjectorResponse
    camera_focus: FocusModel
    projector_focus: FocusModel
    proj_ref_depth: float
    profile: str = "macro"
    seed: int = 0
    supersample: int | None = None      # None = auto from the pixel footprints
    ambient: float = 0.02               # diffuse ambient irradiance / projector white
    projector_bits: int = 8
    projector_blur_px: float = 0.0      # static projector blur (lens, pixel fill), sigma px
    camera_blur_px: float = 0.0         # static camera blur, sigma px
    projector_pixel: str = "bilinear"   # or "nearest" (hard DLP mirrors, with fill_factor)
    fill_factor: float = 1.0
    jitter_px: float = 0.0              # vibration: per-frame pattern shift, uniform +-px
    vignetting: bool = True
    stage_axis: tuple = (0.0, 0.0, 1.0)
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.supersample is not None and not (isinstance(self.supersample, (int, np.integer))
                                                 and 1 <= self.supersample <= 8):
            raise ValueError(f"supersample must be an integer 1..8 or None, got {self.supersample}")
        if not self.ambient >= 0:
            raise ValueError("ambient must be >= 0")
        if self.projector_bits not in (8, 10, 12, 16):
            raise ValueError("projector bit depth must be 8, 10, 12 or 16")
        if self.projector_pixel not in ("bilinear", "nearest"):
            raise ValueError("projector_pixel must be 'bilinear' or 'nearest'")
        if not 0 < self.fill_factor <= 1:
            raise ValueError("fill factor must be within (0, 1]")
        if not self.jitter_px >= 0 or not self.projector_blur_px >= 0 or not self.camera_blur_px >= 0:
            raise ValueError("jitter and blur sizes must be >= 0")
        a = np.asarray(self.stage_axis, float)
        if a.shape != (3,) or not np.linalg.norm(a) > 0:
            raise ValueError("stage axis must be a non-zero 3-vector")
        object.__setattr__(self, "stage_axis", tuple(a / np.linalg.norm(a)))
        object.__setattr__(self, "_lock", threading.Lock())
        object.__setattr__(self, "_seedseq", np.random.SeedSequence(int(self.seed)))
        object.__setattr__(self, "_views", OrderedDict())
        object.__setattr__(self, "_patterns", OrderedDict())
        object.__setattr__(self, "_prnu", self.sensor.prnu_map(self.rig.camera.shape, self.seed))

    # -- construction --------------------------------------------------------------------
    @classmethod
    def macro(cls, camera="640x480", projector=None, seed: int = 0, projector_dist=None,
              **overrides) -> "TwinRig":
        """Thesis ch. 3 rig: ``camera`` ``"640x480"`` (GE680), ``"2048x2048"`` (Adimec) or a
        ``(w, h)`` scaling the optics (same field of view); ``projector`` ``(w, h)`` scales
        the DMD; ``projector_dist`` (k1, k2, p1, p2, k3) gives the projector lens a
        distortion (none by default). Defocus is off by default (``defocus=True``)."""
        rig, info = profiles.macro_rig(camera, projector, projector_dist)
        m = profiles.MACRO
        key = info["camera_key"]
        c = m["cameras"][key]
        A = info["aim_point"]
        Ap = rig.to_projector(A)
        cam_focus = FocusModel(na=(c["f"] / c["fnum"] / 2) / m["standoff"], distance=m["standoff"],
                               enabled=False)
        proj_focus = FocusModel(na=(m["proj_f"] / m["proj_fnum"] / 2) / float(np.linalg.norm(Ap)),
                                distance=float(Ap[2]), enabled=False)
        twin = cls(rig=rig, sensor=SensorModel(**info["sensor"]), response=ProjectorResponse(),
                   camera_focus=cam_focus, projector_focus=proj_focus,
                   proj_ref_depth=float(Ap[2]), profile="macro", seed=int(seed),
                   stage_axis=tuple(info["stage_axis"]), info=info)
        return twin.with_(**overrides) if overrides else twin

    @classmethod
    def micro(cls, camera=None, projector=None, seed: int = 0, projector_dist=None,
              **overrides) -> "TwinRig":
        """Thesis ch. 5-6 microscope rig (2048x2048 camera at 20.5x, DMD at 1/16.6x);
        ``camera=(256, 256)`` etc. renders the same field at reduced resolution. Defocus
        (NA, eq. 32) is on; the projector focal plane is Scheimpflug-corrected onto the
        stage plane."""
        rig, info = profiles.micro_rig(camera, projector, projector_dist)
        m = profiles.MICRO
        A = info["aim_point"]
        Ap = rig.to_projector(A)
        n_plane_p = rig.R @ np.array([0.0, 0.0, 1.0])         # stage plane normal, proj frame
        if n_plane_p[2] < 0:
            n_plane_p = -n_plane_p
        dist_p = float(n_plane_p @ Ap / n_plane_p[2])
        cam_focus = FocusModel(na=m["cam_na"], distance=m["cam_wd"])
        proj_focus = FocusModel(na=m["proj_na"], distance=dist_p, normal=tuple(n_plane_p))
        twin = cls(rig=rig, sensor=SensorModel(**info["sensor"]), response=ProjectorResponse(),
                   camera_focus=cam_focus, projector_focus=proj_focus,
                   proj_ref_depth=float(Ap[2]), profile="micro", seed=int(seed),
                   stage_axis=tuple(info["stage_axis"]), info=info)
        return twin.with_(**overrides) if overrides else twin

    def with_(self, **kw) -> "TwinRig":
        """Copy with overrides (see :data:`OVERRIDES`); unknown names raise ValueError."""
        own = {f.name for f in fields(self)}
        sensor_kw, resp_kw, twin_kw = {}, {}, {}
        cam_focus, proj_focus = self.camera_focus, self.projector_focus
        rig = self.rig
        for k, v in kw.items():
            if k == "noise":
                if not v:
                    sensor_kw.update(shot="off", read_noise_e=0.0)
            elif k == "shot_noise":
                sensor_kw["shot"] = v if isinstance(v, str) else ("auto" if v else "off")
            elif k in _SENSOR_KEYS:
                sensor_kw[k] = v
            elif k in _RESPONSE_KEYS:
                resp_kw[_RESPONSE_KEYS[k]] = v
            elif k == "defocus":
                cam_focus = cam_focus.with_(enabled=bool(v))
                proj_focus = proj_focus.with_(enabled=bool(v))
            elif k == "camera_na":
                cam_focus = cam_focus.with_(na=float(v))
            elif k == "projector_na":
                proj_focus = proj_focus.with_(na=float(v))
            elif k == "wavelength":
                cam_focus = cam_focus.with_(wavelength=float(v))
                proj_focus = proj_focus.with_(wavelength=float(v))
            elif k == "camera_focus_tilt":
                cam_focus = FocusModel.tilted(cam_focus.na, cam_focus.distance, v,
                                              wavelength=cam_focus.wavelength, enabled=cam_focus.enabled)
            elif k == "projector_focus_tilt":
                proj_focus = FocusModel.tilted(proj_focus.na, proj_focus.distance, v,
                                               wavelength=proj_focus.wavelength, enabled=proj_focus.enabled)
            elif k == "camera":
                w, h = profiles.parse_size(v)
                rig = rig.with_(camera=profiles.scale_lens(rig.camera, w, h))
            elif k == "projector":
                w, h = profiles.parse_size(v, "projector")
                rig = rig.with_(projector=profiles.scale_lens(rig.projector, w, h))
            elif k == "rig":
                if not isinstance(v, Rig):
                    raise ValueError(f"rig override must be a slgui.core.rig.Rig, got {type(v).__name__}")
                rig = v                       # true geometry replaced, optics models kept
            elif k == "camera_focus":
                cam_focus = v
            elif k == "projector_focus":
                proj_focus = v
            elif k in own and k not in ("rig", "info", "proj_ref_depth", "profile"):
                twin_kw[k] = v
            else:
                raise ValueError(f"unknown twin override {k!r}; known: {OVERRIDES}")
        sensor = twin_kw.pop("sensor", self.sensor)
        response = twin_kw.pop("response", self.response)
        try:
            if sensor_kw:
                sensor = sensor.with_(**sensor_kw)
            if resp_kw:
                response = response.with_(**resp_kw)
        except TypeError as e:
            raise ValueError(f"bad twin override: {e}") from None
        return replace(self, rig=rig, sensor=sensor, response=response, camera_focus=cam_focus,
                       projector_focus=proj_focus, **twin_kw)

    # -- derived -----------------------------------------------------------------------
    @property
    def camera_shape(self) -> tuple[int, int]:
        return self.rig.camera.shape

    @property
    def projector_shape(self) -> tuple[int, int]:
        return self.rig.projector.shape

    @property
    def max_level(self) -> int:
        """Sensor maximum (saturation) in DN."""
        return self.sensor.max_dn

    @property
    def ss(self) -> int:
        """Sub-samples per pixel side: ``supersample`` or, if None, about one sub-sample
        per projector pixel across a camera pixel (1..3; pixel integration)."""
        if self.supersample is not None:
            return int(self.supersample)
        cam_fp = self.info["standoff"] / self.rig.camera.fx
        proj_fp = self.proj_ref_depth / self.rig.projector.fx
        return int(min(3, max(1, math.ceil(cam_fp / proj_fp - 1e-9))))

    def describe(self) -> dict:
        """Numbers of this twin: focal lengths, principal points, baseline, angles,
        working distance, fields of view, depth of field, sensor."""
        rig = self.rig
        cam, prj = rig.camera, rig.projector
        A = np.asarray(self.info["aim_point"], float)
        Cp = rig.projector_center
        z_cam = np.array([0, 0, 1.0])
        z_prj = rig.R.T @ np.array([0, 0, 1.0])
        central = (A - Cp) / np.linalg.norm(A - Cp)
        ang = lambda a, b: float(np.degrees(np.arccos(np.clip(a @ b, -1, 1))))
        Z = float(A[2])
        Ap = rig.to_projector(A)
        cam_px_mm = Z / cam.fx
        prj_px_mm = float(np.linalg.norm(Ap)) / prj.fx
        d = dict(profile=self.profile,
                 camera=dict(size=(cam.width, cam.height), fx=cam.fx, fy=cam.fy, cx=cam.cx, cy=cam.cy,
                             dist=cam.dist.tolist(), pixel_footprint_mm=cam_px_mm,
                             fov_mm=(cam.width * cam_px_mm, cam.height * cam_px_mm)),
                 projector=dict(size=(prj.width, prj.height), fx=prj.fx, fy=prj.fy, cx=prj.cx,
                                cy=prj.cy, dist=prj.dist.tolist(), pixel_footprint_mm=prj_px_mm,
                                fov_mm=(prj.width * prj_px_mm, prj.height * prj_px_mm),
                                vertical_offset_deg=float(np.degrees(np.arctan((prj.cy - (prj.height - 1) / 2) / prj.fy)))),
                 projector_center_mm=Cp.tolist(), baseline_mm=rig.baseline_mm,
                 working_distance_mm=Z, projector_distance_mm=float(np.linalg.norm(A - Cp)),
                 triangulation_deg=ang(z_cam, central), axes_angle_deg=ang(z_cam, z_prj),
                 supersample=self.ss,
                 camera_na=self.camera_focus.na, projector_na=self.projector_focus.na,
                 camera_dof_mm=self._dof(self.camera_focus, cam_px_mm),
                 projector_dof_mm=self._dof(self.projector_focus, prj_px_mm),
                 defocus=dict(camera=self.camera_focus.enabled, projector=self.projector_focus.enabled),
                 sensor=dict(bit_depth=self.sensor.bit_depth, full_well_e=self.sensor.full_well_e,
                             read_noise_e=self.sensor.read_noise_e, gain_e_per_dn=self.sensor.gain),
                 stage_axis=self.stage_axis)
        return d

    def _dof(self, fm: FocusModel, px_mm: float) -> float:
        """Depth of field: microscope ``lambda/NA^2 + e/NA``; macro thin lens ``e/NA``
        (blur disc 2 NA delta reaching the pixel footprint e)."""
        if self.profile == "micro":
            return depth_of_field(fm.wavelength, fm.na, px_mm)
        return px_mm / fm.na

    # -- geometry ------------------------------------------------------------------------
    def stage_offset(self, stage_z: float) -> np.ndarray:
        """Camera-frame displacement of the scene for a stage position (mm)."""
        return float(stage_z) * np.asarray(self.stage_axis)

    def focus_for(self, stage_z: float) -> tuple[float, float]:
        """``(focus, proj_focus)`` offsets that bring the camera and projector focal planes
        onto the stage plane displaced by ``stage_z`` (what refocusing after a stage move
        does)."""
        dz = float(stage_z) * self.stage_axis[2]                  # depth change, camera frame
        n_c = np.asarray(self.camera_focus.normal)
        n_p = np.asarray(self.projector_focus.normal)
        shift_world = self.stage_offset(stage_z)
        # camera: plane moved by shift; offset along the camera axis s with n . (s e_z) = n . shift
        f_c = float(n_c @ shift_world / n_c[2]) if abs(n_c[2]) > 0 else dz
        shift_p = self.rig.R @ shift_world
        f_p = float(n_p @ shift_p / n_p[2])
        return f_c, f_p

    def view(self, scene, stage_z: float = 0.0) -> View:
        """Ground truth + cached render geometry of ``scene`` moved by the stage."""
        key = (id(scene), float(stage_z))
        with self._lock:
            hit = self._views.get(key)
            if hit is not None and hit[0] is scene:
                self._views.move_to_end(key)
                return hit[1]
        posed = scene.moved(t=self.stage_offset(stage_z)) if stage_z else scene
        v = build_view(self, posed, float(stage_z))
        v.cache["geometry"] = (self.rig, self._geometry_key())
        keep = max(2, min(16, int(_VIEW_CACHE_SAMPLES // v.su.size)))
        with self._lock:
            self._views[key] = (scene, v)
            while len(self._views) > keep:
                self._views.popitem(last=False)
        return v

    # -- frames --------------------------------------------------------------------------
    def _next_rng(self) -> np.random.Generator:
        with self._lock:
            child = self._seedseq.spawn(1)[0]
        return np.random.default_rng(child)

    def _light(self, pattern_image, bits: int | None = None) -> np.ndarray:
        img = np.asarray(pattern_image)
        if img.ndim != 2:
            raise ValueError(f"pattern image must be a 2-D grey image, got shape {img.shape}")
        if img.shape != self.projector_shape:
            raise ValueError(f"pattern image is {img.shape[1]}x{img.shape[0]} but the twin's "
                             f"projector is {self.projector_shape[1]}x{self.projector_shape[0]}")
        if bits is None:
            if img.dtype == np.uint8:
                bits = 8
            elif img.dtype.kind in "ui":
                bits = self.projector_bits if self.projector_bits > 8 else 16
            else:
                bits = self.projector_bits
        return self.response.apply(img, bits)

    def _jitter(self, jitter, rng):
        if jitter is not None:
            j = np.asarray(jitter, float).ravel()
            if j.shape != (2,) or not np.isfinite(j).all():
                raise ValueError("jitter must be (du, dv) in projector pixels")
            return float(j[0]), float(j[1])
        if self.jitter_px > 0:
            du, dv = rng.uniform(-self.jitter_px, self.jitter_px, 2)
            return float(du), float(dv)
        return 0.0, 0.0

    def optical(self, view: View, pattern_image, focus: float | None = None,
                proj_focus: float | None = None, jitter=(0.0, 0.0), bits: int | None = None) -> np.ndarray:
        """Noise-free relative irradiance on the sensor (before exposure and noise);
        ``jitter`` is an explicit pattern shift (no random vibration here)."""
        self._check_view(view)
        light = self._light(pattern_image, bits)
        return optical_image(self, view, light, 0.0 if focus is None else float(focus),
                             0.0 if proj_focus is None else float(proj_focus),
                             self._jitter((0.0, 0.0) if jitter is None else jitter, None))

    def capture(self, view: View, pattern_image, exposure: float = 1.0, focus: float | None = None,
                rng=None, proj_focus: float | None = None, jitter=None,
                bits: int | None = None) -> np.ndarray:
        """One camera frame of ``view`` lit by ``pattern_image`` (projector command image:
        uint8, uint16 of ``bits``/``projector_bits``, or float in [0, 1]).

        ``focus`` / ``proj_focus``: focal-plane offsets (mm) of the camera / projector
        focus drives along their axes from the nominal focus (None = 0). ``jitter``:
        explicit pattern shift (du, dv) in projector pixels; None draws the twin's
        vibration jitter. ``rng``: Generator or seed for this frame's noise.
        """
        self._check_view(view)
        if not (np.isfinite(exposure) and exposure >= 0):
            raise ValueError(f"exposure must be a finite value >= 0, got {exposure}")
        g = self._next_rng() if rng is None else _rng(rng)
        light = self._light(pattern_image, bits)
        img = optical_image(self, view, light, 0.0 if focus is None else float(focus),
                            0.0 if proj_focus is None else float(proj_focus), self._jitter(jitter, g))
        return self.sensor.expose(img, float(exposure), g, self._prnu)

    def _pattern_lights(self, ps: PatternSet) -> dict:
        key = hashlib.sha1(json.dumps(ps.to_manifest(), sort_keys=True, default=str).encode()).hexdigest()
        with self._lock:
            hit = self._patterns.get(key)
            if hit is not None:
                self._patterns.move_to_end(key)
                return hit
        out = {f.name: self.response.apply(render_frame(ps, f.name), ps.bit_depth) for f in ps.frames}
        with self._lock:
            self._patterns[key] = out
            while len(self._patterns) > 4:
                self._patterns.popitem(last=False)
        return out

    def capture_set(self, view: View, ps: PatternSet, exposure: float = 1.0,
                    focus: float | None = None, rng=None, proj_focus: float | None = None,
                    names=None) -> dict:
        """Every frame of ``ps`` (or only ``names``): ``{frame name: camera frame}``, each an
        independent noise (and jitter) draw; ``rng`` seeds the whole set reproducibly."""
        self._check_view(view)
        if not isinstance(ps, PatternSet):
            raise ValueError("capture_set needs a slgui.core.patterns.PatternSet")
        if (ps.height, ps.width) != self.projector_shape:
            raise ValueError(f"pattern set is for a {ps.width}x{ps.height} projector but the twin's "
                             f"is {self.projector_shape[1]}x{self.projector_shape[0]}")
        if not (np.isfinite(exposure) and exposure >= 0):
            raise ValueError(f"exposure must be a finite value >= 0, got {exposure}")
        wanted = list(ps.names) if names is None else list(names)
        missing = [n for n in wanted if n not in ps.names]
        if missing:
            raise ValueError(f"frames not in the pattern set: {missing[:3]}")
        if rng is None:
            with self._lock:
                children = self._seedseq.spawn(len(wanted))
        elif isinstance(rng, np.random.Generator):
            children = [np.random.SeedSequence(int(s)) for s in rng.integers(0, 2 ** 63, len(wanted))]
        else:
            children = (rng if isinstance(rng, np.random.SeedSequence)
                        else np.random.SeedSequence(int(rng))).spawn(len(wanted))
        lights = self._pattern_lights(ps)
        f = 0.0 if focus is None else float(focus)
        pf = 0.0 if proj_focus is None else float(proj_focus)
        frames = {}
        for name, child in zip(wanted, children):
            g = np.random.default_rng(child)
            img = optical_image(self, view, lights[name], f, pf, self._jitter(None, g))
            frames[name] = self.sensor.expose(img, float(exposure), g, self._prnu)
        return frames

    def _geometry_key(self) -> tuple:
        return (self.ss, bool(self.vignetting), float(self.proj_ref_depth),
                tuple(self.camera_focus.normal), float(self.camera_focus.distance),
                tuple(self.projector_focus.normal), float(self.projector_focus.distance))

    def _check_view(self, view):
        if not isinstance(view, View):
            raise ValueError("expected a View from twin.view(scene)")
        rig, key = view.cache.get("geometry", (None, None))
        if rig is not self.rig or key != self._geometry_key():
            raise ValueError("this view was made by a twin with another rig, supersampling, "
                             "vignetting or focal planes; call twin.view(scene) on this twin")

    def __repr__(self) -> str:
        c, p = self.rig.camera, self.rig.projector
        return (f"TwinRig({self.profile}, camera {c.width}x{c.height}, projector "
                f"{p.width}x{p.height}, seed {self.seed})")
