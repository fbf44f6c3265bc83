"""Geometry of one scene pose seen by the twin, computed once and reused by every frame.

For every camera pixel centre the :class:`View` holds the exact ground truth (surface
point, normal, projector coordinate, lit/shadow state). For the renderer it holds, per
camera *sub-sample* (``supersample x supersample`` per pixel, pixel integration), the
projector coordinate of the surface point, its radiometric weight and its defocus terms,
so a frame costs only pattern sampling, blur, response and noise.

Radiometry (relative units; 1 = white Lambertian albedo 1 at normal incidence at the
projector's reference depth): a DLP pixel emits equal flux, so a pinhole projector gives
irradiance ``E = (Z_ref / Z_p)^2 * cos(theta_i) / cos(alpha)`` at a point of projector
depth ``Z_p`` seen ``alpha`` off the projector axis with incidence ``theta_i``
(uniform on a plane perpendicular to the axis). The camera sees radiance
``albedo * E + lobe`` attenuated by natural vignetting ``cos^4(beta)``.
Points not lit (outside the DMD, facing away, or with another surface between them and
the projector centre) get no projector light, only ambient; points hidden from the
camera are never seen because each camera ray keeps its first hit.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .shading import shade_rays

__all__ = ["View", "build_view"]

_CHUNK = 1 << 19        # rays per chunk (bounds memory at 2048 x 2048)


@dataclass(eq=False)
class View:
    """Ground truth and cached render data of one scene pose (see module docstring)."""

    scene: object
    stage_z: float
    shape: tuple
    supersample: int
    points: np.ndarray            # (H, W, 3) float64, NaN where the ray misses
    hit: np.ndarray               # (H, W) bool: the pixel-centre ray hits a surface
    lit: np.ndarray               # (H, W) bool: that point receives projector light
    valid: np.ndarray             # hit & lit: a projector coordinate can be measured
    in_projector: np.ndarray      # (H, W) bool: the point projects inside the DMD
    normals: np.ndarray           # (H, W, 3) float32 unit normals facing the camera
    label: np.ndarray             # (H, W) int16 surface index in scene.surfaces, -1 miss
    face: np.ndarray              # (H, W) int8 face code of that surface
    albedo: np.ndarray            # (H, W) float32
    proj_uv: np.ndarray           # (H, W, 2) float64 projector pixel coords (NaN: miss)
    incidence: np.ndarray         # (H, W) float32 cos of projector incidence angle
    # render data, per camera pixel (N = H W) and sub-sample (S = supersample^2)
    su: np.ndarray = field(repr=False, default=None)     # (N, S) float32
    sv: np.ndarray = field(repr=False, default=None)
    sw: np.ndarray = field(repr=False, default=None)     # radiometric weight, 0 = unlit
    amb: np.ndarray = field(repr=False, default=None)    # (N,) ambient weight
    pd0: np.ndarray = field(repr=False, default=None)    # (N, S) projector defocus terms
    pk: np.ndarray = field(repr=False, default=None)
    pscale: np.ndarray = field(repr=False, default=None)
    cd0: np.ndarray = field(repr=False, default=None)    # (N,) camera defocus terms
    ck: np.ndarray = field(repr=False, default=None)
    cscale: np.ndarray = field(repr=False, default=None)
    cache: dict = field(repr=False, default_factory=dict)

    @property
    def shadow(self) -> np.ndarray:
        """Pixels that see a surface inside the projector's field but receive no light."""
        return self.hit & self.in_projector & ~self.lit

    @property
    def depth(self) -> np.ndarray:
        return self.points[..., 2]

    @property
    def coverage(self) -> float:
        return float(self.valid.mean())

    def region(self, name: str) -> np.ndarray:
        """``scene.region_mask(self, name)``."""
        return self.scene.region_mask(self, name)


def _norm(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", a, a))


def _rays(lens, u, v):
    x, y = lens.undistort_pixels(u, v)
    d = np.stack([x, y, np.ones_like(x)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


_SUB_RAYS: dict = {}


def subsample_offsets(ss: int) -> tuple[np.ndarray, np.ndarray]:
    """Sub-sample offsets from the pixel centre on an "n-rooks" sheared grid: ``ss^2``
    samples stratified in the pixel whose x (and y) coordinates are all distinct, so an
    edge aligned with the pixel grid is integrated in steps of ``1 / ss^2`` of a pixel
    instead of ``1 / ss`` (box-filter quadrature of the pixel area, less aliasing)."""
    i, j = np.meshgrid(np.arange(ss), np.arange(ss), indexing="ij")
    ox = (i * ss + j + 0.5) / (ss * ss) - 0.5
    oy = (j * ss + i + 0.5) / (ss * ss) - 0.5
    return ox.ravel(), oy.ravel()


def subsample_rays(lens, ss: int) -> np.ndarray:
    """Unit rays of the ``ss x ss`` sub-samples of every pixel, ``(H*W*ss*ss, 3)``, pixel
    by pixel; cached per lens (the undistortion is the expensive part)."""
    key = (id(lens), ss)
    hit = _SUB_RAYS.get(key)
    if hit is not None and hit[0] is lens:
        return hit[1]
    ox, oy = subsample_offsets(ss)
    v, u = np.mgrid[0:lens.height, 0:lens.width].astype(np.float64)
    uu = (u.ravel()[:, None] + ox[None, :]).ravel()
    vv = (v.ravel()[:, None] + oy[None, :]).ravel()
    d = _rays(lens, uu, vv)
    d.setflags(write=False)
    if len(_SUB_RAYS) >= 4:
        _SUB_RAYS.pop(next(iter(_SUB_RAYS)))
    _SUB_RAYS[key] = (lens, d)
    return d


def _trace(twin, scene, d):
    """Shade rays ``d`` (unit, camera frame, from the origin): dict of per-ray arrays."""
    s, nrm, label, face, albedo, spec, shin = scene.intersect(np.zeros(3), d)
    out = shade_rays(twin, d, s, nrm, albedo, spec, shin)
    hit = np.isfinite(s)
    lit = out["in_fov"] & (out["cos_i"] > 0)
    idx = np.nonzero(lit)[0]
    if idx.size and scene.may_shadow:
        Cp = twin.rig.projector_center
        t_first = scene.intersect(Cp, -out["ldir"][idx], shading=False)
        dist = out["dist"][idx]
        lit[idx] = t_first >= dist - (1e-7 * dist + 1e-9)
    out["w"] = np.where(lit, out["w"], 0.0)
    out.update(hit=hit, lit=lit, normal=nrm, label=label, face=face, albedo=albedo,
               cos_i=np.where(hit, out["cos_i"], 0.0))
    return out


def build_view(twin, scene, stage_z: float) -> View:
    rig = twin.rig
    H, W = rig.camera.height, rig.camera.width
    ss = int(twin.ss)
    S = ss * ss
    N = H * W
    rays_c = rig.camera.pixel_rays.reshape(-1, 2)
    points = np.full((N, 3), np.nan)
    hit = np.zeros(N, bool)
    lit = np.zeros(N, bool)
    infov = np.zeros(N, bool)
    normals = np.zeros((N, 3), np.float32)
    label = np.full(N, -1, np.int16)
    face = np.zeros(N, np.int8)
    albedo = np.zeros(N, np.float32)
    uvc = np.full((N, 2), np.nan)
    inc = np.zeros(N, np.float32)
    su = np.zeros((N, S), np.float32)
    sv = np.zeros((N, S), np.float32)
    sw = np.zeros((N, S), np.float32)
    amb = np.zeros(N, np.float32)
    pd0 = np.zeros((N, S), np.float32)
    pk = np.zeros((N, S), np.float32)
    psc = np.zeros((N, S), np.float32)
    cd0 = np.full(N, np.nan, np.float32)
    ck = np.zeros(N, np.float32)
    csc = np.zeros(N, np.float32)
    sub_rays = subsample_rays(rig.camera, ss) if ss > 1 else None
    rows_per_chunk = max(1, _CHUNK // (W * max(S, 1)))
    for r0 in range(0, H, rows_per_chunk):
        r1 = min(H, r0 + rows_per_chunk)
        sl = slice(r0 * W, r1 * W)
        xc = rays_c[sl]
        dc = np.concatenate([xc, np.ones((len(xc), 1))], axis=1)
        dc /= _norm(dc)[:, None]
        c = _trace(twin, scene, dc)
        points[sl] = c["X"]
        hit[sl], lit[sl], infov[sl] = c["hit"], c["lit"], c["in_fov"]
        normals[sl] = np.where(c["hit"][:, None], c["normal"], 0.0)
        label[sl], face[sl] = c["label"], c["face"]
        albedo[sl] = c["albedo"]
        uvc[sl] = c["uv"]
        inc[sl] = c["cos_i"]
        if ss == 1:
            sub = c
        else:
            sub = _trace(twin, scene, sub_rays[r0 * W * S:r1 * W * S])
        n = (r1 - r0) * W
        shp = (n, S)
        su[sl] = np.nan_to_num(sub["uv"][:, 0], nan=0.0).reshape(shp)
        sv[sl] = np.nan_to_num(sub["uv"][:, 1], nan=0.0).reshape(shp)
        sw[sl] = sub["w"].reshape(shp)
        amb[sl] = sub["amb"].reshape(shp).mean(axis=1)
        pd0[sl] = np.nan_to_num(sub["pd0"], nan=0.0).reshape(shp)
        pk[sl] = np.nan_to_num(sub["pk"], nan=0.0).reshape(shp)
        psc[sl] = np.nan_to_num(sub["pscale"], nan=0.0).reshape(shp)
        shit = sub["hit"].reshape(shp)
        cnt = shit.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            for src, dst in (("cd0", cd0), ("ck", ck), ("cscale", csc)):
                a = np.where(shit, np.nan_to_num(sub[src].reshape(shp), nan=0.0), 0.0).sum(axis=1)
                dst[sl] = np.where(cnt > 0, a / np.maximum(cnt, 1), np.nan if src == "cd0" else 0.0)
    shape2 = (H, W)
    return View(scene=scene, stage_z=float(stage_z), shape=shape2, supersample=ss,
                points=points.reshape(H, W, 3), hit=hit.reshape(shape2), lit=lit.reshape(shape2),
                valid=(hit & lit).reshape(shape2), in_projector=infov.reshape(shape2),
                normals=normals.reshape(H, W, 3), label=label.reshape(shape2),
                face=face.reshape(shape2), albedo=albedo.reshape(shape2),
                proj_uv=uvc.reshape(H, W, 2), incidence=inc.reshape(shape2),
                su=su, sv=sv, sw=sw, amb=amb, pd0=pd0, pk=pk, pscale=psc,
                cd0=cd0, ck=ck, cscale=csc)
