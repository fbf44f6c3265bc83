"""Acceptance test in the style of VDI/VDE 2634 part 2 (optical 3D systems, area scanning).

Quantities, each the worst value over its positions, against a maximum permissible error
(MPE) of the system's specification:

* ``PF`` -- probing error (form): range of the radial distances of the points from the
  Gaussian (least-squares) best-fit sphere with free radius; sphere of diameter
  0.1-0.2 L0 measured at >= 10 positions spread through the volume;
* ``PS`` -- probing error (size): measured minus calibrated sphere diameter (same scans);
* ``SD`` -- sphere-spacing error: measured minus calibrated centre distance of a ball bar
  of length >= 0.3 L0 at 7 positions (the 4 space diagonals and 3 face diagonals);
* ``F`` -- flatness measurement error: range of the signed distances from the best-fit
  plane of a plane of length >= 0.5 L0 at 6 positions (three depths, two tilts).

``L0`` is the diagonal of the measuring volume. Before each fit, up to 0.3 % of the points
with the largest residuals may be excluded (the standard's outlier allowance).

The runner takes ``measure_*`` callables (scanner + segmentation), so the same code runs
on the digital twin and on real scans: ``measure_sphere(center) -> points (N, 3)``,
``measure_ballbar(center, direction) -> (points_a, points_b)``,
``measure_plane(center, normal) -> points``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .fit import fit_plane, fit_sphere

__all__ = ["OUTLIER_FRACTION", "MeasuringVolume", "Limits", "Artefacts", "TestRow",
           "AcceptanceResult", "sphere_positions", "ballbar_positions", "plane_positions",
           "probe_sphere", "sphere_spacing", "flatness", "run_acceptance", "check_artefacts"]

OUTLIER_FRACTION = 0.003


@dataclass(frozen=True)
class MeasuringVolume:
    """Box of ``size`` (x, y, z) mm centred on ``center`` (camera frame)."""

    size: tuple[float, float, float]
    center: tuple[float, float, float]

    def __post_init__(self):
        if len(self.size) != 3 or min(self.size) <= 0:
            raise ValueError(f"measuring volume size must be 3 positive lengths, got {self.size}")

    @property
    def L0(self) -> float:
        return float(np.linalg.norm(self.size))

    @property
    def half(self) -> np.ndarray:
        return np.asarray(self.size, float) / 2


@dataclass(frozen=True)
class Limits:
    """MPE values (mm): ``|PS| <= ps`` etc."""

    pf: float
    ps: float
    sd: float
    f: float


@dataclass(frozen=True)
class Artefacts:
    sphere_diameter: float          # calibrated
    ballbar_length: float           # calibrated centre distance
    ballbar_diameter: float
    plane_length: float             # longest side of the plane's measured area


def check_artefacts(vol: MeasuringVolume, art: Artefacts) -> list[str]:
    """The standard's size rules; returns the violations (empty = conforming)."""
    L0 = vol.L0
    bad = []
    if not 0.1 * L0 - 1e-9 <= art.sphere_diameter <= 0.2 * L0 + 1e-9:
        bad.append(f"sphere diameter {art.sphere_diameter:g} mm is outside 0.1-0.2 L0 "
                   f"({0.1 * L0:.3g}-{0.2 * L0:.3g} mm)")
    if art.ballbar_length < 0.3 * L0 - 1e-9:
        bad.append(f"ball bar {art.ballbar_length:g} mm is shorter than 0.3 L0 ({0.3 * L0:.3g} mm)")
    if art.plane_length < 0.5 * L0 - 1e-9:
        bad.append(f"plane {art.plane_length:g} mm is shorter than 0.5 L0 ({0.5 * L0:.3g} mm)")
    return bad


def sphere_positions(vol: MeasuringVolume, radius: float, n: int = 10) -> list[np.ndarray]:
    """``n >= 10`` sphere centres spread through the volume: the 8 corners (inset by the
    radius), the centre, then face centres."""
    if n < 10:
        raise ValueError("VDI/VDE 2634-2 asks for at least 10 sphere positions")
    h = np.maximum(vol.half - radius, 0.0)
    c = np.asarray(vol.center, float)
    pts = [c + h * np.array(s) for s in
           [(-1, -1, -1), (1, -1, -1), (-1, 1, -1), (1, 1, -1), (-1, -1, 1), (1, -1, 1),
            (-1, 1, 1), (1, 1, 1)]]
    pts.append(c.copy())
    faces = [(0, 0, -1), (0, 0, 1), (-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0)]
    k = 0
    while len(pts) < n:
        pts.append(c + h * np.array(faces[k % 6]) * (0.5 if k >= 6 else 1.0))
        k += 1
    return pts[:n]


def ballbar_positions(vol: MeasuringVolume, length: float, radius: float
                      ) -> list[tuple[np.ndarray, np.ndarray]]:
    """7 ``(center, unit direction)``: the 4 space diagonals and 3 face diagonals of the
    volume (the bar centred; directions scaled so the balls stay inside)."""
    c = np.asarray(vol.center, float)
    sx, sy, sz = vol.size
    dirs = [(sx, sy, sz), (-sx, sy, sz), (sx, -sy, sz), (-sx, -sy, sz),   # space diagonals
            (sx, sy, 0.0), (-sx, sy, 0.0), (sx, 0.0, sz)]                 # face diagonals
    out = []
    for d in dirs:
        d = np.asarray(d, float)
        d /= np.linalg.norm(d)
        reach = 0.5 * length + radius
        lim = vol.half / np.maximum(np.abs(d), 1e-12)
        if reach > lim.min() + 1e-9:
            raise ValueError(f"ball bar ({length:g} mm + balls) does not fit the volume along "
                             f"{np.round(d, 3).tolist()}")
        out.append((c.copy(), d))
    return out


def plane_positions(vol: MeasuringVolume, tilt_deg: float = 10.0
                    ) -> list[tuple[np.ndarray, np.ndarray]]:
    """6 ``(center, normal)``: near/middle/far depths, each tilted about x and about y."""
    c = np.asarray(vol.center, float)
    dz = 0.35 * vol.size[2]
    t = math.radians(tilt_deg)
    out = []
    for z in (-dz, 0.0, dz):
        for ax in ("x", "y"):
            n = (np.array([0.0, math.sin(t), -math.cos(t)]) if ax == "x"
                 else np.array([math.sin(t), 0.0, -math.cos(t)]))
            out.append((c + [0.0, 0.0, z], n))
    return out


def probe_sphere(points, calibrated_diameter: float,
                 fraction: float = OUTLIER_FRACTION) -> dict:
    """PF and PS of one sphere scan."""
    f = fit_sphere(points, exclude_fraction=fraction)
    return {"PF": f.form_range, "PS": f.diameter - calibrated_diameter, "diameter": f.diameter,
            "center": f.center, "rms": f.rms, "points": f.n_points, "excluded": f.n_excluded}


def sphere_spacing(points_a, points_b, calibrated_length: float,
                   fraction: float = OUTLIER_FRACTION) -> dict:
    """SD of one ball-bar scan (free-radius sphere fits of both balls)."""
    fa = fit_sphere(points_a, exclude_fraction=fraction)
    fb = fit_sphere(points_b, exclude_fraction=fraction)
    L = float(np.linalg.norm(fa.center - fb.center))
    return {"SD": L - calibrated_length, "length": L, "points": fa.n_points + fb.n_points,
            "excluded": fa.n_excluded + fb.n_excluded}


def flatness(points, fraction: float = OUTLIER_FRACTION) -> dict:
    """F of one plane scan."""
    f = fit_plane(points, exclude_fraction=fraction)
    return {"F": f.flatness, "rms": f.rms, "points": f.n_points, "excluded": f.n_excluded}


@dataclass(frozen=True)
class TestRow:
    quantity: str
    position: int
    pose: str
    value: float
    limit: float
    points: int
    excluded: int

    @property
    def passed(self) -> bool:
        return abs(self.value) <= self.limit


@dataclass
class AcceptanceResult:
    volume: MeasuringVolume
    artefacts: Artefacts
    limits: Limits
    rows: list[TestRow] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def worst(self, quantity: str) -> TestRow:
        rows = [r for r in self.rows if r.quantity == quantity]
        if not rows:
            raise ValueError(f"no {quantity} measurements")
        return max(rows, key=lambda r: abs(r.value))

    @property
    def quantities(self) -> list[str]:
        return [q for q in ("PF", "PS", "SD", "F") if any(r.quantity == q for r in self.rows)]

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.rows) and bool(self.rows)

    def summary(self) -> dict:
        out = {}
        for q in self.quantities:
            w = self.worst(q)
            out[q] = {"value": w.value, "limit": w.limit, "passed": all(
                r.passed for r in self.rows if r.quantity == q), "position": w.position,
                "positions": sum(r.quantity == q for r in self.rows)}
        return out

    def to_dict(self) -> dict:
        return {"L0": self.volume.L0, "volume": {"size": list(self.volume.size),
                                                 "center": list(self.volume.center)},
                "artefacts": dict(self.artefacts.__dict__), "limits": dict(self.limits.__dict__),
                "passed": self.passed, "summary": self.summary(), "notes": list(self.notes),
                "rows": [dict(r.__dict__, passed=r.passed) for r in self.rows]}


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:.1f}" for x in v) + ")"


def run_acceptance(vol: MeasuringVolume, art: Artefacts, limits: Limits,
                   measure_sphere: Callable | None = None,
                   measure_ballbar: Callable | None = None,
                   measure_plane: Callable | None = None, n_spheres: int = 10,
                   fraction: float = OUTLIER_FRACTION,
                   progress: Callable[[str, int, int], None] | None = None) -> AcceptanceResult:
    """Run the tests whose ``measure_*`` callable is given."""
    res = AcceptanceResult(volume=vol, artefacts=art, limits=limits)
    res.notes.extend(check_artefacts(vol, art))
    if measure_sphere is not None:
        r = art.sphere_diameter / 2
        poss = sphere_positions(vol, r, n_spheres)
        for i, c in enumerate(poss):
            m = probe_sphere(measure_sphere(c), art.sphere_diameter, fraction)
            res.rows.append(TestRow("PF", i + 1, _fmt(c), m["PF"], limits.pf, m["points"],
                                    m["excluded"]))
            res.rows.append(TestRow("PS", i + 1, _fmt(c), m["PS"], limits.ps, m["points"],
                                    m["excluded"]))
            if progress:
                progress("sphere", i + 1, len(poss))
    if measure_ballbar is not None:
        poss = ballbar_positions(vol, art.ballbar_length, art.ballbar_diameter / 2)
        for i, (c, d) in enumerate(poss):
            a, b = measure_ballbar(c, d)
            m = sphere_spacing(a, b, art.ballbar_length, fraction)
            res.rows.append(TestRow("SD", i + 1, f"dir {_fmt(d * 100)} %", m["SD"], limits.sd,
                                    m["points"], m["excluded"]))
            if progress:
                progress("ball bar", i + 1, len(poss))
    if measure_plane is not None:
        poss = plane_positions(vol)
        for i, (c, n) in enumerate(poss):
            m = flatness(measure_plane(c, n), fraction)
            res.rows.append(TestRow("F", i + 1, f"{_fmt(c)} n {_fmt(n * 100)} %", m["F"],
                                    limits.f, m["points"], m["excluded"]))
            if progress:
                progress("plane", i + 1, len(poss))
    if not res.rows:
        raise ValueError("acceptance test: no measurement callable given")
    return res
