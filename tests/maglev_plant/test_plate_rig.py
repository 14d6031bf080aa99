"""The rig plate (``hasegawa2006_rig``): the modes and the eddy-current drag the 5-mode design leaves
out, checked against closed forms; the paper's set stays the 5-mode model without eddy drag."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant.models import load_model
from maglev_plant.models.plate_hasegawa import EQUILIBRIUM_RESIDUAL_TOL


@pytest.fixture(scope="module")
def rig():
    return load_model("plate_hasegawa", "hasegawa2006_rig")


def test_the_paper_set_is_unchanged_five_modes_and_no_eddy_drag() -> None:
    paper = load_model("plate_hasegawa")
    assert paper.n_modes == 5 and paper.params.eddy_damping_n_s_m == 0.0
    assert np.array_equal(paper.params.modal_damping(), paper.params.modes().damping)


def test_the_rig_has_every_mode_up_to_30_hz_with_the_papers_five_first(rig) -> None:
    pairs = rig.params.index_pairs
    assert pairs[:5] == ((0, 0), (1, 0), (0, 1), (1, 1), (0, 2)) and len(pairs) == 21
    freq_hz = np.sqrt(np.clip(np.diag(rig.params.modes().stiffness), 0.0, None)) / (2 * np.pi)
    assert freq_hz.max() <= 30.0
    # every product (i, j), i, j <= 4, below 30 Hz is in: the left-out ones are all above
    left_out = [(i, j) for i in range(5) for j in range(5) if (i, j) not in pairs]
    others = load_model("plate_hasegawa", "hasegawa2006_rig", {
        "mode_x_index": (*(i for i, _ in left_out), 0), "mode_y_index": (*(j for _, j in left_out), 0)})
    assert np.sqrt(np.diag(others.params.modes().stiffness)[:-1]).min() / (2 * np.pi) > 30.0


def test_eddy_drag_is_c_phi_transpose_phi_on_the_modal_rates(rig) -> None:
    p = rig.params
    phi_m = rig.magnet_shapes  # (10, n)
    expected = p.modes().damping + p.eddy_damping_n_s_m * phi_m.T @ phi_m
    assert np.allclose(p.modal_damping(), expected, rtol=0, atol=1e-15)
    # heave: every magnet sees 1/sqrt(m), so the drag on the heave rate is 10 c / m
    assert p.modal_damping()[0, 0] == pytest.approx(10 * p.eddy_damping_n_s_m / p.mass_kg, rel=1e-9)
    # and it is what the linearisation carries (one source for the equations: the flat parameters)
    lin = rig.linearize()
    n = rig.n_modes
    assert np.allclose(-lin.A[n:2 * n, n:2 * n], p.modal_damping(), rtol=1e-9, atol=1e-12)


def test_the_rig_equilibrium_balances_the_bent_plate_with_every_sensor_at_5_mm(rig) -> None:
    eq = rig.solve_equilibrium()
    assert eq.success and eq.residual <= EQUILIBRIUM_RESIDUAL_TOL
    assert np.allclose(rig.gaps_m(eq.x), 5e-3, atol=1e-12)
    gaps = rig.magnet_gaps_m(eq.x)
    # the 0.3 mm plate bends under its pairs (0.39 mm across a pair at the 40 mm pitch): not flat any more
    assert gaps.max() - gaps.min() > 0.3e-3
    # the magnets carry the weight: sum of F = (Leff / 2)(i / g)^2 over the ten magnets = m g
    p = rig.params
    currents = eq.x[2 * rig.n_modes:]
    pair_of = np.repeat(np.arange(5), 2)
    forces = 0.5 * p.effective_inductance_h_m * (currents[pair_of] / gaps) ** 2
    assert forces.sum() == pytest.approx(p.mass_kg * p.gravity_m_s2, rel=1e-9)


def test_the_thin_rig_plate_balances_too() -> None:
    thin = load_model("plate_hasegawa", "hasegawa2006_rig", {"thickness_m": 0.18e-3})
    x, volts = thin.equilibrium()
    assert np.allclose(thin.gaps_m(x), 5e-3, atol=1e-12) and np.all(volts > 0)


# -- the amplifier and sensor-filter lags ----------------------------------------------------------
def _lagged(**overrides):
    """The rig's lags on a 7-mode plate (fast to build and differentiate)."""
    modes = {"mode_x_index": (0, 1, 0, 1, 0, 2, 2), "mode_y_index": (0, 0, 1, 1, 2, 0, 1)}
    return load_model("plate_hasegawa", "hasegawa2006_rig", modes | overrides)


def test_the_rig_has_amplifier_and_filter_states_the_paper_set_has_not(rig) -> None:
    assert rig.params.amplifier_bandwidth_hz == 1000.0 and rig.params.sensor_filter_hz == 1000.0
    n = rig.n_modes
    assert rig.n_states == 2 * n + 15
    assert rig.state_names[2 * n + 5] == "amplifier_voltage_0_v" and rig.state_names[-1] == "sensor_reading_4_m"
    assert rig.state_kinds[2 * n + 5:2 * n + 10] == ("voltage",) * 5
    paper = load_model("plate_hasegawa")
    assert paper.n_states == 15 and paper.params.amplifier_bandwidth_hz == paper.params.sensor_filter_hz == 0.0


def test_lagged_plate_jacobian_matches_finite_differences() -> None:
    model = _lagged()
    x_eq, u_eq = model.equilibrium()
    rng = np.random.default_rng(3)
    n = model.n_modes
    x = x_eq.copy()
    x[:n] += rng.uniform(-2e-5, 2e-5, n)
    x[n:2 * n] = rng.uniform(-1e-3, 1e-3, n)
    x[2 * n:] += rng.uniform(-0.05, 0.05, x.size - 2 * n) * np.r_[np.ones(5), 20 * np.ones(5), 1e-3 * np.ones(5)]
    u = u_eq + rng.uniform(-1.0, 1.0, 5)
    a, b, _ = model.jacobian(0.0, x, u, 0.3)

    def fd(fun, v):
        cols = []
        for j in range(v.size):
            h = 1e-6 * max(abs(v[j]), 1e-3)
            vp, vm = v.copy(), v.copy()
            vp[j] += h
            vm[j] -= h
            cols.append((fun(vp) - fun(vm)) / (2 * h))
        return np.column_stack(cols)

    for analytic, numeric in ((a, fd(lambda z: model.rhs(0.0, z, u, 0.3), x)),
                              (b, fd(lambda z: model.rhs(0.0, x, z, 0.3), u))):
        scale = np.max(np.abs(numeric), axis=1, keepdims=True) + 1e-12
        np.testing.assert_allclose(analytic / scale, numeric / scale, atol=1e-6)


def test_amplifier_voltage_follows_a_first_order_lag_and_drives_the_coil() -> None:
    model = _lagged(sensor_filter_hz=0.0, adc_bits=0, dac_bits=0)
    x_eq, u_eq = model.equilibrium()
    amp = model.amplifier_start
    np.testing.assert_allclose(x_eq[amp:amp + 5], u_eq, rtol=1e-12)  # at rest: the amplifier gives what it is asked
    np.testing.assert_allclose(model.rhs(0.0, x_eq, u_eq, 0.0)[2 * model.n_modes:], 0.0, atol=1e-9)
    dt_s, w = 1e-3, 2 * np.pi * 1000.0
    x1 = model.step(x_eq, u_eq + 2.0, 0.0, dt_s).x
    # closed form of dv/dt = w (c - v) over one held sample; RK4 at w h = 0.63 is within 1e-4 of it
    np.testing.assert_allclose(x1[amp:amp + 5] - u_eq, 2.0 * (1 - np.exp(-w * dt_s)), rtol=2e-4)
    # the coil sees the lagged voltage: its current rises less than with an ideal amplifier
    ideal = load_model("plate_hasegawa", "hasegawa2006_rig", {
        "mode_x_index": model.params.mode_x_index, "mode_y_index": model.params.mode_y_index,
        "amplifier_bandwidth_hz": 0.0, "sensor_filter_hz": 0.0, "adc_bits": 0, "dac_bits": 0})
    xi_eq, _ = ideal.equilibrium()
    xi1 = ideal.step(xi_eq, u_eq + 2.0, 0.0, dt_s).x
    rise_lagged = x1[2 * model.n_modes:2 * model.n_modes + 5] - x_eq[2 * model.n_modes:2 * model.n_modes + 5]
    rise_ideal = xi1[2 * ideal.n_modes:] - xi_eq[2 * ideal.n_modes:]
    assert np.all(rise_lagged > 0) and np.all(rise_lagged < 0.9 * rise_ideal)


def test_the_sensors_report_the_filtered_reading_which_lags_the_gap() -> None:
    model = _lagged(amplifier_bandwidth_hz=0.0, adc_bits=0)
    x_eq, _ = model.equilibrium()
    f = model.filter_start
    np.testing.assert_allclose(x_eq[f:f + 5], model.gaps_m(x_eq), rtol=1e-12)
    x = model.displaced_state(x_eq, 1e-4)  # the filter at rest moves with the gaps
    np.testing.assert_allclose(model.sense(x)[0], model.gaps_m(x), rtol=1e-12)
    x[f:f + 5] -= 2e-5  # a reading behind the gap: the sensors report the reading, not the gap
    np.testing.assert_allclose(model.sense(x)[0], model.gaps_m(x) - 2e-5, rtol=1e-12)
    lin = model.linearize()
    assert np.array_equal(lin.C[:5, f:f + 5], np.eye(5)) and not lin.C[:5, :f].any()
    rest = model.rest_state()
    np.testing.assert_allclose(rest[f:f + 5], model.params.drop_gap_m, rtol=1e-12)


@pytest.mark.parametrize(("field", "value", "match"), [
    ("amplifier_bandwidth_hz", -1.0, ">= 0"),
    ("sensor_filter_hz", 5000.0, "too fast for max_substep_s"),
    ("amplifier_bandwidth_hz", 4000.0, "at most 3183 Hz"),
])
def test_a_bad_lag_names_its_field(field, value, match) -> None:
    from maglev_plant.errors import ParameterError

    with pytest.raises(ParameterError, match=match) as err:
        load_model("plate_hasegawa", "hasegawa2006_rig", {field: value})
    assert err.value.field == field


def test_the_design_model_refuses_a_plant_with_lags() -> None:
    from maglev_plant.errors import ModelArgumentError

    five = {"mode_x_index": (0, 1, 0, 1, 0), "mode_y_index": (0, 0, 1, 1, 2)}
    with pytest.raises(ModelArgumentError, match="ideal amplifier and ideal sensors"):
        load_model("plate_hasegawa", "hasegawa2006_rig", five).modal_design_model()
    assert load_model("plate_hasegawa", "hasegawa2006_rig", five | {
        "amplifier_bandwidth_hz": 0.0, "sensor_filter_hz": 0.0}).modal_design_model().A.shape == (15, 15)
