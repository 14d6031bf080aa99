"""Equilibria and linearisations against the papers' printed numbers and closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant import LinearModel, ModelArgumentError, load_model

# Inoue eq. (10): kP = 1.368 A/mm, kD = 0.0176 A s/mm, in SI
KP_A_M = 1.368e3
KD_A_S_M = 17.6


@pytest.mark.parametrize(
    ("set_name", "i0_printed_a"), [("inoue2004_theory", 2.291), ("inoue2004_experiment", 1.77)]
)
def test_inoue_equilibrium_current(set_name, i0_printed_a):
    # I0 printed in eq. (10) (theory) and section 5 (experiment); I0 from eq. (3)
    model = load_model("ball_inoue", set_name)
    x_eq, u_eq = model.equilibrium()
    assert x_eq[0] == pytest.approx(5.25e-3)
    assert x_eq[1] == 0.0
    assert x_eq[2] == pytest.approx(i0_printed_a, rel=3e-3)
    assert u_eq[0] == x_eq[2]
    np.testing.assert_allclose(model.rhs(0.0, x_eq, u_eq, 0.0), 0.0, atol=1e-12)


def test_hata_equilibrium_and_table_5_1_1():
    model = load_model("ball_hata")
    x_eq, u_eq = model.equilibrium()
    assert x_eq[2] == pytest.approx(0.789, rel=1e-2)  # Table 5.1.1: I = 0.789 A
    assert u_eq[0] == pytest.approx(24.8 * x_eq[2])  # eq. (3.16): E = R I
    lin = model.linearize()
    mass = 1.04
    assert mass * lin.A[1, 0] == pytest.approx(6.27e3, rel=1e-2)  # A[1,0] = Kx / M, Kx = 6.27e3 N/m
    assert -mass * lin.A[1, 2] == pytest.approx(25.7, rel=1e-2)  # A[1,2] = -Ki / M, Ki = 25.7 N/A


def test_hata_model_a_gives_gnom():
    # Hata eq. (5.6): Gnom(s) = -28.9 / ((s + 77.8)(s - 77.8)(s + 28.8))
    lin = load_model("ball_hata").linearize()
    assert isinstance(lin, LinearModel)
    poles = np.sort(lin.poles().real)
    np.testing.assert_allclose(poles, [-77.8, -28.8, 77.8], rtol=1e-2)
    c_gap = lin.C[:1]
    # no zeros: C B = C A B = 0, the gain is C A^2 B
    assert (c_gap @ lin.B).item() == 0.0
    assert (c_gap @ lin.A @ lin.B).item() == 0.0
    assert (c_gap @ lin.A @ lin.A @ lin.B).item() == pytest.approx(-28.9, rel=1e-2)
    assert lin.input_names == ("coil_voltage_v",)
    assert lin.output_names == ("gap_m", "coil_current_a")
    np.testing.assert_array_equal(lin.command_min, [-50.0])


def test_hata_model_b_matches_eq_4_16():
    model = load_model("ball_hata", overrides={"coil_model": "B"})
    lin = model.linearize()
    k, x0, gap, res, l0 = 1.71e-4, -1.76e-3, 5.0e-3, 24.8, 0.859
    i0 = lin.x_eq[2]
    l_at_x = 2 * k / (gap + x0) + l0  # eq. (3.9) at the set point, "L(0)" of (4.16)
    la = 2 * k * i0 / (gap + x0) ** 2  # La of (4.16)
    np.testing.assert_allclose(lin.A[2], [0.0, la / l_at_x, -res / l_at_x], rtol=1e-12)
    assert lin.B[2, 0] == pytest.approx(1.0 / l_at_x, rel=1e-12)


def test_hata_eddy_ladder_is_model_a_at_low_frequency():
    lin_a = load_model("ball_hata").linearize()
    lin_e = load_model("ball_hata", overrides={"coil_model": "eddy"}).linearize()
    assert lin_e.state_names[2:] == ("magnetising_current_a", "eddy_current_1_a", "eddy_current_2_a")
    model_e = load_model("ball_hata", overrides={"coil_model": "eddy"})
    # terminal current i = i_f + i_ed1 + i_ed2 (eq. 4.21)
    assert model_e.currents_a([5e-3, 0.0, 0.7, 0.05, 0.02])[0] == pytest.approx(0.77)

    def response(lin, s):
        return lin.C @ np.linalg.solve(s * np.eye(lin.n_states) - lin.A, lin.B)

    np.testing.assert_allclose(response(lin_e, 0.0), response(lin_a, 0.0), rtol=1e-10)  # same DC gains
    # unstable pole kept, the ladder's extra poles far above 77.8 rad/s (choice in hata1998.yaml)
    poles = np.sort(lin_e.poles().real)
    assert poles[-1] == pytest.approx(77.8, rel=1e-2)
    assert poles[0] < -10 * 77.8 and poles[1] < -10 * 77.8
    # coil impedance e/i: R0 + s L0 below 10 Hz, equivalent L = 0.651 H at 300 Hz (Table 5.1.5 L_min 0.652 H)
    for freq_hz, l_expected in ((1.0, 0.859), (300.0, 0.651)):
        w = 2 * np.pi * freq_hz
        z = 1.0 / response(lin_e, 1j * w)[1, 0]
        assert z.imag / w == pytest.approx(l_expected, rel=2e-3)


def test_hata_eddy_magnetising_current_option():
    model = load_model("ball_hata", overrides={"coil_model": "eddy", "eddy_force_current": "magnetising"})
    a = model.linearize().A
    assert a[1, 2] < 0.0 and a[1, 3] == 0.0 and a[1, 4] == 0.0  # only i_f pulls


def _pd_closed_loop_poles(current_lag_s: float) -> np.ndarray:
    lin = load_model("ball_inoue", overrides={"current_lag_s": current_lag_s}).linearize()
    gain = np.array([[KP_A_M, KD_A_S_M, 0.0]])  # Ic = I0 + kP (X - X0) + kD X', eq. (8)
    return np.linalg.eigvals(lin.A + lin.B @ gain)


def test_inoue_pd_linear_stability_limit():
    # Inoue section 4: the linear stability limit of alpha is 0.013 s
    assert np.max(_pd_closed_loop_poles(0.0125).real) < 0.0
    assert np.max(_pd_closed_loop_poles(0.0132).real) > 0.0
    # closed form: (m s^2 - Kx)(alpha s + 1) + Ki (kP + kD s) is Hurwitz iff alpha < kD / kP
    limit = KD_A_S_M / KP_A_M
    assert np.max(_pd_closed_loop_poles(limit * (1 - 1e-4)).real) < 0.0
    assert np.max(_pd_closed_loop_poles(limit * (1 + 1e-4)).real) > 0.0


def test_equilibrium_gap_checks():
    model = load_model("ball_inoue")
    x_eq, _ = model.equilibrium(4.0e-3)
    assert x_eq[2] == pytest.approx((4.0e-3 + 2.148e-3) * np.sqrt(0.615 * 9.8 / 62.817e-6))
    with pytest.raises(ModelArgumentError, match=r"gap_m: .* outside"):
        model.equilibrium(11.0e-3)
    with pytest.raises(ModelArgumentError, match="gap_m: must be finite"):
        model.equilibrium(float("nan"))
    hata = load_model("ball_hata")
    with pytest.raises(ModelArgumentError, match=r"equilibrium voltage .* outside"):
        hata.equilibrium(11.0e-3)  # R I0 = 56 V > 50 V
