"""Camera sensor of the twin: photo-electrons, shot and read noise, dark signal, gain,
full well, black level, quantisation (thesis 5.2.2, eqs 28-31 use the same quantities:
full-well capacity ``e_F``, dark noise ``eps_D``, readout noise ``eps_R``, ADC bits ``b``).

Signal chain of one pixel (electrons ``e``, digital numbers ``DN``)::

    e_mean = irradiance * signal_e * exposure * prnu + dark_current_e * exposure
    e      = Poisson(e_mean) + Normal(0, read_noise_e)      (shot + read noise)
    DN     = clip(round(e / gain + black_level), 0, 2**bits - 1)

``irradiance`` is relative: 1.0 is a white Lambertian albedo-1 surface lit by full
projector white at normal incidence at the reference distance. The gain defaults to
``full_well / max_DN`` so the ADC range spans the well. Shot noise is drawn exactly
(Poisson) below 64 e- and as a normal of variance ``e_mean`` above (``shot="auto"``: the
two agree there to a skewness of < 0.13 that read noise and quantisation bury), or
exactly everywhere with ``shot="poisson"``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .kernels import adc

__all__ = ["SensorModel", "SHOT_MODES"]

SHOT_MODES = ("auto", "poisson", "gaussian", "off")
_POISSON_BELOW = 64.0


@dataclass(frozen=True)
class SensorModel:
    bit_depth: int = 8
    full_well_e: float = 20000.0
    read_noise_e: float = 12.0
    gain_e_per_dn: float | None = None
    black_level: float = 0.01          # pedestal as a fraction of full scale
    dark_current_e: float = 5.0        # mean dark electrons per unit exposure
    signal_e: float | None = None      # e- for irradiance 1 at exposure 1 (default 0.6 FW)
    prnu: float = 0.0                  # pixel response non-uniformity (relative std)
    shot: str = "auto"
    quantize: bool = True

    def __post_init__(self):
        if self.bit_depth not in (8, 10, 12, 14, 16):
            raise ValueError(f"sensor bit depth must be 8, 10, 12, 14 or 16, got {self.bit_depth}")
        if not self.full_well_e > 0:
            raise ValueError("full well must be > 0 electrons")
        if not self.read_noise_e >= 0 or not self.dark_current_e >= 0:
            raise ValueError("read noise and dark current must be >= 0")
        if self.gain_e_per_dn is not None and not self.gain_e_per_dn > 0:
            raise ValueError("gain must be > 0 e-/DN")
        if not 0 <= self.black_level < 0.5:
            raise ValueError("black level must be a fraction of full scale in [0, 0.5)")
        if self.signal_e is not None and not self.signal_e >= 0:
            raise ValueError("signal_e must be >= 0")
        if not 0 <= self.prnu < 0.5:
            raise ValueError("prnu must be a relative std in [0, 0.5)")
        if self.shot not in SHOT_MODES:
            raise ValueError(f"shot noise mode must be one of {SHOT_MODES}, got {self.shot!r}")

    def with_(self, **kw) -> "SensorModel":
        return replace(self, **kw)

    # -- derived -----------------------------------------------------------------------
    @property
    def max_dn(self) -> int:
        return (1 << self.bit_depth) - 1

    @property
    def gain(self) -> float:
        """Electrons per DN."""
        return self.gain_e_per_dn if self.gain_e_per_dn is not None else self.full_well_e / self.max_dn

    @property
    def black_dn(self) -> float:
        return self.black_level * self.max_dn

    @property
    def white_e(self) -> float:
        return 0.6 * self.full_well_e if self.signal_e is None else self.signal_e

    @property
    def dtype(self):
        return np.uint8 if self.bit_depth <= 8 else np.uint16

    def dn_of_electrons(self, e) -> np.ndarray:
        return np.asarray(e) / self.gain + self.black_dn

    def electrons_of_dn(self, dn) -> np.ndarray:
        return (np.asarray(dn, float) - self.black_dn) * self.gain

    def noise_var_dn(self, mean_dn) -> np.ndarray:
        """Predicted temporal variance (DN^2) at a mean level: shot + read + quantisation."""
        e = np.maximum(self.electrons_of_dn(mean_dn), 0.0)
        shot = 0.0 if self.shot == "off" else e
        var = (shot + self.read_noise_e ** 2) / self.gain ** 2
        return var + (1.0 / 12.0 if self.quantize else 0.0)

    def prnu_map(self, shape, seed) -> np.ndarray | None:
        if self.prnu == 0:
            return None
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5052_4E55]))
        return (1.0 + self.prnu * rng.standard_normal(shape)).astype(np.float32)

    # -- exposure ----------------------------------------------------------------------
    def mean_electrons(self, irradiance: np.ndarray, exposure: float,
                       prnu_map: np.ndarray | None = None) -> np.ndarray:
        e = irradiance.astype(np.float32) * np.float32(self.white_e * exposure)
        if prnu_map is not None:
            e *= prnu_map
        if self.dark_current_e:
            e += np.float32(self.dark_current_e * exposure)
        return e

    def expose(self, irradiance: np.ndarray, exposure: float, rng: np.random.Generator,
               prnu_map: np.ndarray | None = None) -> np.ndarray:
        """Relative irradiance (H, W) -> digital frame (uint8 / uint16, or float32 DN if
        ``quantize`` is off)."""
        if not exposure >= 0:
            raise ValueError(f"exposure must be >= 0, got {exposure}")
        lam = self.mean_electrons(irradiance, exposure, prnu_map)
        np.maximum(lam, 0.0, out=lam)
        shape = lam.shape
        lam = lam.ravel()
        r = float(self.read_noise_e)
        none = np.zeros(1, np.float32)
        out = np.empty(lam.size, np.float32 if not self.quantize else self.dtype)
        args = (float(self.full_well_e), 1.0 / self.gain, float(self.black_dn), self.max_dn,
                bool(self.quantize))
        if self.shot == "off":
            z = rng.standard_normal(lam.size, dtype=np.float32) if r else none
            adc(lam, z, none, 0, r, *args, out)
        elif self.shot == "poisson":
            counts = rng.poisson(lam).astype(np.float32)
            z = rng.standard_normal(lam.size, dtype=np.float32) if r else none
            adc(lam, z, counts, 2, r, *args, out)
        else:
            # shot + read noise in one normal draw; "auto" redraws dim pixels exactly
            z = rng.standard_normal(lam.size, dtype=np.float32)
            adc(lam, z, none, 1, r, *args, out)
            if self.shot == "auto":
                low = np.nonzero(lam < _POISSON_BELOW)[0]
                if low.size:
                    counts = rng.poisson(lam[low]).astype(np.float32)
                    sub = np.empty(low.size, out.dtype)
                    adc(lam[low], z[low], counts, 2, r, *args, sub)
                    out[low] = sub
        return out.reshape(shape)
