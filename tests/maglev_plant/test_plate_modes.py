"""Free-plate modal basis: beam roots, mass orthonormality, stiffness, damping (Hasegawa 2006, eqs. 1-2, 6)."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant import ModelArgumentError
from maglev_plant.models.plate_modes import beam_function, free_free_wavenumber, plate_modes

PLATE = dict(  # Table 1 and section 2
    length_x_m=0.8, length_y_m=0.6, density_kg_m3=7500.0, youngs_modulus_pa=217e9,
    poisson_ratio=0.3, internal_damping_pa_s=2.49e8,
)
DEFAULT_PAIRS = [(0, 0), (1, 0), (0, 1), (1, 1), (0, 2)]


def test_free_free_roots_solve_cos_cosh():
    # classical values of b_n L for the free-free beam (e.g. Blevins, table 8-1)
    expected = [4.730040745, 7.853204624, 10.995607838, 14.137165491]
    roots = [free_free_wavenumber(n) for n in range(1, 5)]
    np.testing.assert_allclose(roots, expected, rtol=1e-9)
    for b in roots:
        assert abs(np.cos(b) * np.cosh(b) - 1.0) < 1e-12 * np.cosh(b)
    with pytest.raises(ModelArgumentError, match="n: elastic mode number must be >= 1"):
        free_free_wavenumber(0)


def test_beam_functions_are_orthonormal_and_free():
    s, w = np.polynomial.legendre.leggauss(80)
    s, w = 0.5 * s, 0.5 * w
    f = np.array([beam_function(k, s) for k in range(6)])
    np.testing.assert_allclose((f * w) @ f.T, np.eye(6), atol=1e-12)
    for k in range(2, 6):  # free ends: no moment, no shear
        for order in (2, 3):
            ends = beam_function(k, np.array([-0.5, 0.5]), order)
            assert np.all(np.abs(ends) < 1e-9 * free_free_wavenumber(k - 1) ** order)
    assert beam_function(2, 0.5) == pytest.approx(2.0)  # classical end value of the normalised mode
    with pytest.raises(ModelArgumentError, match=r"order: derivative order must be 0\.\.3"):
        beam_function(2, 0.0, 4)


def test_plate_modes_are_mass_orthonormal_by_independent_quadrature():
    modes = plate_modes([*DEFAULT_PAIRS, (2, 1), (2, 2)], thickness_m=0.3e-3, **PLATE)
    sx, wx = np.polynomial.legendre.leggauss(40)
    sy, wy = np.polynomial.legendre.leggauss(40)
    xg, yg = np.meshgrid(0.4 * sx, 0.3 * sy, indexing="ij")
    wg = np.outer(0.4 * wx, 0.3 * wy).ravel()
    phi = modes.values(xg.ravel(), yg.ravel())
    mass = 7500.0 * 0.3e-3 * (phi * wg[:, None]).T @ phi
    np.testing.assert_allclose(mass, np.eye(modes.n_modes), atol=1e-10)
    assert modes.mass_kg == pytest.approx(1.08)  # Table 1: m = 1.08 kg


@pytest.mark.parametrize("n", [2, 3])
def test_y_bending_frequency_is_the_beam_formula(n):
    h = 0.3e-3
    modes = plate_modes([(0, 0), (0, n)], thickness_m=h, **PLATE)
    d = 217e9 * h**3 / (12 * (1 - 0.3**2))
    b = free_free_wavenumber(n - 1)
    beam_hz = b**2 / (2 * np.pi * 0.6**2) * np.sqrt(d / (7500.0 * h))
    assert modes.natural_frequencies_hz()[-1] == pytest.approx(beam_hz, rel=1e-10)
    assert modes.bending_stiffness_n_m == pytest.approx(d)


def test_frequencies_scale_with_thickness():
    thick = plate_modes(DEFAULT_PAIRS, thickness_m=0.3e-3, **PLATE).natural_frequencies_hz()
    thin = plate_modes(DEFAULT_PAIRS, thickness_m=0.18e-3, **PLATE).natural_frequencies_hz()
    np.testing.assert_allclose(thick[:3], 0.0, atol=1e-9)  # heave, pitch, roll
    np.testing.assert_allclose(thin[3:] / thick[3:], 0.6, rtol=1e-12)  # f ~ sqrt(D / rho h) ~ h
    assert thick[3:] == pytest.approx([2.299, 4.830], abs=1e-3)  # twist (1,1), first y bending (0,2)


def test_twist_stiffness_closed_form_and_coupling_is_kept():
    h = 0.3e-3
    modes = plate_modes([(0, 0), (1, 1), (2, 0), (0, 2)], thickness_m=h, **PLATE)
    d_over_rho_h = 217e9 * h**2 / (12 * (1 - 0.3**2) * 7500.0)
    # (1,1): phi_xy = 12 / (L_x L_y sqrt(m)) everywhere -> K = 2 (1 - nu) 144 D / (rho h (L_x L_y)^2)
    assert modes.stiffness[1, 1] == pytest.approx(2 * 0.7 * 144 * d_over_rho_h / 0.48**2, rel=1e-10)
    # (2,0)-(0,2): only the nu term survives, nu D / (rho h) (X2'(1/2) - X2'(-1/2))^2 / (L_x L_y)^2
    jump = beam_function(2, 0.5, 1) - beam_function(2, -0.5, 1)
    coupling = 0.3 * d_over_rho_h * jump**2 / 0.48**2
    assert modes.stiffness[2, 3] == pytest.approx(coupling, rel=1e-9)
    assert abs(coupling) > 0.1 * modes.stiffness[2, 2]
    np.testing.assert_allclose(modes.stiffness, modes.stiffness.T)
    assert np.all(modes.stiffness[0] == 0.0)  # heave carries no strain energy


def test_damping_is_kelvin_voigt_proportional_to_stiffness():
    modes = plate_modes(DEFAULT_PAIRS, thickness_m=0.3e-3, **PLATE)
    np.testing.assert_allclose(modes.damping, 2.49e8 / 217e9 * (1 - 0.3**2) * modes.stiffness, rtol=1e-14)


def test_gravity_load_only_on_heave():
    modes = plate_modes(DEFAULT_PAIRS, thickness_m=0.3e-3, **PLATE)
    # int rho h phi_00 dA = rho h A / sqrt(m) = sqrt(m)
    np.testing.assert_allclose(modes.gravity_load, [np.sqrt(1.08), 0, 0, 0, 0], atol=1e-14)


def test_bad_bases_raise():
    with pytest.raises(ModelArgumentError, match="index_pairs: must be distinct"):
        plate_modes([(0, 0), (0, 0)], thickness_m=0.3e-3, **PLATE)
    with pytest.raises(ModelArgumentError, match="index_pairs: must be distinct"):
        plate_modes([(0, -1)], thickness_m=0.3e-3, **PLATE)
    modes = plate_modes(DEFAULT_PAIRS, thickness_m=0.3e-3, **PLATE)
    with pytest.raises(ModelArgumentError, match="points must lie on the plate"):
        modes.values([0.5], [0.0])
