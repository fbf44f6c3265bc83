"""Verification of a fresh calibration (Qt-free): scan a known target, measure the error.

``plane``: least-squares plane through the reconstruction (VDI/VDE 2634-2 style, 0.3 %
outlier allowance) -> RMS and flatness; ``step``: the certified step heights above the
base plane (thesis Table 5). Both return a dict (numbers for the rig file's metadata, and
under ``_map`` the per-pixel residual/height map for display).
"""
from __future__ import annotations

import re

import numpy as np

from ...core.evaluate.fit import fit_plane
from ...core.evaluate.step_block import analyze_step_block, segment_steps
from ...core.decode import DecodeOptions
from ...core.pipeline import ReconstructOptions, reconstruct

__all__ = ["TARGETS", "parse_heights", "step_names", "verify_scan"]

TARGETS = {"plane": "flat plane", "step": "step block"}


def parse_heights(text: str) -> tuple[float, ...]:
    """``"1, 2.5, 5"`` -> (1.0, 2.5, 5.0) certified step heights in mm."""
    parts = [p for p in re.split(r"[,;\s]+", text or "") if p]
    try:
        hs = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(f"step heights must be numbers in mm separated by commas, got "
                         f"{text!r}") from None
    if not hs or min(hs) <= 0:
        raise ValueError("give the certified step heights (mm, > 0), e.g. 1, 2.5, 5")
    return hs


def step_names(heights) -> dict[str, float]:
    return {f"step_{h:g}": float(h) for h in heights}


def verify_scan(rig, ps, frames, target: str = "plane", heights=(1.0, 2.5, 5.0),
                sensor_bits: int = 8) -> dict:
    """Reconstruct ``frames`` with ``rig`` and evaluate them against ``target``."""
    opts = ReconstructOptions(decode=DecodeOptions(sensor_bits=int(sensor_bits)))
    res = reconstruct(rig, ps, frames, opts)
    v = res.valid & np.isfinite(res.points).all(axis=-1)
    n = int(v.sum())
    if n < 100:
        raise ValueError(f"the verification scan reconstructed only {n} points: is the target "
                         "in view and lit?")
    out: dict = {"target": target, "points": n,
                 "coverage": float(v.mean())}
    if target == "plane":
        fit = fit_plane(res.points[v], exclude_fraction=0.003)
        m = np.full(v.shape, np.nan)
        m[v] = fit.distance(res.points[v])
        out.update(rms_mm=fit.rms, flatness_mm=fit.flatness, std_mm=fit.std,
                   excluded=fit.n_excluded, _map=m, _map_label="distance from the fitted plane")
        return out
    if target != "step":
        raise ValueError(f"unknown verification target {target!r}")
    cert = step_names(heights)
    base_mask, masks = segment_steps(res.points, v, cert)
    sb = analyze_step_block(res.points, v, cert, base_mask=base_mask, step_masks=masks)
    base = fit_plane(res.points[base_mask], exclude_fraction=0.003)
    m = np.full(v.shape, np.nan)
    m[v] = base.distance(res.points[v])
    steps = [s.to_dict() for s in sb.steps]
    errs = [abs(s["error_mm"]) for s in steps if np.isfinite(s["error_mm"])]
    out.update(base_rms_mm=sb.base_rms, steps=steps,
               max_step_error_mm=max(errs) if errs else float("nan"),
               rms_mm=float(np.sqrt(np.mean(np.square(errs)))) if errs else float("nan"),
               _map=m, _map_label="height above the base plane")
    return out
