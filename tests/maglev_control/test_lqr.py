"""The lqr law: discrete LQR + steady-state Kalman current estimator, and its continuous form."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg
from control_sim import LinearSim

from maglev_control import LQRSettings, check_nominal_stability, closed_loop, get_law
from maglev_control.laws import optimal
from maglev_control.plant_info import zoh

DT_1KHZ = 1e-3


def test_discrete_lqr_stable_at_1khz_for_both_balls(ball_plant) -> None:
    report = check_nominal_stability(ball_plant, get_law("lqr").design(ball_plant, DT_1KHZ))
    assert report.stable_discrete and report.stable_continuous, report.message


def _optimality_residual(phi, gamma, Q, R, K):
    """Relative change of K after one policy-iteration step (0 at the Riccati solution)."""
    P = scipy.linalg.solve_discrete_lyapunov((phi - gamma @ K).T, Q + K.T @ R @ K)
    return np.abs(np.linalg.solve(R + gamma.T @ P @ gamma, gamma.T @ P @ phi) - K).max() / np.abs(K).max()


def test_gains_are_the_riccati_solutions_and_agree_with_python_control(ball_plant) -> None:
    ctrl = get_law("lqr").design(ball_plant, DT_1KHZ)
    s = get_law("lqr").default_settings(ball_plant)
    Q, R = np.diag([s.q_gap, s.q_velocity, s.q_current]), np.array([[s.r]])
    phi, gamma, _ = zoh(ball_plant, DT_1KHZ)
    K = np.array(ctrl.metadata["K"])
    assert _optimality_residual(phi, gamma, Q, R, K) < 1e-10
    G = np.hstack([ball_plant.E, ball_plant.B])
    W = G @ np.diag([s.force_noise_n**2, s.command_noise**2]) @ G.T * DT_1KHZ
    Qd = optimal.van_loan_covariance(ball_plant.A, W, DT_1KHZ)
    Rd = np.diag([s.gap_noise_m**2, s.current_noise_a**2])
    L_pred = phi @ np.array(ctrl.metadata["M"])  # predictor gain of the same filter (dual problem)
    assert _optimality_residual(phi.T, ball_plant.C.T, Qd, Rd, L_pred.T) < 1e-10
    # python-control (slycot) solves the same equations, less tightly (residuals 1e-8 .. 1e-6)
    K_d, _, _ = control.dlqr(phi, gamma, Q, R)
    K_c, _, _ = control.lqr(ball_plant.A, ball_plant.B, Q, R)
    L_ct, _, _ = control.dlqe(phi, np.eye(3), ball_plant.C, Qd, Rd)
    np.testing.assert_allclose(K, K_d, rtol=1e-5)
    np.testing.assert_allclose(-ctrl.Cc, K_c, rtol=1e-5)
    np.testing.assert_allclose(L_pred, L_ct, rtol=1e-4, atol=1e-9)


def test_voltage_mode_weights_are_scaled_by_the_coil_conductance(hata_plant) -> None:
    s = get_law("lqr").default_settings(hata_plant)
    r0_ohm = -hata_plant.A[2, 2] / hata_plant.B[2, 0]
    assert s.r == pytest.approx(1.0 / r0_ohm**2)
    assert s.command_noise == pytest.approx(0.01 * r0_ohm)
    assert get_law("lqr").describe_settings(hata_plant)[3].unit == "1/V^2"


def test_discrete_form_converges_to_continuous(ball_plant) -> None:
    law = get_law("lqr")
    cont = np.linalg.eigvals(closed_loop(ball_plant, law.design(ball_plant, DT_1KHZ), "continuous").A)
    for dt, tol in ((1e-3, 0.05), (1e-4, 5e-4)):  # relative error of the worst closed-loop pole
        z = np.linalg.eigvals(closed_loop(ball_plant, law.design(ball_plant, dt), "discrete").A)
        s = np.log(z.astype(complex)) / dt
        assert max(np.min(np.abs(s - c)) / abs(c) for c in cont) < tol


def test_state_is_a_plant_estimate(ball_plant) -> None:
    ctrl = get_law("lqr").design(ball_plant, DT_1KHZ)
    assert ctrl.state_kind == "plant_estimate"
    np.testing.assert_array_equal(ctrl.x_ref, ball_plant.x_eq)
    from maglev_control import ControllerRuntime

    sim = LinearSim(ball_plant, DT_1KHZ, dx0=[0.3e-3, 0.0, 0.0])
    runtime = ControllerRuntime(ctrl)  # starts believing dx = 0
    errors = []
    for _ in range(200):
        command, _ = runtime.step(sim.measure())
        sim.apply(command)
        errors.append(np.abs(runtime.state[1] - sim.dx[1]))  # velocity, not measured
    assert errors[-1] < 1e-6 * max(errors)
    assert abs(sim.dx[0]) < 1e-6


def test_settings_reject_bad_noise() -> None:
    from maglev_control import SettingsError

    with pytest.raises(SettingsError, match="gap_noise_m"):
        LQRSettings(gap_noise_m=0.0)


# -- the difference form (Hasegawa eq. 19: the state read from the measurements) ------------------
@pytest.fixture(scope="module")
def plate():
    from maglev_plant.models import load_model

    return load_model("plate_hasegawa").linearize()


def test_difference_form_is_the_continuous_gain_on_positions_differences_and_currents(plate) -> None:
    from maglev_control.runtime import ControllerRuntime

    settings = {"q_gap": 1.0, "q_velocity": 1.0, "q_current": 1.0, "r": 1.0, "estimator": "difference",
                "discretization": "backward", "derivative_filter_s": 0.0}
    ctrl = get_law("lqr").design(plate, DT_1KHZ, LQRSettings().updated(settings))
    K = np.array(ctrl.metadata["K_continuous"])
    K_c, _, _ = control.lqr(plate.A, plate.B, np.eye(15), np.eye(5))
    np.testing.assert_allclose(K / np.abs(K).max(), K_c / np.abs(K).max(), rtol=0, atol=1e-8)  # eq. (20)
    # the paper's law by hand: q = Phi_s^-1 (gaps - y_ref), rate = (q_k - q_{k-1}) / dt, currents measured
    to_q = np.linalg.inv(plate.C[:5, :5])
    rng = np.random.default_rng(4)
    run = ControllerRuntime(ctrl)
    q_prev = np.zeros(5)
    for _ in range(3):
        y = plate.y_eq + np.r_[rng.uniform(-1e-6, 1e-6, 5), rng.uniform(-1e-3, 1e-3, 5)]  # inside the +-30 V
        q = to_q @ (y[:5] - plate.y_eq[:5])
        expected = plate.u_eq - K @ np.r_[q, (q - q_prev) / DT_1KHZ, y[5:] - plate.y_eq[5:]]
        command, saturated = run.step(y)
        assert not saturated.any()
        np.testing.assert_allclose(command, expected, rtol=1e-9, atol=1e-9)
        q_prev = q


def test_difference_form_converges_to_the_continuous_design(ball_plant) -> None:
    law = get_law("lqr")
    K = -law.design(ball_plant, DT_1KHZ).Cc  # the continuous gain, the same in both forms
    design = np.linalg.eigvals(ball_plant.A - ball_plant.B @ K).real.max()
    errors = []
    for rate_hz in (1e3, 1e4, 1e5):
        ctrl = law.design(ball_plant, 1.0 / rate_hz, law.default_settings(ball_plant).updated(
            {"estimator": "difference"}))
        report = check_nominal_stability(ball_plant, ctrl)
        assert report.stable_discrete and report.stable_continuous, report.message
        slowest = np.log(np.abs(report.closed_loop_poles_discrete)).max() * rate_hz
        errors.append(abs(slowest - design))
    assert errors[0] > errors[1] > errors[2] and errors[2] < 0.005 * abs(design)


def test_difference_form_refuses_a_plant_with_more_modes_than_sensors() -> None:
    from maglev_control.errors import LawDesignError
    from maglev_plant.models import load_model

    rig = load_model("plate_hasegawa", "hasegawa2006_rig", {
        "mode_x_index": (0, 1, 0, 1, 0, 2), "mode_y_index": (0, 0, 1, 1, 2, 0),
        "amplifier_bandwidth_hz": 0.0, "sensor_filter_hz": 0.0}).linearize()
    with pytest.raises(LawDesignError, match="needs the Kalman form"):
        get_law("lqr").design(rig, DT_1KHZ, LQRSettings(estimator="difference", r=1.0))


def test_an_unknown_estimator_names_the_setting() -> None:
    from maglev_control.errors import SettingsError

    with pytest.raises(SettingsError, match="estimator"):
        LQRSettings(estimator="luenberger")


def test_difference_form_refuses_a_plant_with_lag_states_and_says_what_it_has() -> None:
    from maglev_control.errors import LawDesignError
    from maglev_plant.models import load_model

    lagged = load_model("plate_hasegawa", "hasegawa2006_rig", {
        "mode_x_index": (0, 1, 0, 1, 0), "mode_y_index": (0, 0, 1, 1, 2)}).linearize()
    with pytest.raises(LawDesignError, match="got 10 position, 5 velocity, 5 current, 5 voltage"):
        get_law("lqr").design(lagged, DT_1KHZ, LQRSettings(estimator="difference", r=1.0))
    # the Kalman form takes it (the amplifier's voltage state gets no weight)
    assert get_law("lqr").design(lagged, DT_1KHZ, LQRSettings(r=1.0)).n_states == lagged.n_states
