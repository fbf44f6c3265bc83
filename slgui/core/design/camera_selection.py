"""Camera selection error for capturing projected patterns (thesis eqs. 28-31).

The camera's usable electrons (full well ``e_F`` minus dark noise ``eps_D`` and readout
noise ``eps_R``) are spread over its ADC levels (eq. 28, the smallest intensity unit
``e_Cmin``) and over the projector's grey levels (eq. 29, electrons per projected grey
level ``e_Cmax/P``). The noise expressed in projector grey levels is the hardware error
``eps_max`` (eq. 30); dividing by the quantum efficiency at the working wavelength gives
``eps_max(lambda)`` (eq. 31). Smaller is better; 100 % means the noise equals one
projected grey level.

The extracted thesis text lost the numeric columns of its camera comparison (Table 13)
except the final ``eps_max(lambda)`` percentages, so the cameras' dark noise cannot be
recovered from it; :func:`rank_cameras` ranks any list of candidates.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["CameraSpec", "CameraError", "camera_error", "rank_cameras"]


@dataclass(frozen=True)
class CameraSpec:
    name: str
    full_well_e: float          # e_F, electrons
    dark_noise_e: float         # eps_D, electrons (RMS)
    readout_noise_e: float      # eps_R, electrons (RMS)
    adc_bits: int               # b
    quantum_efficiency: float   # eta(lambda), 0..1 at the working wavelength

    def __post_init__(self):
        for key in ("full_well_e", "dark_noise_e", "readout_noise_e", "quantum_efficiency"):
            v = float(getattr(self, key))
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"camera {self.name!r}: {key} must be >= 0, got {v!r}")
        if not 0 < self.quantum_efficiency <= 1:
            raise ValueError(f"camera {self.name!r}: quantum efficiency must be in (0, 1]")
        if not 1 <= int(self.adc_bits) <= 32:
            raise ValueError(f"camera {self.name!r}: ADC bits must be 1..32")
        if self.full_well_e <= self.dark_noise_e + self.readout_noise_e:
            raise ValueError(f"camera {self.name!r}: full well must exceed the noise")


@dataclass(frozen=True)
class CameraError:
    name: str
    e_cmin: float               # eq. 28, electrons per ADC level
    e_cmax_per_level: float     # eq. 29, electrons per projector grey level
    eps_max: float              # eq. 30, fraction of a projector grey level
    eps_max_lambda: float       # eq. 31


def camera_error(cam: CameraSpec, projector_levels: int = 256) -> CameraError:
    """Eqs. 28-31 for one camera and a projector with ``projector_levels`` grey levels."""
    if int(projector_levels) < 2:
        raise ValueError(f"projector grey levels must be >= 2, got {projector_levels}")
    usable = cam.full_well_e - cam.dark_noise_e - cam.readout_noise_e
    e_cmin = usable / 2 ** int(cam.adc_bits)                          # eq. 28
    e_per_level = usable / int(projector_levels)                      # eq. 29
    eps = (cam.dark_noise_e + cam.readout_noise_e) / e_per_level      # eq. 30
    return CameraError(name=cam.name, e_cmin=e_cmin, e_cmax_per_level=e_per_level,
                       eps_max=eps, eps_max_lambda=eps / cam.quantum_efficiency)  # eq. 31


def rank_cameras(cams, projector_levels: int = 256) -> list[CameraError]:
    """All candidates' errors, best (smallest ``eps_max(lambda)``) first."""
    cams = list(cams)
    if not cams:
        raise ValueError("no cameras to rank")
    return sorted((camera_error(c, projector_levels) for c in cams),
                  key=lambda e: e.eps_max_lambda)
