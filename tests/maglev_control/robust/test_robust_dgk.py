"""D,G-K scalings: exact G structure, the augmented plant realises the scaled condition, options."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from maglev_control.robust import DGKOptions, MuOptions, UpperBoundOptions, mu_bounds
from maglev_control.robust.dgk import augment_dg, g_pair, g_scalings, odd_basis, scaled_response
from maglev_control.robust.dk import block_orders, fit_block_scales
from maglev_control.robust.errors import OptionError
from maglev_control.robust.hinf import HinfOptions, hinf_synthesis
from maglev_control.robust.systems import freqresp, is_stable, lft_lower


@pytest.mark.parametrize(
    ("corners", "coef"),
    [
        (np.array([1.0, 10.0, 100.0]), np.array([0.5, -2.0, 1.0])),
        (np.logspace(0, 3, 4), np.array([3.0, -5.0, 8.0, -2.0])),  # complex spectral-factor poles
    ],
)
def test_g_pair_meets_the_scaling_identities_exactly(corners, coef):
    # Young's G scaling: |G_h|^2 = (1 + G^2)^-1 and G_N = j G G_h with G(w) real (module docstring)
    w = np.logspace(-3, 5, 400)
    g = odd_basis(w, corners) @ coef
    sys = g_pair(corners, coef)
    r = freqresp(sys, w)[:, :, 0]
    assert is_stable(sys)
    np.testing.assert_allclose(np.abs(r[:, 0]), 1.0 / np.sqrt(1.0 + g**2), rtol=1e-10)
    np.testing.assert_allclose(r[:, 1], 1j * g * r[:, 0], atol=1e-10)


@pytest.fixture(scope="module")
def scaled_case(structured_problem):
    """A stabilising controller (one H-infinity step), its mixed-bound scalings and their fits."""
    prob = structured_problem
    k = hinf_synthesis(prob.plant, 1, 1, HinfOptions(rel_tol=5e-2)).controller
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
    return prob, k, w, m, b, d, opts


def test_augmented_plant_of_the_old_controller_is_the_pointwise_scaled_matrix(scaled_case):
    # consistency check: F_l(P_a, K_old) = D M D^-1 G_h / beta - G_N on the grid, and its norm is
    # what the fitted scalings certify; with exact G structure it is >= 1 at the peak only through
    # the D / G fit errors (1 with exact scalings: sigma_max((N/beta - jG) G_h) = upper / beta)
    prob, k, w, m, b, d, opts = scaled_case
    beta = b.upper_peak
    hn = g_scalings(b, beta, opts)
    assert sum(h is not None for h in hn) == 3  # the three real blocks carry G
    got = freqresp(lft_lower(augment_dg(prob, d, hn, beta), k, 1, 1), w)
    want = scaled_response(m, prob, d, hn, beta, w)
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-8)
    norm = np.linalg.norm(want, ord=2, axis=(1, 2))
    assert 0.99 < np.max(norm) < 1.5


def test_scaled_response_without_g_is_the_d_scaled_loop_over_beta(scaled_case):
    prob, _, w, m, b, d, opts = scaled_case
    none = g_scalings(b, b.upper_peak, opts, scale=0.0)
    assert all(h is None for h in none)
    dv = np.stack([freqresp(x, w)[:, 0, 0] for x in d], axis=1)
    np.testing.assert_allclose(
        scaled_response(m, prob, d, none, 0.5, w), dv[:, :, None] * m / dv[:, None, :] / 0.5, rtol=1e-12
    )


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("g_steps", (), "g_steps"),
        ("g_steps", (1.5,), "g_steps"),
        ("g_ridge", -1.0, "g_ridge"),
        ("g_poles", 0, "g_poles"),
    ],
)
def test_bad_options_raise_naming_the_field(field, value, match):
    with pytest.raises(OptionError, match=match):
        replace(DGKOptions(), **{field: value})
