"""Analysis helpers: crossover closed form, worst-case gain curve, D,G-K never worse than its start."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from maglev_control.robust import DGKOptions, analyze, crossover_frequency, dgk_iteration, worst_case_gain
from maglev_control.robust.dgk import augment_dg
from maglev_control.robust.dk import scale_plant
from maglev_control.robust.systems import as_ss, freqresp, lft_lower


def test_crossover_of_an_integrator_loop():
    # |G K| = 100 / w crosses 1 at w = 100 rad/s
    g, k = ct.ss(ct.tf([1.0], [1.0, 0.0])), as_ss(100.0)
    assert crossover_frequency(g, k, np.logspace(0, 4, 801)) == pytest.approx(100.0, rel=1e-3)


def test_worst_case_gain_grows_with_the_perturbation_size(additive_problem, additive_dk):
    k = additive_dk.controller
    w = np.logspace(0, 4, 40)
    curve = worst_case_gain(
        additive_problem, k, np.array([0.2, 0.6, 0.9]), freq_rad_s=w, bisections=12, gamma_range=(0.1, 10.0)
    )
    assert np.all(np.diff(curve.upper) >= 0) and curve.upper[-1] > curve.upper[0]
    assert np.all(curve.lower <= curve.upper * 1.01)
    # at alpha -> 0 the worst case is the nominal performance norm ||e/d|| on the grid
    nominal = np.max(np.abs(freqresp(additive_problem.closed_loop(k), w)[:, 1, 1]))
    small = worst_case_gain(
        additive_problem, k, np.array([1e-3]), freq_rad_s=w, bisections=12, gamma_range=(0.1, 10.0)
    )
    assert small.upper[0] == pytest.approx(nominal, rel=0.01)


def test_dg_augmentation_without_g_is_the_d_scaled_plant_over_beta(structured_problem):
    d = [as_ss(2.0), as_ss(0.5), as_ss(3.0), as_ss(1.5), as_ss(1.0)]
    beta = 0.8
    pa = augment_dg(structured_problem, d, [None] * 5, beta)
    pd = scale_plant(structured_problem, d)
    w = np.array([0.3, 30.0])
    a, b = freqresp(pa, w), freqresp(pd, w)
    np.testing.assert_allclose(a[:, :, :5], b[:, :, :5] / beta, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(a[:, :, 5:], b[:, :, 5:], rtol=1e-9, atol=1e-15)


def test_dgk_never_returns_a_worse_mixed_peak_than_its_start(structured_problem, structured_dk):
    start = analyze(structured_problem, structured_dk.controller, mixed=True)
    res = dgk_iteration(
        structured_problem, DGKOptions(initial_controller=structured_dk.controller, max_iter=1)
    )
    assert res.success
    assert res.peak_mu <= start.rp.upper_peak * (1 + 1e-6)
    assert res.history[0].peak_mu == pytest.approx(start.rp.upper_peak, rel=1e-6)


def test_dg_augmented_plant_realises_the_scaled_condition(structured_problem, structured_dk):
    # F_l(P_a, K) = D M D^-1 G_h / beta - G_N with the fitted D, G_h, G_N (Hata eq. 7.18)
    from maglev_control.robust import MuOptions, UpperBoundOptions, mu_bounds
    from maglev_control.robust.dgk import g_scalings
    from maglev_control.robust.dk import block_orders, fit_block_scales

    prob, k = structured_problem, structured_dk.controller
    w = prob.freq_rad_s[::4]
    m = freqresp(prob.closed_loop(k), w)
    b = mu_bounds(
        m,
        prob.structure,
        freq_rad_s=w,
        options=MuOptions(upper=UpperBoundOptions(g_penalty=1e-3), lower=None),
    )
    opts = DGKOptions()
    d = [f.system for f in fit_block_scales(b, block_orders(prob.structure, None), opts.dk)]
    hn = g_scalings(b, b.upper_peak, opts)
    pa = augment_dg(prob, d, hn, b.upper_peak)
    got = freqresp(lft_lower(pa, k, 1, 1), w)
    dval = np.stack([freqresp(x, w)[:, 0, 0] for x in d], axis=1)
    gh = np.stack([np.ones(w.size) if h is None else freqresp(h, w)[:, 0, 0] for h in hn], axis=1)
    gn = np.stack([np.zeros(w.size) if h is None else freqresp(h, w)[:, 1, 0] for h in hn], axis=1)
    expected = dval[:, :, None] * m / dval[:, None, :] * gh[:, None, :] / b.upper_peak
    expected[:, np.arange(5), np.arange(5)] -= gn
    # Rounding, against the matrix's norm (~1): a 60-state realisation at 0.02 rad/s keeps about
    # 1e-5 of it, and how much depends on the BLAS kernel (OpenBLAS Zen and Haswell 1.5e-5,
    # SkylakeX 1.6e-6; the D-K before it differs too). A wrong term is of the order of the norm.
    error = np.abs(got - expected).max(axis=(1, 2))
    assert np.all(error <= 1e-4 * np.linalg.norm(expected, 2, axis=(1, 2))), error.max()
