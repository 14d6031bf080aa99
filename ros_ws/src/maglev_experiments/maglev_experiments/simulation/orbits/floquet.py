"""Floquet multipliers of a periodic orbit and the classification of their unit-circle crossings."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
CrossingKind = Literal["fold", "period_doubling", "neimark_sacker"]
# A multiplier counts as unstable when |mu| > 1 + UNIT_TOL; a pair counts as complex when |Im| > COMPLEX_TOL.
UNIT_TOL = 1e-9
COMPLEX_TOL = 1e-7


def monodromy(segment_monodromies: Sequence[FloatArray] | FloatArray) -> FloatArray:
    """Monodromy (n, n) of the whole orbit, ``Phi_{m-1} ... Phi_1 Phi_0``, from the m segments' (m, n, n)."""
    phis = np.asarray(segment_monodromies, dtype=float)
    out = phis[0].copy()
    for phi in phis[1:]:
        out = phi @ out
    return out


def multipliers(monodromy_matrix: FloatArray) -> ComplexArray:
    """Floquet multipliers (n,) sorted by decreasing modulus."""
    mu = np.linalg.eigvals(np.asarray(monodromy_matrix, dtype=float)).astype(complex)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def n_unstable(mu: ComplexArray) -> int:
    """Number of multipliers strictly outside the unit circle."""
    return int(np.sum(np.abs(mu) > 1.0 + UNIT_TOL))


def is_stable(mu: ComplexArray) -> bool:
    """True when every multiplier lies inside (or on, within round-off) the unit circle."""
    return n_unstable(mu) == 0


def critical_multiplier(mu: ComplexArray) -> complex:
    """The multiplier whose modulus is closest to 1."""
    return complex(mu[int(np.argmin(np.abs(np.log(np.abs(mu) + 1e-300))))])


def crossing_test(mu: ComplexArray) -> float:
    """Test function ``log |mu_c|`` of the critical multiplier: its sign change locates a crossing."""
    return float(np.log(abs(critical_multiplier(mu))))


def classify(mu_c: complex) -> CrossingKind:
    """Kind of bifurcation when ``mu_c`` is on the unit circle: +1 fold, -1 period doubling, else NS."""
    if abs(mu_c.imag) > COMPLEX_TOL:
        return "neimark_sacker"
    return "fold" if mu_c.real > 0.0 else "period_doubling"


def as_pairs(mu: ComplexArray) -> list[list[float]]:
    """Multipliers as JSON-able ``[[re, im], ...]``."""
    return [[float(m.real), float(m.imag)] for m in np.asarray(mu)]
