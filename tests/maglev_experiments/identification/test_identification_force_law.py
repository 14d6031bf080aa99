"""Force-law fits against points made from the known laws (Hata Table 5.1.1, appendix B).

Ideal: ``I = sqrt(M g / k) (X + x0)`` with M = 1.04 kg, g = 9.8, k = 1.71e-4, x0 = -1.76e-3 m at 18
gaps 2.5-8.8 mm, 10 runs each (Hata: 18 gaps x 10 runs, from 1.05 mm; below -x0 the ideal law has
no current). B.11: f = 10.15 N, k = 1.71e-4, b1 = 60.0 1/m, C1 = 0.1805 A at 1.05-8.8 mm.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats
from synth_identification import (
    B_B1_PER_M,
    B_C1_A,
    B_K,
    B_WEIGHT_N,
    K_N_M2_A2,
    WEIGHT_N,
    X0_M,
    appendix_b_points,
    ideal_points,
)

from maglev_experiments.identification import (
    IdentificationInputError,
    fit_appendix_b_force_law,
    fit_ideal_force_law,
    magnet_gains,
    select_force_law,
)

GAPS_M = np.tile(np.linspace(2.5e-3, 8.8e-3, 18), 10)
GAPS_B_M = np.tile(np.linspace(1.05e-3, 8.8e-3, 18), 10)
X_M = 5.00e-3


def test_noise_free_ideal_points_give_k_x0_and_the_operating_point_exactly():
    fit = fit_ideal_force_law(GAPS_M, ideal_points(GAPS_M, noise_a=0.0, seed=0), WEIGHT_N, operating_gap_m=X_M)
    assert fit.success
    assert fit.k_n_m2_a2 == pytest.approx(K_N_M2_A2, rel=1e-10)
    assert fit.x0_m == pytest.approx(X0_M, rel=1e-10)
    truth = magnet_gains(k_n_m2_a2=K_N_M2_A2, x0_m=X0_M, gap_m=X_M, weight_n=WEIGHT_N)
    op = fit.operating_point
    assert op is not None
    # hata1998.yaml notes: g = 9.8 gives I0 = 0.791 A, Kx = 6.29e3 N/m, Ki = 25.8 N/A
    assert op.current_a == pytest.approx(truth.current_a, rel=1e-10) == pytest.approx(0.791, abs=5e-4)
    assert op.kx_n_per_m == pytest.approx(truth.kx_n_per_m, rel=1e-8) == pytest.approx(6.29e3, rel=1e-3)
    assert op.ki_n_per_a == pytest.approx(truth.ki_n_per_a, rel=1e-8) == pytest.approx(25.8, rel=2e-3)
    assert op.ki_n_per_a == pytest.approx(2 * WEIGHT_N / op.current_a, rel=1e-12)  # Ki = 2 f / I


def test_noisy_ideal_points_k_within_1_percent_and_intervals_hold_the_truth():
    fit = fit_ideal_force_law(GAPS_M, ideal_points(GAPS_M, noise_a=2e-3, seed=1), WEIGHT_N, operating_gap_m=X_M)
    assert fit.dof == GAPS_M.size - 2
    assert fit.k_n_m2_a2 == pytest.approx(K_N_M2_A2, rel=0.01)
    assert fit.x0_m == pytest.approx(X0_M, rel=0.01)
    assert fit.k_n_m2_a2_ci[0] < K_N_M2_A2 < fit.k_n_m2_a2_ci[1]
    assert fit.x0_m_ci[0] < X0_M < fit.x0_m_ci[1]
    assert fit.rms_residual_a == pytest.approx(2e-3, rel=0.15)
    # the slope's t-interval: half-width t_{0.975, n-2} * se
    se = math.sqrt(fit.covariance[0, 0])
    half = stats.t.ppf(0.975, fit.dof) * se
    assert fit.slope_a_per_m_ci == pytest.approx((fit.slope_a_per_m - half, fit.slope_a_per_m + half))
    # k's interval is the slope's mapped through f / a^2 (asymmetric)
    assert fit.k_n_m2_a2_ci == pytest.approx((WEIGHT_N / fit.slope_a_per_m_ci[1] ** 2,
                                              WEIGHT_N / fit.slope_a_per_m_ci[0] ** 2))


def test_interval_coverage_is_nominal():
    """400 noisy replicates of 20 points: each 95 % interval holds the truth 95 % of the time
    (binomial sd 1.1 %)."""
    gaps = np.linspace(2.5e-3, 8.8e-3, 20)
    truth = magnet_gains(k_n_m2_a2=K_N_M2_A2, x0_m=X0_M, gap_m=X_M, weight_n=WEIGHT_N)
    hits = {"k": 0, "x0": 0, "I": 0, "Kx": 0, "Ki": 0}
    n = 400
    for seed in range(n):
        fit = fit_ideal_force_law(gaps, ideal_points(gaps, noise_a=0.02, seed=seed), WEIGHT_N, operating_gap_m=X_M)
        op = fit.operating_point
        assert op is not None
        for name, ci, value in (("k", fit.k_n_m2_a2_ci, K_N_M2_A2), ("x0", fit.x0_m_ci, X0_M),
                                ("I", op.current_a_ci, truth.current_a), ("Kx", op.kx_n_per_m_ci, truth.kx_n_per_m),
                                ("Ki", op.ki_n_per_a_ci, truth.ki_n_per_a)):
            hits[name] += ci[0] <= value <= ci[1]
    for name, count in hits.items():
        assert 0.92 * n <= count <= 0.98 * n, (name, count / n)


def test_weighted_line_with_absolute_sigma_has_the_closed_form_variance():
    """var(slope) = 1 / sum w (x - xbar_w)^2 with w = 1/sigma^2; the interval uses the normal quantile."""
    sigma = np.where(GAPS_M > 6e-3, 4e-3, 1e-3)
    i = ideal_points(GAPS_M, noise_a=0.0, seed=0) + np.random.default_rng(3).normal(0.0, sigma)
    fit = fit_ideal_force_law(GAPS_M, i, WEIGHT_N, current_sigma_a=sigma, absolute_sigma=True)
    w = 1.0 / sigma**2
    xbar = np.sum(w * GAPS_M) / np.sum(w)
    var_slope = 1.0 / np.sum(w * (GAPS_M - xbar) ** 2)
    assert fit.covariance[0, 0] == pytest.approx(var_slope, rel=1e-9)
    half = stats.norm.ppf(0.975) * math.sqrt(var_slope)
    assert fit.slope_a_per_m_ci[1] - fit.slope_a_per_m == pytest.approx(half, rel=1e-9)
    assert fit.k_n_m2_a2 == pytest.approx(K_N_M2_A2, rel=0.01)


def test_tangent_of_a_quadratic_is_its_exact_tangent():
    """i = c0 + c1 x + c2 x^2: tangent at X has slope c1 + 2 c2 X and intercept c0 - c2 X^2."""
    x = np.linspace(1.05e-3, 8.8e-3, 18)
    c0, c1, c2 = 0.1, 50.0, 2.0e4
    i = c0 + c1 * x + c2 * x**2 + 1e-9 * np.cos(np.arange(18))
    fit = fit_ideal_force_law(x, i, 10.2, method="tangent", operating_gap_m=X_M)
    assert fit.slope_a_per_m == pytest.approx(c1 + 2 * c2 * X_M, rel=1e-7)
    assert fit.intercept_a == pytest.approx(c0 - c2 * X_M**2, rel=1e-6)
    assert fit.k_n_m2_a2 == pytest.approx(10.2 / (c1 + 2 * c2 * X_M) ** 2, rel=1e-6)
    assert fit.x0_m == pytest.approx((c0 - c2 * X_M**2) / (c1 + 2 * c2 * X_M), rel=1e-6)
    assert fit.curve_coefficients == pytest.approx([c2, c1, c0], rel=1e-6)
    assert fit.operating_point is not None
    assert fit.operating_point.current_a == pytest.approx(c0 + c1 * X_M + c2 * X_M**2, rel=1e-9)


def test_tangent_and_line_agree_on_straight_data():
    i = ideal_points(GAPS_M, noise_a=2e-3, seed=4)
    line = fit_ideal_force_law(GAPS_M, i, WEIGHT_N, operating_gap_m=X_M)
    tangent = fit_ideal_force_law(GAPS_M, i, WEIGHT_N, operating_gap_m=X_M, method="tangent")
    assert tangent.dof == GAPS_M.size - 3
    assert tangent.k_n_m2_a2_ci[0] < line.k_n_m2_a2 < tangent.k_n_m2_a2_ci[1]
    assert tangent.x0_m_ci[0] < line.x0_m < tangent.x0_m_ci[1]
    assert abs(tangent.k_n_m2_a2 / line.k_n_m2_a2 - 1) < 0.01


def test_appendix_b_points_recover_the_thesis_parameters():
    exact = fit_appendix_b_force_law(GAPS_B_M, appendix_b_points(GAPS_B_M, noise_a=0.0, seed=0), B_WEIGHT_N)
    assert exact.success
    assert exact.k_n_m2_a2 == pytest.approx(B_K, rel=1e-8)
    assert exact.b1_per_m == pytest.approx(B_B1_PER_M, rel=1e-8)
    assert exact.c1_a == pytest.approx(B_C1_A, rel=1e-8)
    noisy = fit_appendix_b_force_law(GAPS_B_M, appendix_b_points(GAPS_B_M, noise_a=5e-3, seed=2), B_WEIGHT_N)
    assert noisy.dof == GAPS_B_M.size - 3
    for ci, value in ((noisy.k_n_m2_a2_ci, B_K), (noisy.b1_per_m_ci, B_B1_PER_M), (noisy.c1_a_ci, B_C1_A)):
        assert ci[0] < value < ci[1]
    assert noisy.current_at(5e-3) == pytest.approx(math.sqrt(B_WEIGHT_N / B_K) * 5e-3 / 0.7 + B_C1_A, rel=1e-3)


def test_selection_prefers_the_law_the_points_came_from():
    ideal = select_force_law(GAPS_M, ideal_points(GAPS_M, noise_a=2e-3, seed=1), WEIGHT_N)
    assert ideal.preferred == "ideal" or ideal.b1_ci_contains_zero
    assert ideal.b1_ci_contains_zero and ideal.f_p_value > 0.05
    curved = select_force_law(GAPS_B_M, appendix_b_points(GAPS_B_M, noise_a=5e-3, seed=2), B_WEIGHT_N)
    assert curved.preferred == "appendix_b" and curved.evidence == "very strong"
    assert curved.delta_bic > 10 and curved.delta_aic > 10 and not curved.b1_ci_contains_zero
    assert curved.akaike_weight_appendix_b == pytest.approx(1.0)
    assert "B.11" in curved.message
    plain = json.loads(json.dumps(curved.to_dict()))  # JSON-able, both fits inside
    assert plain["appendix_b"]["b1_per_m"] == pytest.approx(curved.appendix_b.b1_per_m)
    assert len(plain["ideal"]["residuals_a"]) == GAPS_B_M.size


def test_information_criteria_have_the_stated_gaussian_form():
    """Unknown variance: -2 ln L = n ln(2 pi RSS / n) + n; p = 3 (ideal) and 4 (B.11) with sigma^2."""
    i = ideal_points(GAPS_M, noise_a=2e-3, seed=5)
    sel = select_force_law(GAPS_M, i, WEIGHT_N, criterion="aic")
    n = GAPS_M.size
    for fit, p, aic, bic in ((sel.ideal, 3, sel.aic_ideal, sel.bic_ideal),
                             (sel.appendix_b, 4, sel.aic_appendix_b, sel.bic_appendix_b)):
        m2l = n * math.log(2 * math.pi * np.sum(fit.residuals_a**2) / n) + n
        assert aic == pytest.approx(m2l + 2 * p, rel=1e-12)
        assert bic == pytest.approx(m2l + p * math.log(n), rel=1e-12)
    assert sel.delta_aic == pytest.approx(sel.aic_ideal - sel.aic_appendix_b)
    assert sel.criterion == "aic" and sel.likelihood.startswith("gaussian, unknown")


def test_b1_at_its_singular_bound_is_an_unsuccessful_result():
    """Points that rise like 1 / (x_max - x) beyond B.11's reach: b1 runs into 1 / max(gap)."""
    x = np.linspace(1e-3, 8.8e-3, 18)
    i = 0.01 / (8.8e-3 * 1.00001 - x) ** 2
    fit = fit_appendix_b_force_law(x, i, 10.2)
    assert not fit.success and "bound" in fit.message and math.isnan(fit.b1_per_m)
    sel = select_force_law(x, i, 10.2)
    assert sel.preferred == "ideal" and "failed" in sel.message


def test_falling_current_is_an_unsuccessful_ideal_fit():
    fit = fit_ideal_force_law(GAPS_M, 2.0 - 100 * GAPS_M, WEIGHT_N, operating_gap_m=X_M)
    assert not fit.success and "not positive" in fit.message
    assert math.isnan(fit.k_n_m2_a2) and fit.operating_point is None


def test_bad_input_names_the_argument():
    i = ideal_points(GAPS_M, noise_a=2e-3, seed=1)
    with pytest.raises(IdentificationInputError, match="gap_m"):
        fit_ideal_force_law(GAPS_M[:2], i[:2], WEIGHT_N)  # too few points
    with pytest.raises(IdentificationInputError, match="gap_m"):
        fit_ideal_force_law(np.full(5, 5e-3), i[:5], WEIGHT_N)  # one distinct gap
    bad = i.copy()
    bad[3] = np.inf
    with pytest.raises(IdentificationInputError, match="drop_current_a"):
        fit_ideal_force_law(GAPS_M, bad, WEIGHT_N)
    with pytest.raises(IdentificationInputError, match="drop_current_a"):
        fit_ideal_force_law(GAPS_M, i[:-1], WEIGHT_N)
    with pytest.raises(IdentificationInputError, match="current_sigma_a"):
        fit_ideal_force_law(GAPS_M, i, WEIGHT_N, current_sigma_a=-1.0)
    with pytest.raises(IdentificationInputError, match="weight_n"):
        fit_ideal_force_law(GAPS_M, i, 0.0)
    with pytest.raises(IdentificationInputError, match="operating_gap_m"):
        fit_ideal_force_law(GAPS_M, i, WEIGHT_N, method="tangent")
    with pytest.raises(IdentificationInputError, match="method"):
        fit_ideal_force_law(GAPS_M, i, WEIGHT_N, method="spline")  # type: ignore[arg-type]
    with pytest.raises(IdentificationInputError, match="confidence"):
        fit_ideal_force_law(GAPS_M, i, WEIGHT_N, confidence=95)
    with pytest.raises(IdentificationInputError, match="gap_m"):
        fit_appendix_b_force_law(np.array([1e-3, 1e-3, 2e-3, 2e-3]), np.ones(4), WEIGHT_N)
    with pytest.raises(IdentificationInputError, match="criterion"):
        select_force_law(GAPS_M, i, WEIGHT_N, criterion="waic")  # type: ignore[arg-type]
