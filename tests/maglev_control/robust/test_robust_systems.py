"""State-space helpers: frequency response and LFTs agree with their matrix definitions."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from maglev_control.robust import DimensionError, freqresp, lft_lower, lft_lower_matrix, lft_upper_matrix
from maglev_control.robust.systems import as_ss


def test_freqresp_matches_the_transfer_function():
    g = ct.tf([2.0, 3.0], [1.0, 0.4, 9.0])
    w = np.array([0.1, 3.0, 40.0])
    resp = freqresp(ct.ss(g), w)[:, 0, 0]
    expected = (2.0 * 1j * w + 3.0) / ((1j * w) ** 2 + 0.4 * 1j * w + 9.0)
    np.testing.assert_allclose(resp, expected, rtol=1e-12)


def test_state_space_lower_lft_equals_the_matrix_formula(rng):
    p = ct.rss(4, 3, 3, strictly_proper=False)
    p = ct.ss(p.A - 3 * np.eye(4), p.B, p.C, p.D)
    k = ct.ss([[-2.0]], [[1.0]], [[0.5]], [[0.1]])
    w = np.array([0.3, 2.0, 17.0])
    closed = freqresp(lft_lower(p, k, 1, 1), w)
    by_matrix = lft_lower_matrix(freqresp(p, w), freqresp(k, w), 2, 2)
    np.testing.assert_allclose(closed, by_matrix, rtol=1e-9, atol=1e-12)


def test_upper_lft_of_a_scalar_loop():
    # z = a w + b d, e = c w + g d, w = delta z  ->  e/d = g + c delta b / (1 - a delta)
    a, b, c, g, delta = 0.3, 2.0, -1.0, 0.5, 0.7
    m = np.array([[a, b], [c, g]])
    got = lft_upper_matrix(m, np.array([[delta]]))
    assert got[0, 0] == pytest.approx(g + c * delta * b / (1 - a * delta))


def test_lower_lft_rejects_wrong_controller_size():
    p = ct.ss(-np.eye(2), np.ones((2, 2)), np.ones((2, 2)), np.zeros((2, 2)))
    with pytest.raises(DimensionError, match="K: is 2x1"):
        lft_lower(p, as_ss(np.zeros((2, 1))), 1, 1)
