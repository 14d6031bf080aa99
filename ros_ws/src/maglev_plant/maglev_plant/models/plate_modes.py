"""Modal basis of a free rectangular thin plate (Hasegawa et al. 2006, eqs. 1, 2 and 6).

The plate ``L_x x L_y`` (x along the length, y across the width, origin at the plate
centre) is expanded in products of free-free beam functions ``X_m(x / L_x) Y_n(y / L_y)``
(eq. 6). Beam index 0 is the rigid translation, 1 the rigid rotation and ``k >= 2`` the
``(k - 1)``-th elastic free-free mode, whose wave number solves ``cos(b) cosh(b) = 1``
(solved here with Brent's method, not tabulated).

The products are orthonormalised for the plate mass, ``int rho h phi_i phi_j dA = delta_ij``
(numerically by Gauss-Legendre quadrature, then Gram-Schmidt in the given order through a
Cholesky factor; for beam-function products the mass matrix is already the identity to
round-off). The modal stiffness is the Galerkin (Rayleigh-Ritz) projection of ``D lap^2``
in its **energy form**::

    K_ij = D int [phi_i,xx phi_j,xx + phi_i,yy phi_j,yy + nu (phi_i,xx phi_j,yy + phi_i,yy phi_j,xx)
                  + 2 (1 - nu) phi_i,xy phi_j,xy] dA                     (1/s^2, mass-normalised)

This is the variationally consistent form for free edges: the products of beam functions do
not satisfy the Kirchhoff free-edge conditions of the plate, so ``int phi_i lap^2 phi_j dA``
would miss the edge terms and not be symmetric. Off-diagonal terms (through ``nu`` and the
twist term, e.g. between (2, 0) and (0, 2)) are kept. For the (0, n) modes ``K`` reduces
exactly to the beam value ``(b L_y^-2)^2 D / (rho h)``.

Kelvin-Voigt damping ``C h^3 / 12 lap^2 dz/dt`` of eq. (1) is proportional to the stiffness:
``damping = (C h^3 / 12) / D * K = (C / E)(1 - nu^2) K`` (1/s).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from maglev_plant.errors import ModelArgumentError

FloatArray = NDArray[np.float64]

__all__ = ["PlateModes", "beam_function", "free_free_wavenumber", "plate_modes"]

QUADRATURE_POINTS = 96
"""Gauss-Legendre points per direction (exact for polynomials of degree 191; the beam
functions up to index 12 are resolved to round-off)."""


@lru_cache(maxsize=64)
def free_free_wavenumber(n: int) -> float:
    """``b_n L`` of the ``n``-th (``n >= 1``) elastic free-free beam mode: the ``n``-th
    positive root of ``cos(b) cosh(b) = 1`` (4.7300, 7.8532, 10.9956, ...)."""
    if n < 1:
        raise ModelArgumentError("n", f"elastic mode number must be >= 1, not {n}")
    centre = (n + 0.5) * np.pi

    def residual(b: float) -> float:  # cos b - 1/cosh b: same roots, no overflow
        return float(np.cos(b) - 1.0 / np.cosh(b))

    from scipy.optimize import brentq  # here: 0.8 s of imports that only a plate's modes need

    return float(brentq(residual, centre - 0.5, centre + 0.5, xtol=1e-15, rtol=1e-15))


def _raw_beam(index: int, s: FloatArray, order: int) -> FloatArray:
    """Un-normalised beam function ``index`` (or its ``order``-th derivative in ``s``) at the
    centred coordinate ``s`` in [-1/2, 1/2]. Elastic modes use the bounded symmetric /
    antisymmetric forms ``cos(bs)/cos(b/2) + cosh(bs)/cosh(b/2)`` and
    ``sin(bs)/sin(b/2) + sinh(bs)/sinh(b/2)``, both 2 at ``s = 1/2``."""
    if index == 0:
        return np.ones_like(s) if order == 0 else np.zeros_like(s)
    if index == 1:
        return 2.0 * np.sqrt(3.0) * (s if order == 0 else np.ones_like(s) if order == 1 else np.zeros_like(s))
    b = free_free_wavenumber(index - 1)
    bs = b * s
    symmetric = index % 2 == 0
    if symmetric:
        trig = (np.cos(bs), -np.sin(bs), -np.cos(bs), np.sin(bs))[order % 4] / np.cos(b / 2)
        hyp = (np.cosh(bs) if order % 2 == 0 else np.sinh(bs)) / np.cosh(b / 2)
    else:
        trig = (np.sin(bs), np.cos(bs), -np.sin(bs), -np.cos(bs))[order % 4] / np.sin(b / 2)
        hyp = (np.sinh(bs) if order % 2 == 0 else np.cosh(bs)) / np.sinh(b / 2)
    return b**order * (trig + hyp)


@lru_cache(maxsize=256)
def _beam_norm(index: int) -> float:
    nodes, weights = np.polynomial.legendre.leggauss(QUADRATURE_POINTS)
    s = 0.5 * nodes
    return float(np.sqrt(np.sum(0.5 * weights * _raw_beam(index, s, 0) ** 2)))


def beam_function(index: int, s: ArrayLike, order: int = 0) -> FloatArray:
    """Free-free beam function ``index`` normalised to unit mean square on [-1/2, 1/2], or its
    ``order``-th derivative (0..3) with respect to the centred coordinate ``s = x / L``.

    Index 0: 1; index 1: ``2 sqrt(3) s``; index ``k >= 2``: elastic mode ``k - 1``, positive
    at ``s = +1/2``. Shape of the result: that of ``s``.
    """
    if index < 0:
        raise ModelArgumentError("index", f"beam function index must be >= 0, not {index}")
    if order not in (0, 1, 2, 3):
        raise ModelArgumentError("order", f"derivative order must be 0..3, not {order}")
    arr = np.asarray(s, dtype=float)
    return _raw_beam(index, arr, order) / _beam_norm(index)


def _gram(indices: Sequence[int], p: int, q: int) -> FloatArray:
    """``G[a, b] = int_{-1/2}^{1/2} X_a^(p) X_b^(q) ds`` for the beam indices given."""
    nodes, weights = np.polynomial.legendre.leggauss(QUADRATURE_POINTS)
    s = 0.5 * nodes
    w = 0.5 * weights
    fp = np.array([beam_function(k, s, p) for k in indices])
    fq = np.array([beam_function(k, s, q) for k in indices])
    return (fp * w) @ fq.T


@dataclass(frozen=True)
class PlateModes:
    """Mass-orthonormal modal basis of the free plate.

    Attributes
    ----------
    index_pairs
        ``((m, n), ...)``: beam indices in x and y of each basis product, in order.
    length_x_m, length_y_m
        Plate size (m).
    mass_per_area_kg_m2
        ``rho h`` (kg/m^2).
    bending_stiffness_n_m
        ``D = E h^3 / (12 (1 - nu^2))`` (N m).
    stiffness
        (n_modes, n_modes) modal stiffness ``K`` (1/s^2), energy form.
    damping
        (n_modes, n_modes) modal damping ``(C / E)(1 - nu^2) K`` (1/s).
    gravity_load
        (n_modes,) ``int rho h g phi_M dA`` per unit g (kg^(1/2)), multiply by g.
    """

    index_pairs: tuple[tuple[int, int], ...]
    length_x_m: float
    length_y_m: float
    mass_per_area_kg_m2: float
    bending_stiffness_n_m: float
    stiffness: FloatArray
    damping: FloatArray
    gravity_load: FloatArray
    _transform: FloatArray = field(repr=False)  # (n, n): phi = T @ products

    @property
    def n_modes(self) -> int:
        return len(self.index_pairs)

    @property
    def mass_kg(self) -> float:
        return self.mass_per_area_kg_m2 * self.length_x_m * self.length_y_m

    def values(self, x_m: ArrayLike, y_m: ArrayLike) -> FloatArray:
        """Mode-shape values ``phi_M(x, y)`` (1/sqrt(kg)) at points (x, y) measured from the
        plate centre (m); returns (n_points, n_modes)."""
        x = np.atleast_1d(np.asarray(x_m, dtype=float))
        y = np.atleast_1d(np.asarray(y_m, dtype=float))
        if x.shape != y.shape or x.ndim != 1:
            raise ModelArgumentError("x_m", f"x_m {x.shape} and y_m {y.shape} must be equal 1-D shapes")
        if np.any(np.abs(x) > 0.5 * self.length_x_m) or np.any(np.abs(y) > 0.5 * self.length_y_m):
            raise ModelArgumentError("x_m", "points must lie on the plate (|x| <= L_x/2, |y| <= L_y/2)")
        sx = x / self.length_x_m
        sy = y / self.length_y_m
        products = np.array([beam_function(m, sx) * beam_function(n, sy) for m, n in self.index_pairs]).T
        return products @ self._transform.T / np.sqrt(self.mass_kg)

    def natural_frequencies_hz(self) -> FloatArray:
        """Undamped natural frequencies (Hz, ascending) of ``K`` (rigid modes give 0)."""
        eig = np.linalg.eigvalsh(0.5 * (self.stiffness + self.stiffness.T))
        return np.sqrt(np.clip(eig, 0.0, None)) / (2.0 * np.pi)


def plate_modes(
    index_pairs: Sequence[tuple[int, int]],
    *,
    length_x_m: float,
    length_y_m: float,
    thickness_m: float,
    density_kg_m3: float,
    youngs_modulus_pa: float,
    poisson_ratio: float,
    internal_damping_pa_s: float,
) -> PlateModes:
    """Build the mass-orthonormal basis of the products ``index_pairs`` (see module doc).

    Raises
    ------
    ModelArgumentError
        Repeated or negative index pairs, or a basis that is not linearly independent.
    """
    pairs = tuple((int(m), int(n)) for m, n in index_pairs)
    if not pairs or len(set(pairs)) != len(pairs) or min(min(p) for p in pairs) < 0:
        raise ModelArgumentError("index_pairs", f"must be distinct non-negative (m, n) pairs, not {pairs}")
    mass_area = density_kg_m3 * thickness_m
    d_bend = youngs_modulus_pa * thickness_m**3 / (12.0 * (1.0 - poisson_ratio**2))
    lx, ly = length_x_m, length_y_m
    mx = sorted({m for m, _ in pairs})
    ny = sorted({n for _, n in pairs})
    gx = {(p, q): _gram(mx, p, q) for p, q in ((0, 0), (1, 1), (2, 2), (2, 0), (0, 2))}
    gy = {(p, q): _gram(ny, p, q) for p, q in ((0, 0), (1, 1), (2, 2), (2, 0), (0, 2))}
    ix = [mx.index(m) for m, _ in pairs]
    iy = [ny.index(n) for _, n in pairs]

    def tensor(px: tuple[int, int], py: tuple[int, int]) -> FloatArray:
        return gx[px][np.ix_(ix, ix)] * gy[py][np.ix_(iy, iy)]

    mass = tensor((0, 0), (0, 0))  # mass-normalised products: identity up to round-off
    energy = (
        tensor((2, 2), (0, 0)) / lx**4
        + tensor((0, 0), (2, 2)) / ly**4
        + poisson_ratio * (tensor((2, 0), (0, 2)) + tensor((0, 2), (2, 0))) / (lx * ly) ** 2
        + 2.0 * (1.0 - poisson_ratio) * tensor((1, 1), (1, 1)) / (lx * ly) ** 2
    ) * d_bend / mass_area
    try:
        chol = np.linalg.cholesky(0.5 * (mass + mass.T))
    except np.linalg.LinAlgError:
        raise ModelArgumentError("index_pairs", "the products are not linearly independent") from None
    transform = np.linalg.inv(chol)  # Gram-Schmidt in the given order
    stiffness = transform @ energy @ transform.T
    stiffness = 0.5 * (stiffness + stiffness.T)
    stiffness[np.abs(stiffness) < 1e-12 * max(1.0, np.abs(stiffness).max())] = 0.0
    damping = internal_damping_pa_s / youngs_modulus_pa * (1.0 - poisson_ratio**2) * stiffness
    mean_x = _gram(mx, 0, 0)[:, mx.index(0)] if 0 in mx else np.zeros(len(mx))
    mean_y = _gram(ny, 0, 0)[:, ny.index(0)] if 0 in ny else np.zeros(len(ny))
    mean = np.array([mean_x[a] * mean_y[b] for a, b in zip(ix, iy, strict=True)])
    mass_kg = mass_area * lx * ly
    gravity = transform @ mean * np.sqrt(mass_kg)  # int rho h phi dA = sqrt(m) * mean of product
    gravity[np.abs(gravity) < 1e-12 * np.sqrt(mass_kg)] = 0.0
    return PlateModes(pairs, lx, ly, mass_area, d_bend, stiffness, damping, gravity, transform)
