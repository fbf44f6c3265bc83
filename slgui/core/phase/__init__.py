"""Wrapped phase from N-step phase-shifted frames (thesis eq. 6)."""
from .nstep import TWO_PI, WrappedPhase, phase_noise_bound, wrapped_phase

__all__ = ["TWO_PI", "WrappedPhase", "phase_noise_bound", "wrapped_phase"]
