"""Number-theoretic (Chinese remainder theorem) unwrapping, thesis 4.3.3, eqs. 20-22.

Two fringe sets have relatively prime periods ``l1``, ``l2`` (in units of ``unit`` pixels).
Their wrapped phases give residues ``r_i = l_i phi_i / 2pi`` of the coordinate ``x`` (in
units) modulo ``l_i``. The CRT coefficients ``e_i`` satisfy ``e_i = 1 (mod l_i)`` and
``e_i = 0 (mod l_j)`` (eqs. 20-21), and ``x = sum a_i e_i mod l1 l2`` (eq. 22) for integer
residues ``a_i``.

The thesis notes the method resolves integers only and added fractions back, which jumps
by one where the rounding flips (its Fig. 47a). Here the common fractional part ``f`` is
estimated first as the circular mean of ``frac(r1)`` and ``frac(r2)``; the residues
``a_i = round(r_i - f)`` are then consistent integers and ``x = CRT(a) + f`` has no jumps.
A pixel whose two fractions disagree by more than ``tol`` units is flagged as failed.
"""
from __future__ import annotations

import math

import numpy as np

from ..phase.nstep import TWO_PI

__all__ = ["crt_coefficients", "crt_unwrap"]


def crt_coefficients(l1: int, l2: int) -> tuple[int, int]:
    """``e1, e2`` with ``e1 = 1 mod l1, 0 mod l2`` and ``e2 = 0 mod l1, 1 mod l2`` (eqs. 20-21)."""
    if math.gcd(l1, l2) != 1:
        raise ValueError(f"CRT periods {l1} and {l2} are not relatively prime")
    e1 = l2 * pow(l2, -1, l1)
    e2 = l1 * pow(l1, -1, l2)
    return e1 % (l1 * l2), e2 % (l1 * l2)


def crt_unwrap(phase1: np.ndarray, phase2: np.ndarray, l1: int, l2: int, unit: float = 1.0,
               tol: float = 0.35) -> tuple[np.ndarray, np.ndarray]:
    """Absolute coordinate in pixels and a failure mask from two coprime-period phases."""
    e1, e2 = crt_coefficients(l1, l2)
    L = l1 * l2
    r1 = phase1.astype(np.float64) * (l1 / TWO_PI)
    r2 = phase2.astype(np.float64) * (l2 / TWO_PI)
    f1 = r1 - np.floor(r1)
    f2 = r2 - np.floor(r2)
    z = np.exp(1j * TWO_PI * f1) + np.exp(1j * TWO_PI * f2)
    f = np.angle(z) / TWO_PI
    f = f - np.floor(f)
    a1 = np.mod(np.rint(r1 - f), l1).astype(np.int64)
    a2 = np.mod(np.rint(r2 - f), l2).astype(np.int64)
    x = np.mod(a1 * e1 + a2 * e2, L).astype(np.float64) + f
    # fractions disagree by d (circular, in units); beyond tol the residues are unreliable
    d = np.abs(np.angle(np.exp(1j * TWO_PI * (f1 - f2)))) / TWO_PI
    failed = d > tol
    return (x * unit).astype(np.float32), failed
