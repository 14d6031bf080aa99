"""Sample integrator: error against solve_ivp, and the kernels called from compiled loops."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp
from scipy.signal import place_poles

from maglev_plant import ModelArgumentError, ModelDimensionError, PlantEvent, load_model

GAP_ERROR_BOUND_M = 1e-10  # the per-sample bound promised in the model docstrings

VARIANTS = [
    ("ball_inoue", "inoue2004_theory", {}, 2.0e-3, 1.0),
    ("ball_inoue", "inoue2004_experiment", {}, 2.0e-3, 1.0),
    ("ball_hata", "hata1998", {"coil_model": "A"}, 1.5e-3, 0.5),
    ("ball_hata", "hata1998", {"coil_model": "B"}, 1.5e-3, 0.5),
    ("ball_hata", "hata1998", {"coil_model": "eddy"}, 1.5e-3, 0.5),
    ("ball_hata", "hata1998", {"coil_model": "eddy", "eddy_force_current": "magnetising"}, 1.5e-3, 0.5),
]


def _reference(kern, x0, u, dt_s):
    def field(t, x):
        return kern.rhs(t, x, u, 0.0, kern.params)

    sol = solve_ivp(field, (0.0, dt_s), x0, method="DOP853", rtol=1e-13, atol=1e-13)
    assert sol.success
    return sol.y[:, -1]


@pytest.mark.parametrize(("name", "set_name", "overrides", "gap_dev_m", "current_dev_a"), VARIANTS)
def test_per_sample_error_against_dop853(name, set_name, overrides, gap_dev_m, current_dev_a):
    # states around the set point (+-gap_dev, +-0.3 m/s, +-current_dev, eddy currents 0.05 A),
    # command at its equilibrium value and at both limits, held for one sample
    model = load_model(name, set_name, overrides)
    kern = model.kernels()
    x_eq, u_eq = model.equilibrium()
    commands = [u_eq, model.linearize().command_min, model.linearize().command_max]
    sample_times = (1e-3,) if name == "ball_inoue" else (1e-4, 1e-3)
    worst = 0.0
    deviations = ((-gap_dev_m, gap_dev_m), (-0.3, 0.3), (-current_dev_a, current_dev_a))
    for dev in itertools.product(*deviations):
        x0 = x_eq.copy()
        x0[:3] += dev
        x0[3:] = 0.05
        for u, dt_s in itertools.product(commands, sample_times):
            result = model.step(x0, u, 0.0, dt_s)
            assert result.event is PlantEvent.NONE
            worst = max(worst, abs(result.x[0] - _reference(kern, x0, u, dt_s)[0]))
    assert worst < GAP_ERROR_BOUND_M


def test_step_argument_checks():
    model = load_model("ball_inoue")
    x_eq, u_eq = model.equilibrium()
    with pytest.raises(ModelArgumentError, match="dt_s: must be > 0 s"):
        model.step(x_eq, u_eq, 0.0, 0.0)
    with pytest.raises(ModelArgumentError, match="force_n: must be finite"):
        model.step(x_eq, u_eq, np.inf, 1e-3)
    with pytest.raises(ModelDimensionError, match="applied has non-finite"):
        model.step(x_eq, [np.nan], 0.0, 1e-3)


def _make_pd_loop(step, sense, actuate):
    """Closure factory: the kernels are captured, the loop is compiled with them."""

    @njit
    def run(x0, params, n_samples, dt_s, gap_ref_m, i0_a, kp_a_m, kd_a_s_m):
        x = x0.copy()
        offset = np.zeros(1)
        cmd = np.empty(1)
        gap_prev = sense(x, params)[0][0]
        n_events = 0
        for _ in range(n_samples):
            gap = sense(x, params)[0][0]
            cmd[0] = i0_a + kp_a_m * (gap - gap_ref_m) + kd_a_s_m * (gap - gap_prev) / dt_s
            gap_prev = gap
            applied, _ = actuate(cmd, offset, params)
            x, event = step(x, applied, 0.0, dt_s, params)
            n_events += event != 0
        return x, n_events

    return run


@njit
def _state_feedback_loop(step, actuate, x0, params, n_samples, dt_s, x_ref, u_ref, gain):
    """First-class function arguments: ``step`` and ``actuate`` are passed in."""
    x = x0.copy()
    offset = np.zeros(1)
    cmd = np.empty(1)
    n_events = 0
    for _ in range(n_samples):
        cmd[0] = u_ref[0] - np.dot(gain, x - x_ref)
        applied, _ = actuate(cmd, offset, params)
        x, event = step(x, applied, 0.0, dt_s, params)
        n_events += event != 0
    return x, n_events


def test_kernels_in_compiled_loops():
    # alpha = 0.008 s (Inoue section 4, Fig. 9): with 0.011 s the sampled PD below (1 kHz, backward
    # difference) is not stable although the continuous one is (limit alpha < kD / kP = 0.0129 s)
    model = load_model("ball_inoue", overrides={"current_lag_s": 0.008})
    kern = model.kernels()
    x_eq, u_eq = model.equilibrium()
    x0 = x_eq + np.array([0.5e-3, 0.0, 0.0])
    run = _make_pd_loop(kern.step, kern.sense, kern.actuate)
    # Inoue's PD gains (eq. 8, 10) at 1 kHz from 0.5 mm off the set point: 100,000 samples, settles
    x_end, n_events = run(x0, kern.params, 100_000, 1e-3, x_eq[0], u_eq[0], 1.368e3, 17.6)
    assert n_events == 0
    np.testing.assert_allclose(x_end, x_eq, atol=1e-9)
    # the Python API runs the same kernels: identical numbers
    x_py = x0.copy()
    gap_prev = model.sense(x_py)[0][0]
    for _ in range(50):
        gap = model.sense(x_py)[0][0]
        applied, _ = model.actuate([u_eq[0] + 1.368e3 * (gap - x_eq[0]) + 17.6 * (gap - gap_prev) / 1e-3])
        gap_prev = gap
        x_py = model.step(x_py, applied, 0.0, 1e-3).x
    np.testing.assert_array_equal(run(x0, kern.params, 50, 1e-3, x_eq[0], u_eq[0], 1.368e3, 17.6)[0], x_py)
    # passed as arguments: Hata model A (12-bit DAC on) under pole-placement state feedback, 10 s
    hata = load_model("ball_hata")
    hk = hata.kernels()
    xh, uh = hata.equilibrium()
    lin = hata.linearize()
    gain = np.ascontiguousarray(place_poles(lin.A, lin.B, [-100.0, -120.0, -140.0]).gain_matrix[0])
    x_end, n_events = _state_feedback_loop(
        hk.step, hk.actuate, xh + np.array([0.3e-3, 0.0, 0.0]), hk.params, 100_000, 1e-4, xh, uh, gain
    )
    assert n_events == 0
    assert abs(x_end[0] - xh[0]) < 1e-6  # within the DAC's 24 mV resolution of the set point
