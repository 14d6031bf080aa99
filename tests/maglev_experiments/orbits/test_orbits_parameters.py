"""Continuation in a parameter other than the frequency: closed forms and a Neimark-Sacker point."""

from __future__ import annotations

import numpy as np
import pytest
from orbit_fixtures import duffing, linear_response, van_der_pol

from maglev_experiments.simulation.orbits import continue_in_parameter

W0 = 2 * np.pi


def test_continuation_in_f0_follows_the_linear_closed_form() -> None:
    branch = continue_in_parameter(duffing(zeta=0.02, f0_n=0.1), "f0_n", 0.9, 3.0)
    assert branch.success and branch.points[-1].lam == pytest.approx(3.0)
    for p in branch.points:
        assert p.amplitude_m == pytest.approx(abs(linear_response(W0, 0.02, p.lam, 0.9)), rel=1e-6)


def test_continuation_in_damping_follows_the_linear_closed_form() -> None:
    branch = continue_in_parameter(duffing(zeta=0.02, f0_n=1.0), "zeta", 1.0, 0.2)
    assert branch.success and len(branch.points) > 3
    for p in branch.points:  # at resonance |X| = f0 / (2 zeta w0^2)
        assert p.amplitude_m == pytest.approx(1.0 / (2 * p.lam * W0**2), rel=1e-6)


def test_neimark_sacker_is_detected_and_located() -> None:
    # far from resonance (w = w0 / 2.3) the forced response of van der Pol loses stability when a complex
    # pair of multipliers leaves the unit circle, near mu = 0 (exactly 0 for f0 -> 0: x ~ f0, mu x^2 x' ~ 0)
    branch = continue_in_parameter(van_der_pol(mu=-0.2, f0_n=0.05), "mu", 1.0 / 2.3, 0.2)
    ns = [b for b in branch.bifurcations if b.kind == "neimark_sacker"]
    assert len(ns) == 1 and ns[0].located
    assert abs(ns[0].multiplier) == pytest.approx(1.0, abs=1e-6)
    assert abs(ns[0].multiplier.imag) > 0.1
    assert ns[0].value == pytest.approx(0.0, abs=2e-3)
    assert ns[0].bracket[1] - ns[0].bracket[0] < 1e-6
