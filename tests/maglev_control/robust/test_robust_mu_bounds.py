"""mu bounds: closed forms, exactness for S = 0 and F <= 3, certificates, invariances.

References: Packard & Doyle (1993), "The complex structured singular value" (closed forms
sigma_max / rho, exactness of the D bound for 2S + F <= 3, invariance under D and Q);
Hata (1998) eq. (2.13)-(2.17).
"""

from __future__ import annotations

import numpy as np
import pytest
from robust_helpers import random_complex

from maglev_control.robust import (
    BlockStructure,
    BlockStructureError,
    DimensionError,
    mu_bounds,
    mu_lower_bound,
    mu_upper_bound,
)


def test_full_complex_block_is_the_largest_singular_value(rng):
    m = random_complex(rng, 20, 4, 4)
    b = mu_bounds(m, "f4x4")
    sv = np.linalg.norm(m, 2, axis=(1, 2))
    np.testing.assert_allclose(b.upper, sv, rtol=1e-9)
    np.testing.assert_allclose(b.lower, sv, rtol=1e-6)


def test_repeated_complex_scalar_is_the_spectral_radius(rng):
    m = random_complex(rng, 20, 4, 4)
    b = mu_bounds(m, "c4")
    rho = np.max(np.abs(np.linalg.eigvals(m)), axis=1)
    np.testing.assert_allclose(b.upper, rho, rtol=1e-4)
    np.testing.assert_allclose(b.lower, rho, rtol=1e-8)


@pytest.mark.parametrize("spec", ["f1 f1 f1", "f2x2 c1 f1x2", "f2x1 f1x2 f1"])
def test_upper_bound_equals_mu_for_three_complex_blocks(rng, spec):
    # S = 0 (no repeated scalars) and F <= 3: the D-scaled bound equals mu, so the
    # certified power-iteration lower bound must meet it
    s = BlockStructure.from_spec(spec)
    m = random_complex(rng, 40, s.n_z, s.n_w)
    b = mu_bounds(m, s)
    assert np.all(b.lower <= b.upper * (1 + 1e-9))
    assert np.max(b.gap) < 1e-2
    assert np.median(b.gap) < 1e-6


@pytest.mark.parametrize("spec", ["r1 r1 r1 c1 c1", "r2 c1 f2x2", "r1 f2x2", "c2 f1 f2x1"])
def test_lower_never_exceeds_upper_and_delta_is_certified(rng, spec):
    s = BlockStructure.from_spec(spec)
    m = random_complex(rng, 30, s.n_z, s.n_w)
    b = mu_bounds(m, s)
    assert np.all(b.lower <= b.upper * (1 + 1e-7))
    pert = b.perturbation
    ok = b.lower > 0
    assert ok.mean() > 0.8
    for i in np.flatnonzero(ok):
        delta = pert.delta[i]
        assert s.contains(delta, atol=1e-9)
        assert s.block_norm(delta) == pytest.approx(1.0 / b.lower[i], rel=1e-9)
        assert np.linalg.svd(np.eye(s.n_z) - m[i] @ delta, compute_uv=False)[-1] < 1e-7


def test_scalings_certify_the_mixed_lmi(rng):
    s = BlockStructure.from_spec("r1 r1 c1 f2x2")
    m = random_complex(rng, 10, s.n_z, s.n_w)
    ub = mu_upper_bound(m, s)
    mh = np.conj(np.swapaxes(m, 1, 2))
    g = ub.g
    lmi = (
        mh @ ub.d_z @ m
        + 1j * (g @ m - mh @ np.conj(np.swapaxes(g, 1, 2)))
        - ub.upper[:, None, None] ** 2 * ub.d_w
    )
    worst = np.max(np.linalg.eigvalsh(0.5 * (lmi + np.conj(np.swapaxes(lmi, 1, 2)))), axis=1)
    scale = ub.upper**2 * np.linalg.norm(ub.d_w, 2, axis=(1, 2))
    assert np.all(worst <= 1e-8 * scale)


def test_bounds_are_invariant_under_d_and_q_scalings(rng):
    s = BlockStructure.from_spec("c1 c1 f2x2")
    m = random_complex(rng, 15, s.n_z, s.n_w)
    d = np.diag([3.0, 0.2, 5.0, 5.0])
    q = s.random_delta(rng)  # unitary blocks of this structure (norm 1, complex scalars unit modulus)
    u, _, vh = np.linalg.svd(q[2:, 2:])
    q[2:, 2:] = u @ vh
    base = mu_bounds(m, s)
    scaled = mu_bounds(d @ m @ np.linalg.inv(d), s)
    rotated = mu_bounds(m @ q, s)  # M Q with Q unitary and of the structure
    np.testing.assert_allclose(scaled.upper, base.upper, rtol=1e-3)
    np.testing.assert_allclose(rotated.upper, base.upper, rtol=1e-3)
    np.testing.assert_allclose(scaled.lower, base.lower, rtol=1e-2)


def test_matches_slicot_ab13md_on_non_repeated_mixed_structures(rng):
    from slycot import ab13md

    s = BlockStructure.from_spec("r1 r1 r1 c1 c1")
    m = random_complex(rng, 40, 5, 5)
    ours = mu_upper_bound(m, s).upper
    ref = np.array([ab13md(mi, np.ones(5, dtype=int), np.array([1, 1, 1, 2, 2]))[0] for mi in m])
    assert np.all(ours <= ref * (1 + 2e-3))
    assert np.median(np.abs(ours / ref - 1)) < 1e-3


def test_real_scalar_closed_forms():
    # one real scalar: mu = |m| if m is real, 0 if m is not real (det(1 - m delta) != 0)
    assert mu_bounds(np.array([[2.0]]), "r1").upper[0] == pytest.approx(2.0, rel=1e-9)
    assert mu_bounds(np.array([[2.0]]), "r1").lower[0] == pytest.approx(2.0, rel=1e-9)
    b = mu_bounds(np.array([[1j]]), "r1")
    assert b.upper[0] < 1e-3 and b.lower[0] == 0.0
    # diagonal real matrix, two real scalars: mu = max |m_ii|
    assert mu_bounds(np.diag([2.0, -3.0]), "r1 r1").lower[0] == pytest.approx(3.0, rel=1e-9)


def test_mixed_bound_is_below_the_complex_bound(rng):
    s = BlockStructure.from_spec("r1 r1 c1")
    m = random_complex(rng, 20, 3, 3)
    mixed = mu_upper_bound(m, s).upper
    cplx = mu_upper_bound(m, s.complexified()).upper
    assert np.all(mixed <= cplx * (1 + 1e-6))
    assert np.any(mixed < 0.95 * cplx)


def test_bad_arguments_name_the_argument():
    with pytest.raises(BlockStructureError, match="M: has shape"):
        mu_bounds(np.eye(2), "c1 c1 c1")
    with pytest.raises(DimensionError, match="freq_rad_s"):
        mu_bounds(np.ones((3, 1, 1)), "c1", freq_rad_s=[1.0, 2.0])
    with pytest.raises(BlockStructureError, match="x9"):
        mu_lower_bound(np.eye(1), BlockStructure.from_spec("x9"))


def test_mixed_bound_survives_badly_scaled_matrices(rng):
    # mu is invariant under D M D^-1; entries spanning 16 decades (as in D-scaled closed loops)
    # must not leave the mixed bound above the complex one or above the unscaled value
    s = BlockStructure.from_spec("r1 r1 r1 c1 f1")
    m = random_complex(rng, 20, 5, 5)
    d = np.diag([1e-4, 1.0, 1e4, 1e2, 1.0])
    bad = d @ m @ np.linalg.inv(d)
    mixed, cplx = mu_upper_bound(bad, s).upper, mu_upper_bound(bad, s.complexified()).upper
    assert np.all(mixed <= cplx * (1 + 1e-9))
    np.testing.assert_allclose(mixed, mu_upper_bound(m, s).upper, rtol=1e-2)  # optimiser tightness
