"""Shooting and Floquet multipliers against closed forms: the linear forced oscillator and Duffing's fold."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from orbit_fixtures import duffing, duffing_field, duffing_jac, linear_response

from maglev_experiments.simulation.orbits import (
    ContinuationOptions,
    ForcedSystem,
    ShootingOptions,
    response_curve,
    solve_orbit,
)

W0, ZETA, F0 = 2 * np.pi, 0.02, 1.0


def _oscillator(method: str) -> ForcedSystem:
    return ForcedSystem.continuous(
        "osc",
        duffing_field,
        duffing_jac,
        np.array([W0, ZETA, 0.0]),
        method=method,
        state_names=("x_m", "v_m_s"),
        z_eq=np.zeros(2),
        obs_index=0,
        obs_ref=0.0,
        state_scale=np.array([F0 / W0**2, F0 / W0]),
        f0_n=F0,
        steps_per_period=256,
    )


@pytest.mark.parametrize(("method", "tol"), [("rk4", 1e-6), ("sdirk3", 1e-4)])
@pytest.mark.parametrize("freq_hz", [0.5, 1.0, 1.7])
def test_linear_oscillator_orbit_and_multipliers(method: str, tol: float, freq_hz: float) -> None:
    # x = Re(X e^{iwt}), X = f0 / (w0^2 - w^2 + 2i zeta w0 w); multipliers exp(lambda T), lambda eig of A
    system = _oscillator(method)
    orbit = solve_orbit(system, freq_hz)
    assert orbit.success, orbit.message
    x = linear_response(W0, ZETA, F0, freq_hz)
    w = 2 * np.pi * freq_hz
    np.testing.assert_allclose(orbit.states[0], [x.real, -w * x.imag], atol=tol * abs(x) * w)
    assert orbit.amplitude_m == pytest.approx(abs(x), rel=tol)
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-(W0**2), -2 * ZETA * W0]]))
    expected = np.sort_complex(np.exp(lam / freq_hz))
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), expected, atol=tol)
    assert orbit.stable


def test_multipliers_do_not_depend_on_the_number_of_segments() -> None:
    # BifurcationKit issue #343: multipliers must be the same with 1 and 4 shooting segments
    system = duffing(k3=-10.0, zeta=0.01, f0_n=0.5)
    one = solve_orbit(system, 0.96, options=ShootingOptions(segments_per_period=1))
    four = solve_orbit(system, 0.96, guess=one.states[0], options=ShootingOptions(segments_per_period=4))
    assert one.success and four.success
    np.testing.assert_allclose(np.sort_complex(four.multipliers), np.sort_complex(one.multipliers), atol=1e-6)
    np.testing.assert_allclose(four.states[0], one.states[0], atol=1e-9)


def _hb_folds(k3: float, f0: float) -> np.ndarray:
    """Fold frequencies (Hz) of first-order harmonic balance,
    [(w0^2 - w^2 + 3/4 k3 a^2)^2 + (2 zeta w0 w)^2] a^2 = f0^2, as the extrema of w(a) on the upper branch."""
    a = np.linspace(0.05, 1.2, 200001)
    g = W0**2 + 0.75 * k3 * a**2
    c = 2 * ZETA_D * W0
    # w^2 solves (g - s)^2 + c^2 s = (f0 / a)^2 for s = w^2; take the root that exists, both signs
    out = []
    for sign in (1.0, -1.0):
        disc = (2 * g - c**2) ** 2 - 4 * (g**2 - (f0 / a) ** 2)
        s = (2 * g - c**2 + sign * np.sqrt(np.where(disc >= 0, disc, np.nan))) / 2
        w = np.sqrt(np.where(s > 0, s, np.nan)) / (2 * np.pi)
        dw = np.diff(w)
        idx = np.flatnonzero(np.sign(dw[:-1]) * np.sign(dw[1:]) < 0)
        out += list(w[idx + 1])
    return np.sort(np.array(out))


ZETA_D = 0.01


@pytest.mark.parametrize("k3", [-10.0, 10.0])
def test_duffing_fold_matches_harmonic_balance(k3: float) -> None:
    system = duffing(k3=k3, zeta=ZETA_D, f0_n=0.5)
    seen: list[tuple[int, float]] = []
    curve = response_curve(system, 0.7, 1.3, max_period=1, continuation=ContinuationOptions(param_scale=0.1),
                           callback=lambda period, point: seen.append((period, point.lam)))
    # progress: every point after each branch's start, in the order made
    assert seen == [(b.period, p.lam) for b in curve.branches for p in b.points[1:]]
    folds = np.sort([b.freq_hz for b in curve.bifurcations if b.kind == "fold"])
    expected = _hb_folds(k3, 0.5)
    assert folds.size == 2 and expected.size == 2
    np.testing.assert_allclose(folds, expected, rtol=5e-3)  # first-order HB neglects the 3rd harmonic
    if k3 < 0:
        assert folds.max() < 1.0  # softening: the curve leans to low frequency
    else:
        assert folds.min() > 1.0  # hardening
    assert all(b.located and abs(b.multiplier - 1.0) < 1e-6 for b in curve.bifurcations)
    assert all(b.bracket[1] - b.bracket[0] < 1e-6 for b in curve.bifurcations)  # located to 1e-6 Hz


def test_fold_location_is_stable_under_halving_the_step() -> None:
    folds = []
    for steps in (128, 256):
        system = dataclasses.replace(duffing(k3=-10.0, zeta=ZETA_D, f0_n=0.5), steps_per_period=steps)
        curve = response_curve(
            system, 0.8, 1.2, max_period=1, continuation=ContinuationOptions(param_scale=0.1)
        )
        folds.append(np.sort([b.freq_hz for b in curve.bifurcations if b.kind == "fold"]))
    np.testing.assert_allclose(folds[0], folds[1], atol=1e-5)
