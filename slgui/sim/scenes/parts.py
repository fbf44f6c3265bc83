"""Measured parts with exact ground truth: plane, sphere, step block, square block, gear,
coin relief, ball bar.

Parts other than plane/sphere are built in a *part frame* with ``z`` up (toward the
camera) and the base plane (table) at ``z = 0``; ``center`` puts the part-frame origin at a
camera-frame position and ``tilt = (rx, ry)`` (degrees) tilts the part about the camera x
and y axes. Default placement is the thesis' 356 mm stand-off (Table 1, ``Zp``).
"""
from __future__ import annotations

import math

import numpy as np

from .base import FACING_CAMERA, Material, Scene, Truth, as_material, as_rotation, rotation
from .implicit import GearSolid, HeightFieldSolid
from .primitives import BOX_FACES, FACE_MAIN, BoxSurface, CylinderSurface, PlaneSurface, SphereSurface
from .relief import CoinRelief

__all__ = ["plane", "sphere", "step_block", "square_block", "gear", "coin", "ball_bar",
           "part_rotation"]

STANDOFF_MM = 356.0   # thesis Table 1: system Z distance to part


def part_rotation(tilt=(0.0, 0.0), R=None) -> np.ndarray:
    """Part frame -> camera frame rotation: facing the camera, then tilted."""
    if R is not None:
        return as_rotation(R, "part rotation")
    rx, ry = tilt
    return rotation(rx, ry, 0.0) @ FACING_CAMERA


def _frame_from_normal(n: np.ndarray) -> np.ndarray:
    """Rotation whose third column is ``n`` and first column is closest to camera x."""
    n = n / np.linalg.norm(n)
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = ref - (ref @ n) * n
    x /= np.linalg.norm(x)
    y = np.cross(n, x)
    return np.stack([x, y, n], axis=1)


def _base(albedo, extent=None, material=None):
    m = as_material(material, albedo=albedo)
    return PlaneSurface(name="base", material=m, bounds=extent)


# --------------------------------------------------------------------------------------
def plane(point=(0.0, 0.0, STANDOFF_MM), normal=(0.0, 0.0, -1.0), tilt=(0.0, 0.0),
          albedo=0.8, texture=None, extent=None, specular=0.0, shininess=50.0,
          material: Material | None = None) -> Scene:
    """Infinite (or ``extent``-bounded, in the plane frame) plane through ``point``.

    ``tilt = (rx, ry)`` rotates ``normal`` about the camera x then y axis (degrees).
    Truth: ``plane`` (point, unit normal), ``point``, ``normal``.
    """
    p = np.asarray(point, float)
    n = rotation(tilt[0], tilt[1], 0.0) @ np.asarray(normal, float)
    if not np.linalg.norm(n) > 0:
        raise ValueError("plane normal must be non-zero")
    n = n / np.linalg.norm(n)
    if n[2] > 0:
        n = -n                                         # face the camera
    R = _frame_from_normal(n)
    m = as_material(material, albedo=texture if texture is not None else albedo,
                    specular=specular, shininess=shininess)
    surf = PlaneSurface(name="plane", material=m, bounds=extent)
    truth = {"plane": Truth("plane", ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))),
             "point": Truth("point", (0.0, 0.0, 0.0)),
             "normal": Truth("vector", (0.0, 0.0, 1.0))}
    return Scene("plane", [surf], truth, {"plane": (0, FACE_MAIN)}, R=R, t=p,
                 description="plane")


def sphere(center=(0.0, 0.0, STANDOFF_MM), radius=25.0, albedo=0.8, specular=0.0,
           shininess=50.0, material: Material | None = None, background: float | None = None) -> Scene:
    """Sphere; truth ``center`` and ``radius``. ``background`` adds a plane behind it
    (distance ``background`` mm behind the centre)."""
    c = np.asarray(center, float)
    m = as_material(material, albedo=albedo, specular=specular, shininess=shininess)
    surfs = [SphereSurface(name="sphere", material=m, radius=float(radius))]
    regions = {"sphere": (0, FACE_MAIN)}
    if background is not None:
        surfs.append(PlaneSurface(name="background", t=(0, 0, float(background)),
                                  material=Material(0.6)))
        regions["background"] = (1, FACE_MAIN)
    truth = {"center": Truth("point", (0.0, 0.0, 0.0)), "radius": Truth("value", float(radius))}
    return Scene("sphere", surfs, truth, regions, t=c, description=f"sphere r={radius} mm")


def step_block(center=(0.0, 0.0, STANDOFF_MM), steps=(1.0, 2.5, 5.0), step_width=20.0,
               depth=40.0, tilt=(0.0, 0.0), R=None, albedo=0.8, base_albedo=0.7,
               specular=0.0, shininess=50.0, material: Material | None = None) -> Scene:
    """Certified step block (ASTM E797 style) standing on a base plane.

    Steps of the given heights (mm above the base) side by side along part +x, each
    ``step_width`` wide and ``depth`` deep, ascending toward +x (toward the projector of
    the default macro twin, so risers cast shadows onto the lower steps). Regions:
    ``base`` and ``step_<h>`` (top faces); truth: ``base_plane``, ``step_planes``
    (list of (point, normal)), ``step_heights`` ({name: height}), ``step_extents``.
    """
    steps = tuple(float(h) for h in steps)
    if not steps or min(steps) <= 0:
        raise ValueError("step heights must be positive")
    n = len(steps)
    x_start = -n * step_width / 2.0
    m = as_material(material, albedo=albedo, specular=specular, shininess=shininess)
    surfs = [_base(base_albedo)]
    regions = {"base": (0, FACE_MAIN)}
    planes, heights, extents = {}, {}, {}
    for i, h in enumerate(steps):
        name = f"step_{h:g}"
        x0 = x_start + i * step_width
        surfs.append(BoxSurface(name=name, material=m, lo=(x0, -depth / 2, 0.0),
                                hi=(x0 + step_width, depth / 2, h)))
        regions[name] = (i + 1, BOX_FACES["+z"])
        planes[name] = Truth("plane", ((x0 + step_width / 2, 0.0, h), (0.0, 0.0, 1.0)))
        heights[name] = h
        extents[name] = (x0, x0 + step_width, -depth / 2, depth / 2)
    truth = {"base_plane": Truth("plane", ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))),
             "step_heights": Truth("value", heights),
             "step_extents": Truth("value", extents),
             "up": Truth("vector", (0.0, 0.0, 1.0))}
    for k, v in planes.items():
        truth[f"plane_{k}"] = v
    return Scene("step-block", surfs, truth, regions, R=part_rotation(tilt, R),
                 t=np.asarray(center, float),
                 description=f"step block {'/'.join(f'{h:g}' for h in steps)} mm")


def square_block(center=(0.0, 0.0, STANDOFF_MM), size=30.0, height=5.0, tilt=(0.0, 0.0),
                 R=None, albedo=0.8, base_albedo=0.7, material: Material | None = None) -> Scene:
    """Raised square block (thesis 4.3.2: 5 mm high, on a flat plane). Regions ``base``,
    ``top``; truth ``height``, ``top_plane``, ``base_plane``."""
    m = as_material(material, albedo=albedo)
    s = size / 2.0
    surfs = [_base(base_albedo), BoxSurface(name="block", material=m, lo=(-s, -s, 0.0),
                                            hi=(s, s, float(height)))]
    truth = {"height": Truth("value", float(height)),
             "top_plane": Truth("plane", ((0.0, 0.0, float(height)), (0.0, 0.0, 1.0))),
             "base_plane": Truth("plane", ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))),
             "up": Truth("vector", (0.0, 0.0, 1.0))}
    return Scene("square-block", surfs, truth, {"base": (0, FACE_MAIN), "top": (1, BOX_FACES["+z"])},
                 R=part_rotation(tilt, R), t=np.asarray(center, float),
                 description=f"square block {size:g} mm, {height:g} mm high")


def gear(center=(0.0, 0.0, STANDOFF_MM), teeth=20, module=2.0, thickness=8.0, bore=6.0,
         alpha_deg=20.0, tilt=(0.0, 0.0), R=None, albedo=0.75, base_albedo=0.6,
         base=True, material: Material | None = None) -> Scene:
    """Spur gear with exact involute teeth (extruded), lying on a base plane.

    Regions ``top`` (gear face), ``base``; truth ``thickness``, ``r_pitch``, ``r_tip``,
    ``r_root``, ``axis`` (point on the gear axis at the top face).
    """
    m = as_material(material, albedo=albedo)
    g = GearSolid(name="gear", material=m, teeth=int(teeth), module=float(module),
                  alpha_deg=float(alpha_deg), z0=0.0, z1=float(thickness), bore=float(bore))
    surfs = [g]
    regions = {"top": (0, FACE_MAIN)}
    if base:
        surfs.append(_base(base_albedo))
        regions["base"] = (1, FACE_MAIN)
    truth = {"thickness": Truth("value", float(thickness)), "r_pitch": Truth("value", g.r_pitch),
             "r_tip": Truth("value", g.r_tip), "r_root": Truth("value", g.r_root),
             "axis": Truth("point", (0.0, 0.0, float(thickness))),
             "top_plane": Truth("plane", ((0.0, 0.0, float(thickness)), (0.0, 0.0, 1.0))),
             "up": Truth("vector", (0.0, 0.0, 1.0))}
    return Scene("gear", surfs, truth, regions, R=part_rotation(tilt, R),
                 t=np.asarray(center, float), description=f"gear z={teeth} m={module:g}")


def coin(center=(0.0, 0.0, STANDOFF_MM), radius=9.0, thickness=1.22, relief=0.1, seed=0,
         tilt=(0.0, 0.0), R=None, albedo=0.75, specular=0.0, shininess=50.0,
         base=True, base_albedo=0.6, material: Material | None = None) -> Scene:
    """Coin-like relief: a disc ``thickness`` thick whose face carries seeded smooth relief
    (rim, bead ring, bumps, lettering strokes; see ``relief.CoinRelief``) up to ``relief`` high (default a Canadian dime: 18 mm, 1.22 mm, ~0.1 mm relief; for
    the micro twin use e.g. ``radius=1.2, thickness=0.2, relief=0.03`` = tens of um).

    Regions ``face``, ``base``; truth ``relief``, ``thickness``, ``radius`` and
    ``height_fn`` (callable part-frame ``(x, y) -> z``, exact).
    """
    fn = CoinRelief(radius, thickness, relief, seed)
    m = as_material(material, albedo=albedo, specular=specular, shininess=shininess)
    hf = HeightFieldSolid(name="coin", material=m, height=fn,
                          h_range=(float(thickness), float(thickness + relief)), base=0.0,
                          feature=fn.feature, radius=float(radius))
    surfs = [hf]
    regions = {"face": (0, FACE_MAIN)}
    if base:
        surfs.append(_base(base_albedo))
        regions["base"] = (1, FACE_MAIN)
    truth = {"relief": Truth("value", float(relief)), "thickness": Truth("value", float(thickness)),
             "radius": Truth("value", float(radius)), "height_fn": Truth("value", hf.surface_z),
             "up": Truth("vector", (0.0, 0.0, 1.0)),
             "base_plane": Truth("plane", ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))}
    return Scene("coin", surfs, truth, regions, R=part_rotation(tilt, R),
                 t=np.asarray(center, float), description=f"coin r={radius:g} relief={relief:g} mm")


def ball_bar(center=(0.0, 0.0, STANDOFF_MM), length=60.0, radius=10.0, rod_radius=2.5,
             angle_deg=0.0, albedo=0.8, rod_albedo=0.3, background: float | None = None) -> Scene:
    """Two spheres ``length`` apart (centre to centre) joined by a rod, in the camera
    x-y plane at ``angle_deg`` from camera x. Truth ``centers`` (2, 3), ``length``, ``radius``."""
    a = math.radians(angle_deg)
    u = np.array([math.cos(a), math.sin(a), 0.0])
    c = np.asarray(center, float)
    m = Material(albedo)
    half = length / 2.0
    # rod along local z of a frame whose z = u
    Rrod = _frame_from_normal(u)
    surfs = [SphereSurface(name="ball_a", material=m, radius=radius, t=-half * u),
             SphereSurface(name="ball_b", material=m, radius=radius, t=half * u),
             CylinderSurface(name="rod", material=Material(rod_albedo), radius=rod_radius,
                             z0=-half, z1=half, R=Rrod)]
    regions = {"ball_a": (0, FACE_MAIN), "ball_b": (1, FACE_MAIN), "rod": (2, FACE_MAIN)}
    if background is not None:
        surfs.append(PlaneSurface(name="background", t=(0, 0, float(background)),
                                  material=Material(0.6)))
        regions["background"] = (3, FACE_MAIN)
    truth = {"centers": Truth("points", np.stack([-half * u, half * u])),
             "length": Truth("value", float(length)), "radius": Truth("value", float(radius))}
    return Scene("ball-bar", surfs, truth, regions, t=c,
                 description=f"ball bar {length:g} mm, balls r={radius:g}")
