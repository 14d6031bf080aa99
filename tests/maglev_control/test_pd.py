"""The PD law of Inoue et al. (2004) eq. (8), its sampled forms and its LQR design."""

from __future__ import annotations

import control
import numpy as np
import pytest

from maglev_control import PDSettings, check_nominal_stability, closed_loop, design_pd_by_lqr, get_law
from maglev_control.laws.pd import INOUE_KD_A_S_PER_M, INOUE_KP_A_PER_M
from maglev_control.laws.pd_discrete import PD_DISCRETIZATIONS

DT_1KHZ = 1e-3


def _pd(plant, dt_s=DT_1KHZ, **values):
    law = get_law("pd")
    return law.design(plant, dt_s, law.make_settings(plant, values))


@pytest.mark.parametrize(("alpha_s", "stable"), [(0.0125, True), (0.0132, False)])
def test_continuous_loop_stability_limit_of_inoue(make_inoue, alpha_s: float, stable: bool) -> None:
    # Inoue sec. 4: linear stability limit alpha = 0.013 with kP = 1.368 A/mm, kD = 0.0176 A s/mm
    plant = make_inoue(alpha_s=alpha_s)
    assert check_nominal_stability(plant, _pd(plant)).stable_continuous is stable


def test_continuous_form_is_the_ideal_pd(make_inoue) -> None:
    # Routh on m alpha s^3 + m s^2 + (Ki kD - Kx alpha) s + (Ki kP - Kx): limit alpha = kD/kP exactly
    ideal = INOUE_KD_A_S_PER_M / INOUE_KP_A_PER_M
    lo, hi = 0.012, 0.0135
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        plant = make_inoue(alpha_s=mid)
        lo, hi = (mid, hi) if check_nominal_stability(plant, _pd(plant)).stable_continuous else (lo, mid)
    assert abs(lo - ideal) / ideal < 1e-4
    # and the slow poles are those of the ideal cubic
    plant = make_inoue()
    a, b = plant.A, plant.B
    ideal_poles = np.linalg.eigvals(a + b @ np.array([[INOUE_KP_A_PER_M, INOUE_KD_A_S_PER_M, 0.0]]))
    cl = np.linalg.eigvals(closed_loop(plant, _pd(plant), "continuous").A)
    slow = np.sort_complex(cl[np.abs(cl) < 1e4])
    np.testing.assert_allclose(slow, np.sort_complex(ideal_poles), rtol=1e-5)


def test_discrete_pd_stable_at_1khz_for_both_balls(ball_plant) -> None:
    report = check_nominal_stability(ball_plant, _pd(ball_plant))
    assert report.stable_discrete, report.message
    assert np.abs(report.closed_loop_poles_discrete).max() < 0.999


def test_default_discretization_tracks_the_continuous_loop_and_converges(inoue_plant) -> None:
    cont = np.linalg.eigvals(closed_loop(inoue_plant, _pd(inoue_plant), "continuous").A)
    dominant = cont[np.argmax(cont.real)]  # -5.14 + 100.9j rad/s
    errors = []
    for dt in (1e-3, 1e-4, 1e-5):
        z = np.linalg.eigvals(closed_loop(inoue_plant, _pd(inoue_plant, dt), "discrete").A)
        s = np.log(z.astype(complex)) / dt
        errors.append(np.min(np.abs(s - dominant)))
    assert errors[0] < 1.5  # rad/s, at 1 kHz
    assert errors[2] < errors[1] < errors[0]
    assert errors[2] < 0.01


def test_naive_backward_difference_is_unstable_at_1khz(inoue_plant) -> None:
    # the lead's measurement: plain backward difference max |z| = 1.0005; zoh with tau = 0.5 ms 0.988
    naive = _pd(inoue_plant, discretization="backward", derivative_filter_s=0.0)
    zoh = _pd(inoue_plant, discretization="zoh", derivative_filter_s=0.5e-3)
    def radius(ctrl):
        return np.abs(check_nominal_stability(inoue_plant, ctrl).closed_loop_poles_discrete).max()

    assert radius(naive) == pytest.approx(1.0005, abs=1e-4)
    assert radius(zoh) == pytest.approx(0.988, abs=1e-3)


@pytest.mark.parametrize(
    ("method", "c2d"), [("zoh", "zoh"), ("tustin", "tustin"), ("backward", "backward_diff")]
)
def test_filtered_discretizations_equal_python_control_c2d(method: str, c2d: str) -> None:
    kp, kd, tau, dt = 1368.0, 17.6, 0.7e-3, 1e-3
    s = control.tf("s")
    ref = control.c2d(kp + kd * s / (tau * s + 1), dt, c2d)
    b0, b1, b2, p = PD_DISCRETIZATIONS[method](kp, kd, tau, dt)
    w = np.exp(-1j * np.linspace(0.1, 3.0, 7))  # z^-1 on the unit circle
    ours = (b0 + b1 * w + b2 * w**2) / (1 - p * w)
    np.testing.assert_allclose(ours, ref(1 / w), rtol=1e-9)


def test_hold_compensated_matches_inverse_hold_to_second_order() -> None:
    kp, kd, dt = 1368.0, 17.6, 1e-3
    for tau in (0.0, 1e-3):
        b0, b1, b2, p = PD_DISCRETIZATIONS["hold_compensated"](kp, kd, tau, dt)
        for x in (1e-2, 2e-2):  # s dt, s real
            f = (b0 + b1 * np.exp(-x) + b2 * np.exp(-2 * x)) / (1 - p * np.exp(-x))
            target = (kp + kd * x / dt) * x / (1 - np.exp(-x))
            assert abs(f - target) / target < 40 * x**3


def test_discrete_state_form_realises_the_coefficients(inoue_plant) -> None:
    ctrl = _pd(inoue_plant)
    b0, b1, b2, p = ctrl.metadata["discrete_coefficients_b0_b1_b2_p"]
    sys = control.ss(ctrl.Ad, ctrl.Byd[:, :1], ctrl.Cd, ctrl.Dd[:, :1], DT_1KHZ)
    z = np.exp(1j * 0.3)
    assert complex(sys(z)) == pytest.approx((b0 + b1 / z + b2 / z**2) / (1 - p / z), rel=1e-12)


def test_filter_methods_needing_tau_reject_zero(inoue_plant) -> None:
    from maglev_control import SettingsError

    with pytest.raises(SettingsError, match="derivative_filter_s"):
        _pd(inoue_plant, discretization="tustin", derivative_filter_s=0.0)


def test_design_pd_by_lqr_closed_form(inoue_plant) -> None:
    # eq. (7), alpha neglected: x'' = a x + b i, a = Kx/m, b = -Ki/m. The Riccati equation for
    # Q = diag(q1, q2), R = r gives K = [(a + sqrt(a^2 + b^2 q1/r))/b, sign(b) sqrt((2 p12 + q2)/r)]
    # with p12 = r K1 / b.
    a, b = inoue_plant.A[1, 0], inoue_plant.A[1, 2]
    q1, q2, r = 3.0e6, 50.0, 2.0
    k1 = (a + np.sqrt(a**2 + b**2 * q1 / r)) / b
    k2 = -np.sqrt((2 * r * k1 / b + q2) / r)
    gains = design_pd_by_lqr(inoue_plant, q_gap=q1, q_velocity=q2, r=r)
    assert gains.kp == pytest.approx(-k1, rel=1e-9)
    assert gains.kd == pytest.approx(-k2, rel=1e-9)
    assert gains.kc == 0.0 and gains.residualised


def test_design_pd_by_lqr_reproduces_inoue_gains(inoue_plant) -> None:
    # Inoue eq. (10) kP = 1.368 A/mm, kD = 0.0176 A s/mm "by LQR on eq. (7)"; the weights are not
    # printed. Q = diag(1 mm^-2, 0), R = 1 A^-2 (our inference) gives them within 1.2 %.
    gains = design_pd_by_lqr(inoue_plant, q_gap=1.0e6, q_velocity=0.0, r=1.0)
    assert gains.kp == pytest.approx(INOUE_KP_A_PER_M, rel=0.01)
    assert gains.kd == pytest.approx(INOUE_KD_A_S_PER_M, rel=0.015)


def test_full_state_pd_design_equals_lqr(hata_plant) -> None:
    gains = design_pd_by_lqr(hata_plant, q_gap=1e7, q_velocity=1e3, q_current=1.0, r=1e-3)
    K, _, _ = control.lqr(hata_plant.A, hata_plant.B, np.diag([1e7, 1e3, 1.0]), [[1e-3]])
    np.testing.assert_allclose([gains.kp, gains.kd, -gains.kc], -K[0], rtol=1e-8)


def test_voltage_mode_defaults_come_from_the_design(hata_plant) -> None:
    law = get_law("pd")
    defaults = law.default_settings(hata_plant)
    assert defaults.kp != INOUE_KP_A_PER_M and defaults.kc > 0
    specs = {s.name: s for s in law.describe_settings(hata_plant)}
    assert specs["kp"].unit == "V/m" and specs["kp"].default == defaults.kp
    # continuous PD + current feedback with those gains = the full-state LQR loop
    ctrl = law.design(hata_plant, DT_1KHZ, defaults)
    cl = np.linalg.eigvals(closed_loop(hata_plant, ctrl, "continuous").A)
    K = np.array([[defaults.kp, defaults.kd, -defaults.kc]])
    np.testing.assert_allclose(np.sort_complex(cl[np.abs(cl) < 1e4]),
                               np.sort_complex(np.linalg.eigvals(hata_plant.A + hata_plant.B @ K)), rtol=2e-4)


def test_gap_only_pd_cannot_move_the_pole_sum_of_a_voltage_driven_coil(hata_plant) -> None:
    # Hata model A with du = kP x + kD x' - kc i: M L s^3 + M (R + kc) s^2 + ... = 0, so the poles
    # sum to -(R + kc)/L whatever kP, kD (the 1e-7 s derivative filter moves them by < 0.1 %)
    L, R = 1.0 / hata_plant.B[2, 0], -hata_plant.A[2, 2] / hata_plant.B[2, 0]
    for kp, kd, kc in ((1e5, 5e3, 0.0), (3e5, 2e4, 0.0), (1e5, 5e3, 100.0)):
        ctrl = _pd(hata_plant, kp=kp, kd=kd, kc=kc)
        cl = np.linalg.eigvals(closed_loop(hata_plant, ctrl, "continuous").A)
        slow = cl[np.abs(cl) < 1e5]
        assert slow.sum().real == pytest.approx(-(R + kc) / L, rel=2e-3)


def test_pd_settings_validation() -> None:
    from maglev_control import SettingsError

    with pytest.raises(SettingsError, match="kp: must be finite"):
        PDSettings(kp=float("nan"))
    with pytest.raises(SettingsError, match=r"kd: -1\.0 is below its minimum"):
        PDSettings(kd=-1.0)
    with pytest.raises(SettingsError, match="discretization: 'euler' is not one of"):
        PDSettings(discretization="euler")
