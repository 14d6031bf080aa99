"""H-infinity wrapper: pre-checks explain failures, regularisation is reported, gamma is right."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from maglev_control.robust import (
    HinfOptions,
    SynthesisInputError,
    check_hinf_assumptions,
    freqresp,
    hinf_synthesis,
)
from maglev_control.robust.errors import OptionError


def _plant(
    d12: float = 1.0, d21: float = 1.0, a: float = 2.0, b2: float = 1.0, c1: float = 1.0
) -> ct.StateSpace:
    """x' = a x + w + b2 u; z = [c1 x; d12 u]; y = x + d21 w (unstable for a > 0)."""
    return ct.ss([[a]], [[1.0, b2]], [[c1], [0.0], [1.0]], [[0.0, 0.0], [0.0, d12], [d21, 0.0]])


def test_clean_plant_passes_every_check():
    assert all(c.ok for c in check_hinf_assumptions(_plant(), 1, 1))


@pytest.mark.parametrize(
    "kwargs, check",
    [
        ({"d12": 0.0}, "D12 rank"),
        ({"d21": 0.0}, "D21 rank"),
        ({"b2": 0.0}, "stabilizability"),
    ],
)
def test_violated_assumption_raises_with_its_name(kwargs, check):
    with pytest.raises(SynthesisInputError, match=check):
        hinf_synthesis(_plant(**kwargs), 1, 1)


def test_imaginary_axis_zero_is_explained():
    # a marginally stable plant mode at s = 0 seen through C1 with no control penalty there
    p = ct.ss([[0.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    p = ct.ss(p.A, p.B, np.array([[0.0], [0.0], [1.0]]), p.D)  # z does not see x: P12 zero at s = 0
    checks = {c.name: c for c in check_hinf_assumptions(p, 1, 1)}
    assert not checks["imaginary-axis zeros P12"].ok
    assert "imaginary axis" in checks["imaginary-axis zeros P12"].message


def test_regularisation_is_applied_and_reported():
    res = hinf_synthesis(_plant(d12=0.0), 1, 1, HinfOptions(regularize=True, epsilon=1e-3))
    assert res.success
    assert any("D12" in note for note in res.regularization)
    assert res.closed_loop.noutputs == 2  # the added epsilon*u output is not reported


def test_gamma_is_the_norm_of_the_returned_closed_loop(additive_problem):
    res = hinf_synthesis(additive_problem.plant, 1, 1)
    assert res.success and res.controller is not None
    assert additive_problem.nominal_loop_stable(res.controller)
    w = np.logspace(-3, 6, 2000)
    norm = np.max(np.linalg.svd(freqresp(res.closed_loop, w), compute_uv=False)[:, 0])
    assert norm <= res.gamma * (1 + 1e-3)
    assert norm >= res.gamma * 0.97  # near-optimal controllers sit close to their gamma


def test_options_are_validated():
    with pytest.raises(OptionError, match="gamma_max"):
        HinfOptions(gamma_min=5.0, gamma_max=1.0)
    with pytest.raises(OptionError, match="rel_tol"):
        HinfOptions(rel_tol=0.0)
