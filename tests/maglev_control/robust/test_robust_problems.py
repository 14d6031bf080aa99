"""Hata (1998) problems: nominal model (eq. 5.6), structure (2.11), and the LFT closes correctly."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from maglev_control.robust import UnknownNameError, freqresp, get_problem, list_problems
from maglev_control.robust.systems import lft_upper_matrix
from maglev_experiments.repro.hata1998.problem import SPREADS, hata_nominal, w_add, w_coil


def test_problems_are_registered_by_name():
    assert {"hata1998-additive", "hata1998-structured", "hata1998-structured-1.2mm"} <= set(list_problems())
    with pytest.raises(UnknownNameError, match="no mu problem named 'nope'"):
        get_problem("nope")


def test_nominal_plant_matches_gnom_eq_5_6():
    # Gnom(s) = -28.9 / ((s + 77.8)(s - 77.8)(s + 28.8)), Hata eq. (5.6)
    g = ct.tf(hata_nominal("plant").plant())
    poles = np.sort(g.poles().real)
    np.testing.assert_allclose(poles, [-77.8, -28.8, 77.8], rtol=1.5e-2)
    num = np.ravel(g.num[0][0])
    assert num[-1] == pytest.approx(-28.9, rel=1e-2)
    thesis = ct.tf(hata_nominal("thesis").plant())
    np.testing.assert_allclose(np.sort(thesis.poles().real), poles, rtol=1e-2)


def test_structured_problem_has_the_thesis_structure_and_order(structured_problem):
    # diag[dx, di, dM, Delta_i, Delta_perf] (eq. 2.11); "the model with uncertainty is of order 6" (7.5)
    assert structured_problem.structure.spec == "r1 r1 r1 c1 f1x1"
    assert structured_problem.plant.nstates == 6
    assert structured_problem.rs_structure.spec == "r1 r1 r1 c1"


def test_closing_the_real_deltas_gives_the_perturbed_plant(structured_problem):
    # dx = 1, di = -1, dM = 0.5, Delta_i = 0: Kx + kx, Ki - ki, M + 0.5 kM (Table 7.5.1)
    nom = hata_nominal("plant")
    kx, ki, km = SPREADS["0.9mm"]
    w = np.array([0.5, 20.0, 300.0])
    p = freqresp(structured_problem.plant, w)  # [w (4), d, u] -> [z (4), e, y]
    delta = np.diag([1.0, -1.0, 0.5, 0.0]).astype(complex)
    closed = lft_upper_matrix(p, np.broadcast_to(delta, (3, 4, 4)))
    u_to_y = closed[:, 1, 1]
    m, kxn, kin = nom.mass_kg + 0.5 * km, nom.kx_n_per_m + kx, nom.ki_n_per_a - ki
    r_over_l, inv_l = -nom.a[2, 2], nom.b[2]
    s = 1j * w
    expected = -(kin / m) * inv_l / ((s**2 - kxn / m) * (s + r_over_l))
    np.testing.assert_allclose(u_to_y, expected, rtol=1e-9)


def test_coil_delta_adds_the_weighted_coil_uncertainty(structured_problem):
    # 1/(Ls + R) = 1/(L0 s + R0) + wi Delta_i, eq. (7.9): with Delta_i = 1 the current per volt grows by wi
    w = np.array([2.0, 90.0])
    p = freqresp(structured_problem.plant, w)
    delta = np.diag([0.0, 0.0, 0.0, 1.0]).astype(complex)
    closed = lft_upper_matrix(p, np.broadcast_to(delta, (2, 4, 4)))
    nom = hata_nominal("plant")
    s = 1j * w
    coil = nom.b[2] / (s - nom.a[2, 2]) + freqresp(ct.ss(w_coil("0.9mm")), w)[:, 0, 0]
    expected = -(nom.ki_n_per_a / nom.mass_kg) * coil / (s**2 - nom.kx_n_per_m / nom.mass_kg)
    np.testing.assert_allclose(closed[:, 1, 1], expected, rtol=1e-9)


def test_additive_delta_adds_wadd(additive_problem):
    # G = Gnom + Wadd Delta_add, eq. (4.31)
    w = np.array([1.0, 100.0])
    p = freqresp(additive_problem.plant, w)
    closed = lft_upper_matrix(p, np.ones((2, 1, 1), dtype=complex))
    expected = freqresp(additive_problem.nominal, w)[:, 0, 0] + freqresp(ct.ss(w_add()), w)[:, 0, 0]
    np.testing.assert_allclose(closed[:, 1, 1], expected, rtol=1e-9)
