"""The Inoue closed loop built from the toolkit's plant and PD law: the field against a local copy of
Inoue eq. (5), (9), Jacobians, stability limit, continuation against brute force, period doubling."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from maglev_control import get_law
from maglev_experiments.simulation.orbits import (
    DiagramOptions,
    LoopSpec,
    UnsupportedOperationError,
    build_loop,
    diagram,
    growth_rate,
    response_curve,
    solve_orbit,
    stability_limit,
)
from maglev_experiments.simulation.orbits.bifurcations import shift_distance
from maglev_experiments.simulation.orbits.closed_loop import closed_loop_kernels, dims_of
from maglev_plant.models import load_model

# Inoue eq. (10), SI
M, KM, DELTA, X0, ALPHA, KP, KD, G = 0.615, 62.817e-6, 2.148e-3, 5.25e-3, 0.011, 1368.0, 17.6, 9.8
I0 = (X0 + DELTA) * np.sqrt(M * G / KM)  # eq. (3)


def reference_field(z: np.ndarray, force_n: float) -> np.ndarray:
    """Inoue eq. (5) and (9) in absolute coordinates: m X'' = m g - km I^2/(X + delta)^2 + f,
    alpha I' = I0 + kP x + kD x' - I (ideal PD, eq. 8 with eq. 6)."""
    gap, vel, cur = z[:3]
    ic = I0 + KP * (gap - X0) + KD * vel
    return np.array([vel, G - KM * cur**2 / (M * (gap + DELTA) ** 2) + force_n / M, (ic - cur) / ALPHA])


def _field_jac(system):
    """The compiled closed-loop field and Jacobian the adapter composed (plant kernels + pd's matrices)."""
    kern = load_model("ball_inoue", "inoue2004_theory").kernels()
    nc = system.n_states - 3
    return closed_loop_kernels(kern.rhs, kern.jac, dims_of(3, 1, 2, nc, kern.params.size))


@pytest.mark.parametrize("z", [[5.25e-3, 0.0, I0], [4.1e-3, 0.07, 1.2], [6.9e-3, -0.11, 3.4]])
def test_field_matches_inoue_eq5_eq9(inoue_loop, z) -> None:
    field, _jac = _field_jac(inoue_loop)
    # the pd law realises kD x' with a vanishing derivative filter: pick its state xc so that
    # Cc xc + Dc e = kP x + kD x' (then the filter is on its slow manifold)
    lin = load_model("ball_inoue", "inoue2004_theory").linearize()
    ctrl = get_law("pd").design(lin, 1e-3)
    e = np.array([z[0] - X0, z[2] - I0])
    xc = (KP * e[0] + KD * z[1] - ctrl.Dc[0] @ e) / ctrl.Cc[0, 0]
    got = field(0.0, np.array([*z, xc]), 0.3, inoue_loop.params)
    np.testing.assert_allclose(got[:3], reference_field(np.array(z), 0.3), rtol=1e-6, atol=1e-9)


def test_jacobian_is_the_derivative_of_the_field(inoue_loop) -> None:
    field, jac = _field_jac(inoue_loop)
    z = np.array([4.6e-3, 0.05, 1.9, -6e-4])
    a, e = jac(0.0, z, 0.2, inoue_loop.params)
    for j in range(4):
        h = 1e-7 * max(abs(z[j]), 1e-3)
        dz = np.zeros(4)
        dz[j] = h
        fd = (field(0.0, z + dz, 0.2, inoue_loop.params) - field(0.0, z - dz, 0.2, inoue_loop.params)) / (
            2 * h
        )
        np.testing.assert_allclose(a[:, j], fd, rtol=1e-5, atol=1e-6 * np.max(np.abs(fd)))
    np.testing.assert_allclose(e, [0.0, 1.0 / M, 0.0, 0.0])


def test_alpha_stability_limit(inoue_loop) -> None:
    # closed form of (alpha s + 1)(m s^2 - kx) + ki (kP + kD s): Routh-Hurwitz gives alpha* = kD/kP;
    # the paper (section 4) states 0.013
    # eq. (7) with the lag (6) and the law's derivative filter tau: kD s / (tau s + 1)
    kx, ki = 2 * KM * I0**2 / (X0 + DELTA) ** 3, 2 * KM * I0 / (X0 + DELTA) ** 2
    lin = load_model("ball_inoue", "inoue2004_theory").linearize()
    tau = get_law("pd").design(lin, 1e-3).metadata["continuous_derivative_filter_s"]
    poles = np.roots(
        np.polyadd(
            np.polymul(np.polymul([ALPHA, 1.0], [M, 0.0, -kx]), [tau, 1.0]),
            ki * np.polyadd(KP * np.array([tau, 1.0]), [KD, 0.0]),
        )
    )
    assert growth_rate(inoue_loop) == pytest.approx(poles.real.max(), abs=1e-6)  # rad/s
    limit = stability_limit(inoue_loop, "current_lag_s", 0.005, 0.02, n_scan=8)
    assert limit.success and len(limit.limits) == 1
    assert limit.limits[0] == pytest.approx(KD / KP, abs=1e-6)
    assert limit.limits[0] == pytest.approx(0.013, abs=3e-4)


def test_continuation_agrees_with_brute_force_on_stable_branches(inoue_loop) -> None:
    curve = response_curve(inoue_loop, 13.0, 16.0, max_period=1)
    sweep = diagram(
        inoue_loop, 13.0, 16.0, 0.5, DiagramOptions("down", 150, 4), z0=curve.branches[0].points[0].u[:4]
    )
    checked = 0
    for f, peaks in zip(sweep.freqs_hz, sweep.peaks_m, strict=True):
        stable = [
            p.amplitude_m for b in curve.branches for p in b.points if p.stable and abs(p.lam - f) < 0.02
        ]
        if stable:
            assert min(abs(a - peaks.max()) for a in stable) < 0.01 * peaks.max()
            checked += 1
    assert checked >= 3


@pytest.fixture(scope="module")
def pd_window(inoue_loop):
    """T- and 2T-branches around the main-resonance period doubling C (Fig. 3, 5)."""
    return response_curve(inoue_loop, 11.9, 16.0, max_period=2)


def test_period_doubling_on_the_upper_branch(pd_window) -> None:
    pd = [b for b in pd_window.bifurcations if b.kind == "period_doubling" and b.period == 1]
    assert len(pd) == 1 and pd[0].located
    assert pd[0].multiplier.real == pytest.approx(-1.0, abs=1e-6)
    assert 12.0 < pd[0].freq_hz < 12.3  # paper: C between 12.3 and 12.2 Hz (computed: 12.146 Hz)


def test_branch_switching_lands_on_a_genuine_2t_orbit(inoue_loop, pd_window) -> None:
    two = [b for b in pd_window.branches if b.period == 2]
    assert two, pd_window.message
    branch = two[0]
    point = branch.points[len(branch.points) // 2]
    assert shift_distance(branch.problem, point) > 1e-3  # its T-shift is not itself
    z0 = point.u[:4]
    steps = inoue_loop.steps_per_period_at(point.lam)
    k = inoue_loop.kernels
    after_t, _, _ = k.flow(z0, 0.0, 1.0, steps, 1.0 / point.lam, inoue_loop.f0_n, inoue_loop.params, 0)
    after_2t, _, _ = k.flow(after_t, 1.0, 2.0, steps, 1.0 / point.lam, inoue_loop.f0_n, inoue_loop.params, 0)
    scale = inoue_loop.state_scale
    assert np.max(np.abs(after_2t - z0) / scale) < 1e-6
    assert np.max(np.abs(after_t - z0) / scale) > 1e-3


def test_period_doubling_is_stable_under_halving_the_step(inoue_loop, pd_window) -> None:
    halved = dataclasses.replace(inoue_loop, steps_per_period=2 * inoue_loop.steps_per_period)
    curve = response_curve(halved, 11.9, 16.0, max_period=1)
    found = [
        [b.freq_hz for b in c.bifurcations if b.kind == kind and b.period == 1]
        for c in (pd_window, curve)
        for kind in ("period_doubling", "fold")
    ]
    assert [len(f) for f in found] == [1, 1, 1, 1]  # C on the upper branch, B on the lower one
    assert found[0][0] == pytest.approx(found[2][0], abs=2e-3)
    assert found[1][0] == pytest.approx(found[3][0], abs=2e-3)


def test_sampled_form_orbit_and_exact_monodromy() -> None:
    system = build_loop(
        LoopSpec("ball_inoue", "inoue2004_theory", "pd", f0_n=0.98, form="sampled", dt_s=1e-3)
    )
    freq = 1.0 / (80 * 1e-3)  # 12.5 Hz: 80 samples per period exactly
    orbit = solve_orbit(system, freq, options=None)
    assert orbit.success and orbit.stable
    with pytest.raises(UnsupportedOperationError, match="whole number of samples"):
        response_curve(system, 12.0, 13.0)
    k = system.kernels
    z0 = orbit.states[0]
    _z1, phi, _, _, _, _ = k.flow_var(z0, 0.0, 1.0, 80, 1.0 / freq, system.f0_n, system.params, 0)
    for j in range(z0.size):
        h = 1e-6 * system.state_scale[j]
        dz = np.zeros(z0.size)
        dz[j] = h
        plus, _, _ = k.flow(z0 + dz, 0.0, 1.0, 80, 1.0 / freq, system.f0_n, system.params, 0)
        minus, _, _ = k.flow(z0 - dz, 0.0, 1.0, 80, 1.0 / freq, system.f0_n, system.params, 0)
        np.testing.assert_allclose(
            phi[:, j], (plus - minus) / (2 * h), rtol=1e-4, atol=1e-6 * np.abs(phi).max()
        )
