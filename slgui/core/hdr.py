"""High-dynamic-range capture: merge a pattern set captured at several exposures.

Shiny metal saturates the sensor in its highlights and dark dyed plastic returns almost
no light (thesis 4.2.2, figs. 39-40): at any single exposure part of the scene is lost.
Capturing the whole pattern set at exposures ``t_1 < ... < t_n`` and merging per pixel
recovers both:

* ``mode="select"`` -- per pixel, the longest exposure at which no frame of the set is
  saturated (best signal-to-noise without clipping); one exposure per pixel, so the
  fringe phase is never mixed across exposures;
* ``mode="weighted"`` -- a per-pixel weighted mean over all unsaturated exposures with
  weights proportional to exposure (shot-noise optimal) and a hat function that fades
  levels near saturation or the floor; the weights are shared by all frames of a pixel.

Frames are rescaled to the grey levels of the longest exposure,
``(I - black) * t_ref / t_i + black``, returned as float32. Pixels saturated even at the
shortest exposure are NaN (decoding marks them invalid); :func:`decode_hdr` decodes a
merge with matching options and labels them ``saturated``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

__all__ = ["HDRMerge", "merge_exposures", "decode_hdr"]


@dataclass
class HDRMerge:
    frames: dict[str, np.ndarray]   # float32 (H, W), grey levels of the longest exposure
    exposures: tuple[float, ...]
    chosen: np.ndarray              # (H, W) int: exposure index used (select) or the
                                    # longest contributing one (weighted); -1 none
    saturated: np.ndarray           # (H, W) bool: saturated at every exposure
    sensor_max: float               # full scale of one capture (e.g. 255)
    mode: str

    @property
    def dynamic_range_gain(self) -> float:
        return self.exposures[-1] / self.exposures[0]

    def usage(self) -> dict:
        """Fraction of pixels taken from each exposure."""
        n = self.chosen.size
        return {t: float((self.chosen == i).sum() / n) for i, t in enumerate(self.exposures)}

    def decode_options(self, base=None):
        """Decode options for the merged frames: thresholds in the capture's grey levels,
        no saturation test (saturated pixels are NaN already)."""
        from .decode import DecodeOptions

        opts = base or DecodeOptions()
        bits = int(round(np.log2(self.sensor_max + 1)))
        return replace(opts, sensor_bits=bits, saturation_level=float("inf"))


def merge_exposures(captures: Sequence[Mapping[str, np.ndarray]], exposures: Sequence[float],
                    mode: str = "select", sensor_max: float | None = None,
                    saturation_level: float | None = None, black_level: float = 0.0,
                    floor: float | None = None) -> HDRMerge:
    """Merge frame sets ``captures[i]`` (``{name: frame}``) taken at ``exposures[i]``.

    ``saturation_level`` defaults to ``sensor_max`` (itself the dtype's maximum for
    integer frames); a pixel counts as saturated at an exposure if any of its frames
    reaches it. ``floor`` (default 2 % of full scale) is where the weighted mode's hat
    reaches zero at the dark end; ``black_level`` is the sensor's pedestal in DN.
    """
    if mode not in ("select", "weighted"):
        raise ValueError(f"HDR mode must be 'select' or 'weighted', got {mode!r}")
    caps = [dict(c) for c in captures]
    t = np.asarray(exposures, dtype=np.float64)
    if len(caps) != t.size or t.size < 1:
        raise ValueError(f"{len(caps)} captures for {t.size} exposures")
    if np.any(~np.isfinite(t)) or np.any(t <= 0):
        raise ValueError("exposures must be positive")
    if np.any(np.diff(t) == 0):
        raise ValueError("exposures must be distinct")
    order = np.argsort(t)
    t = t[order]
    caps = [caps[i] for i in order]
    names = list(caps[0])
    if not names:
        raise ValueError("empty capture")
    for i, c in enumerate(caps):
        if set(c) != set(names):
            raise ValueError(f"capture at exposure {t[i]:g} has different frames than the others")
    shape = np.asarray(caps[0][names[0]]).shape
    for c in caps:
        for n in names:
            if np.asarray(c[n]).shape != shape:
                raise ValueError(f"frame {n!r} sizes differ between exposures")
    sample = np.asarray(caps[0][names[0]])
    if sensor_max is None:
        if sample.dtype.kind in "ui":
            sensor_max = float(np.iinfo(sample.dtype).max)
        else:
            raise ValueError("float frames: give sensor_max (the full scale of one capture)")
    sat = float(sensor_max if saturation_level is None else saturation_level)
    lo = 0.02 * sensor_max if floor is None else float(floor)

    # per exposure: max over the set (saturation) and the hat weight of the pixel
    maxes = []
    for c in caps:
        m = np.asarray(c[names[0]]).astype(np.float32)
        for n in names[1:]:
            np.maximum(m, np.asarray(c[n]), out=m)
        maxes.append(m)
    unsat = np.stack([m < sat for m in maxes])          # (E, H, W)
    none_ok = ~unsat.any(0)
    t_ref = t[-1]
    scale = (t_ref / t).astype(np.float32)
    out: dict[str, np.ndarray] = {}
    if mode == "select":
        # longest unsaturated exposure: the last True along E
        rev = unsat[::-1]
        chosen = (t.size - 1 - np.argmax(rev, axis=0)).astype(np.int32)
        chosen[none_ok] = -1
        pick = np.clip(chosen, 0, t.size - 1)
        for n in names:
            stack = np.stack([(np.asarray(c[n], np.float32) - black_level) * s + black_level
                              for c, s in zip(caps, scale)])
            v = np.take_along_axis(stack, pick[None], axis=0)[0]
            v[none_ok] = np.nan
            out[n] = v.astype(np.float32)
    else:
        w = []
        for m, ti, ok in zip(maxes, t, unsat):
            # hat: 0 at the floor and at saturation, 1 in between (linear ramps of 10 %)
            up = np.clip((m - lo) / (0.1 * sensor_max), 0, 1)
            down = np.clip((sat - m) / (0.1 * sensor_max), 0, 1)
            w.append(np.where(ok, np.maximum(up * down, 1e-3) * ti, 0.0).astype(np.float32))
        W = np.stack(w)
        Wsum = W.sum(0)
        chosen = np.where(none_ok, -1, t.size - 1 - np.argmax((W > 0)[::-1], axis=0)).astype(np.int32)
        with np.errstate(invalid="ignore", divide="ignore"):
            for n in names:
                acc = np.zeros(shape, np.float32)
                for c, s, wi in zip(caps, scale, W):
                    acc += wi * ((np.asarray(c[n], np.float32) - black_level) * s + black_level)
                v = acc / Wsum
                v[none_ok] = np.nan
                out[n] = v.astype(np.float32)
    return HDRMerge(frames=out, exposures=tuple(float(x) for x in t), chosen=chosen,
                    saturated=none_ok, sensor_max=float(sensor_max), mode=mode)


def decode_hdr(ps, merge: HDRMerge, options=None):
    """Decode merged frames; pixels saturated at every exposure are labelled ``saturated``."""
    from .decode import decode

    corr = decode(ps, merge.frames, merge.decode_options(options))
    sat = merge.saturated
    masks = dict(corr.masks)
    masks["saturated"] = masks.get("saturated", np.zeros_like(sat)) | sat
    for k in masks:
        if k != "saturated":
            masks[k] = masks[k] & ~sat
    valid = corr.valid & ~sat
    coords = {k: np.where(valid, v, np.nan).astype(np.float32) for k, v in corr.coords.items()}
    cv = {k: v & ~sat for k, v in corr.channel_valid.items()}
    return replace(corr, coords=coords, valid=valid, channel_valid=cv, masks=masks)
