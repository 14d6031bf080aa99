"""D-scale fits: exact recovery of lead/lag magnitudes, stability, minimum phase, errors."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from maglev_control.robust import DimensionError, fit_magnitude, fit_magnitude_auto, freqresp
from maglev_control.robust.fitting import fit_fixed_poles

W = np.logspace(-2, 4, 160)
TRUE = ct.ss(ct.tf([3.0, 30.0], [1.0, 1.0]) * ct.tf([1.0, 500.0], [1.0, 40.0]))  # zeros 10, 500; poles 1, 40


def test_recovers_a_real_lead_lag_exactly():
    mag = np.abs(freqresp(TRUE, W)[:, 0, 0])
    fit = fit_magnitude(W, mag, 2)
    assert fit.success and fit.log_error_max < 1e-5
    poles = np.linalg.eigvals(fit.system.A)
    zeros = np.roots(np.ravel(ct.tf(fit.system).num[0][0]))
    np.testing.assert_allclose(np.sort(-poles.real), [1.0, 40.0], rtol=1e-4)
    np.testing.assert_allclose(np.sort(-zeros.real), [10.0, 500.0], rtol=1e-4)


def test_auto_order_stops_at_the_lowest_adequate_order():
    mag = np.abs(freqresp(TRUE, W)[:, 0, 0])
    fit = fit_magnitude_auto(W, mag, max_order=4, tol=1e-3)
    assert fit.order == 2
    const = fit_magnitude_auto(W, np.full(W.size, 2.5), max_order=4)
    assert const.order == 0 and const.system.D[0, 0] == pytest.approx(2.5)


def test_fit_is_stable_and_minimum_phase_for_rough_data(rng):
    mag = np.exp(np.cumsum(rng.normal(scale=0.05, size=W.size)))
    fit = fit_magnitude(W, mag, 3)
    tf = ct.tf(fit.system)
    assert np.all(np.linalg.eigvals(fit.system.A).real < 0)
    assert np.all(np.roots(np.ravel(tf.num[0][0])).real < 0)


def test_fixed_pole_fit_recovers_a_system_on_its_poles():
    g = ct.ss(ct.tf([1.0, 2.0], [1.0, 3.0, 10.0]))
    data = freqresp(g, W)[:, 0, 0]
    fit = fit_fixed_poles(W, data, np.roots([1.0, 3.0, 10.0]))
    np.testing.assert_allclose(freqresp(fit, W)[:, 0, 0], data, atol=1e-10)


def test_bad_data_is_rejected_with_the_argument_name():
    with pytest.raises(DimensionError, match="target"):
        fit_magnitude(W, -np.ones(W.size), 1)
    with pytest.raises(DimensionError, match="freq_rad_s"):
        fit_magnitude(-W, np.ones(W.size), 1)
    with pytest.raises(DimensionError, match="poles"):
        fit_fixed_poles(W, np.ones(W.size), np.array([1.0]))
