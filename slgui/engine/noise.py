"""Noise handling in the acquisition path (thesis 5.3.2) and HDR exposure fusion.

* **Dark current**: "completely dark images were captured at each exposure time and the
  intensities were recorded into a LUT; at each exposure time, the true captured images
  were obtained by subtracting the dark noise images" -> :class:`DarkTable`.
* **Shot noise**: "multiple (ten) images of the same projected pattern were captured and
  averaged" -> :func:`average_frames` (the scan's ``averages``).
* **Read-out noise**: "a read out noise mask is determined by subtracting the first image
  with the average of the ten images" -> :func:`read_noise_map` / :func:`noisy_pixels`.
* **Pixel non-uniformity**: flat-field correction from dark and bright fields with a
  per-pixel gain -> :class:`FlatField` (the thesis used the camera's built-in FFC).

:func:`fuse_hdr` merges pattern sets taken at several exposures: per pixel, the longest
exposure whose frames stay below saturation, scaled to the longest exposure's units.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

__all__ = ["DarkTable", "FlatField", "NoiseProfile", "average_frames", "read_noise_map",
           "noisy_pixels", "fuse_hdr"]


def average_frames(frames: Sequence[np.ndarray]) -> np.ndarray:
    """Mean of N frames of one pattern (float32) - shot noise drops by sqrt(N)."""
    if not len(frames):
        raise ValueError("average_frames needs at least one frame")
    acc = np.zeros(np.asarray(frames[0]).shape, np.float64)
    for f in frames:
        if np.asarray(f).shape != acc.shape:
            raise ValueError("frames to average differ in shape")
        acc += f
    return (acc / len(frames)).astype(np.float32)


def read_noise_map(frames: Sequence[np.ndarray]) -> np.ndarray:
    """Thesis 5.3.2 read-out noise mask: ``|first frame - mean of the N frames|`` (float32)."""
    if len(frames) < 2:
        raise ValueError("a read-noise map needs at least two frames of the same pattern")
    return np.abs(np.asarray(frames[0], np.float32) - average_frames(frames))


def noisy_pixels(noise_map: np.ndarray, k: float = 5.0, floor: float = 0.5) -> np.ndarray:
    """Pixels whose read-noise map exceeds ``k`` robust sigmas (MAD) of the map (bool)."""
    m = np.asarray(noise_map, np.float32)
    med = float(np.median(m))
    mad = float(np.median(np.abs(m - med))) * 1.4826
    return m > med + k * max(mad, floor)


@dataclass
class DarkTable:
    """Mean dark frame per exposure time (µs); other exposures interpolate linearly."""

    frames: dict = field(default_factory=dict)     # exposure_us -> float32 (H, W)

    def add(self, exposure_us: float, dark: np.ndarray) -> None:
        d = np.asarray(dark, np.float32)
        if self.frames:
            shape = next(iter(self.frames.values())).shape
            if d.shape != shape:
                raise ValueError(f"dark frame shape {d.shape} differs from the table's {shape}")
        self.frames[float(exposure_us)] = d

    @property
    def exposures_us(self) -> tuple[float, ...]:
        return tuple(sorted(self.frames))

    def dark_for(self, exposure_us: float) -> np.ndarray:
        """Dark frame at ``exposure_us`` (dark signal = offset + rate * t between entries)."""
        if not self.frames:
            raise ValueError("dark table is empty: capture dark frames first")
        e = float(exposure_us)
        ex = self.exposures_us
        if e in self.frames:
            return self.frames[e]
        if len(ex) == 1:
            return self.frames[ex[0]]
        i = int(np.searchsorted(ex, e))
        i = min(max(i, 1), len(ex) - 1)
        a, b = ex[i - 1], ex[i]
        w = (e - a) / (b - a)
        return ((1 - w) * self.frames[a] + w * self.frames[b]).astype(np.float32)

    def subtract(self, frame: np.ndarray, exposure_us: float) -> np.ndarray:
        return np.maximum(np.asarray(frame, np.float32) - self.dark_for(exposure_us), 0.0)

    def to_arrays(self) -> dict:
        return {f"dark_{e:g}": f for e, f in self.frames.items()}

    @classmethod
    def from_arrays(cls, arrays: dict) -> "DarkTable":
        t = cls()
        for k, v in arrays.items():
            if k.startswith("dark_"):
                t.add(float(k[5:]), v)
        return t


@dataclass
class FlatField:
    """Per-pixel gain ``mean(B - D) / (B - D)`` from a bright field B and dark field D."""

    gain: np.ndarray

    @classmethod
    def from_frames(cls, bright: np.ndarray, dark: np.ndarray | float = 0.0,
                    min_signal: float = 1.0) -> "FlatField":
        sig = np.asarray(bright, np.float32) - np.asarray(dark, np.float32)
        ok = sig > min_signal
        if ok.mean() < 0.5:
            raise ValueError("flat field: bright field too dark on most pixels "
                             "(use a brighter uniform target or a longer exposure)")
        ref = float(np.mean(sig[ok]))
        gain = np.ones_like(sig, np.float32)
        gain[ok] = ref / sig[ok]
        return cls(gain.astype(np.float32))

    def apply(self, frame: np.ndarray) -> np.ndarray:
        f = np.asarray(frame, np.float32)
        if f.shape != self.gain.shape:
            raise ValueError(f"flat field is {self.gain.shape}, frame is {f.shape}")
        return f * self.gain


@dataclass
class NoiseProfile:
    """Dark table and flat field of one camera (captured by the noise sequences)."""

    dark: DarkTable | None = None
    flat: FlatField | None = None

    def correct(self, frame: np.ndarray, exposure_us: float, dark: bool = True,
                flat: bool = True) -> np.ndarray:
        out = np.asarray(frame, np.float32)
        if dark and self.dark is not None and self.dark.frames:
            out = self.dark.subtract(out, exposure_us)
        if flat and self.flat is not None:
            out = self.flat.apply(out)
        return out


def fuse_hdr(sets: Sequence[tuple[float, dict, np.ndarray]], saturation_dn: float) -> tuple[dict, np.ndarray]:
    """Merge pattern sets taken at several exposures.

    ``sets``: ``(exposure_us, frames_by_name, raw_max)`` where ``raw_max`` is the per-pixel
    maximum over the *raw* frames of that exposure (saturation test). Per pixel the longest
    unsaturated exposure wins; values are scaled to the longest exposure. Returns
    ``(fused_frames, chosen_exposure_index)``; pixels saturated at every exposure take
    the shortest one.
    """
    if not sets:
        raise ValueError("fuse_hdr needs at least one exposure")
    order = sorted(range(len(sets)), key=lambda k: sets[k][0])
    e_ref = sets[order[-1]][0]
    names = list(sets[order[0]][1])
    shape = np.asarray(sets[order[0]][2]).shape
    chosen = np.full(shape, order[0], np.int16)
    for k in order[1:]:                       # longer exposures override where unsaturated
        ok = np.asarray(sets[k][2]) < saturation_dn
        chosen[ok] = k
    fused = {}
    for n in names:
        out = np.zeros(shape, np.float32)
        for k in order:
            sel = chosen == k
            if sel.any():
                out[sel] = np.asarray(sets[k][1][n], np.float32)[sel] * np.float32(e_ref / sets[k][0])
        fused[n] = out
    return fused, chosen
