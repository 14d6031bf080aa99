"""plate_hasegawa: parameters, equilibrium (Table 1), linearisation (eqs. 3-4, 7-8)."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant import LinearModel, ModelArgumentError, ParameterError, load_model
from maglev_plant.models import PlateHasegawa
from maglev_plant.models import kernels as kn
from maglev_plant.models.plate_modes import beam_function

G = 9.81


@pytest.fixture(scope="module")
def plate() -> PlateHasegawa:
    return load_model("plate_hasegawa")


def test_table1_quantities(plate):
    p = plate.params
    assert p.mass_kg == pytest.approx(1.08)  # Table 1: m = 1.08 kg
    leff = p.effective_inductance_h_m
    assert leff == pytest.approx((0.225 - 0.189) * 5e-3)
    # pair force Leff (I / Z0)^2 (two magnets of (Leff/2)(I/Z)^2): Table 1 F1 = 1.85 N at 0.51 A,
    # F5 = 3.21 N at 0.67 A
    assert leff * (0.51 / 5e-3) ** 2 == pytest.approx(1.85, rel=0.02)
    assert leff * (0.67 / 5e-3) ** 2 == pytest.approx(3.21, rel=0.02)


def test_equilibrium_currents_match_table1_and_plate_is_flat(plate):
    x_eq, u_eq = plate.equilibrium()
    currents = plate.currents_a(x_eq)
    np.testing.assert_allclose(currents[:4], 0.51, rtol=0.02)  # Table 1: I1..I4 = 0.51 A
    assert currents[4] == pytest.approx(0.67, rel=0.02)  # Table 1: I5 = 0.67 A
    np.testing.assert_allclose(u_eq, 20.6 * currents, rtol=1e-12)
    np.testing.assert_allclose(plate.gaps_m(x_eq), 5e-3, rtol=1e-10)
    np.testing.assert_allclose(plate.magnet_gaps_m(x_eq), 5e-3, rtol=1e-9)  # the layout zeroes elastic loads
    pair_force = plate.params.effective_inductance_h_m * (currents / 5e-3) ** 2
    assert pair_force.sum() == pytest.approx(1.08 * G, rel=1e-9)
    assert pair_force[4] / pair_force[0] == pytest.approx(3.21 / 1.85, rel=1e-9)
    assert np.abs(plate.rhs(0.0, x_eq, u_eq, 0.0)).max() < 1e-12


def test_layout_zeroes_the_static_load_on_both_bending_modes(plate):
    p = plate.params
    forces = np.repeat([1.85, 1.85, 1.85, 1.85, 3.21], 2) / 2  # per magnet, Table 1
    y_load = forces @ beam_function(2, np.asarray(p.magnet_y_m) / p.length_y_m)
    x_load = forces @ beam_function(2, np.asarray(p.magnet_x_m) / p.length_x_m)
    assert abs(y_load) < 1e-12 and abs(x_load) < 1e-12


def test_thin_plate_equilibrium(plate):
    thin = plate.with_thickness(0.18e-3)
    x_eq, _ = thin.equilibrium()
    # lighter plate, same force ratios: I ~ sqrt(m) ~ sqrt(h)
    np.testing.assert_allclose(thin.currents_a(x_eq), plate.currents_a(plate.equilibrium()[0]) * np.sqrt(0.6),
                               rtol=1e-9)
    np.testing.assert_allclose(thin.magnet_gaps_m(x_eq), 5e-3, rtol=1e-9)


def test_equilibrium_at_other_gap_and_refusals(plate):
    x_eq, _ = plate.equilibrium(6e-3)
    np.testing.assert_allclose(plate.gaps_m(x_eq), 6e-3, rtol=1e-10)
    np.testing.assert_allclose(plate.currents_a(x_eq)[4], 0.6672 * 1.2, rtol=1e-3)  # I ~ Z at fixed force
    with pytest.raises(ModelArgumentError, match=r"gap_m: .* outside"):
        plate.equilibrium(20e-3)
    with pytest.raises(ModelArgumentError, match=r"voltages .* outside the limits"):
        load_model("plate_hasegawa", overrides={"command_max_v": 12.0}).equilibrium()


def test_jacobian_equals_central_differences_of_rhs(plate):
    x_eq, u_eq = plate.equilibrium()
    rng = np.random.default_rng(7)
    x = x_eq.copy()
    x[:5] += rng.uniform(-1, 1, 5) * 4e-4
    x[5:10] += rng.uniform(-1, 1, 5) * 0.05
    x[10:] += rng.uniform(-0.1, 0.1, 5)
    u = u_eq + rng.uniform(-3, 3, 5)
    a, b, e = plate.jacobian(0.0, x, u, 0.2)
    scale = np.concatenate([np.full(10, 1e-7), np.full(5, 1e-6)])
    fd_a = np.empty_like(a)
    for j in range(x.size):
        dx = np.zeros(x.size)
        dx[j] = scale[j]
        fd_a[:, j] = (plate.rhs(0.0, x + dx, u, 0.2) - plate.rhs(0.0, x - dx, u, 0.2)) / (2 * scale[j])
    fd_b = np.column_stack([(plate.rhs(0.0, x, u + d, 0.2) - plate.rhs(0.0, x, u - d, 0.2)) / 2e-3
                            for d in np.eye(5) * 1e-3])
    fd_e = (plate.rhs(0.0, x, u, 0.2 + 1e-3) - plate.rhs(0.0, x, u, 0.2 - 1e-3)) / 2e-3
    np.testing.assert_allclose(a, fd_a, rtol=1e-6, atol=1e-6 * np.abs(a).max())
    np.testing.assert_allclose(b, fd_b, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(e[:, 0], fd_e, rtol=1e-8, atol=1e-12)


def test_linear_gains_are_the_derivative_not_the_printed_eq3(plate):
    # eq. (3) prints F/Z and F/I; d/dZ and d/dI of F = (Leff/2)(I/Z)^2 are 2F/Z and 2F/I
    lin = plate.linearize()
    x_eq = lin.x_eq
    currents = plate.currents_a(x_eq)
    heave = 1.0 / np.sqrt(plate.params.mass_kg)  # phi_00
    # heave row: sum of 2F/Z over the magnets times phi_00^2 = 2 m g / (Z0 m) = 2 g / Z0
    assert lin.A[5, 0] == pytest.approx(2 * G / 5e-3, rel=1e-9)
    pair_force = plate.params.effective_inductance_h_m * (currents / 5e-3) ** 2
    np.testing.assert_allclose(-lin.A[5, 10:], heave * 2 * pair_force / currents, rtol=1e-9)
    # eq. (4): di/dt = -(Leff I / (Lz Z^2)) dz/dt - R/(2 Lz) i + v/(2 Lz) for a uniform heave z = -dgap
    lz = 0.225
    np.testing.assert_allclose(np.diag(lin.A[10:, 10:]), -20.6 / (2 * lz), rtol=1e-12)
    np.testing.assert_allclose(np.diag(lin.B[10:]), 1 / (2 * lz), rtol=1e-12)
    leff = plate.params.effective_inductance_h_m
    np.testing.assert_allclose(lin.A[10:, 5] / heave, leff * currents / (lz * 5e-3**2), rtol=1e-9)


def test_linearize_outputs_and_open_loop_poles(plate):
    lin = plate.linearize()
    assert isinstance(lin, LinearModel)
    assert lin.A.shape == (15, 15) and lin.B.shape == (15, 5) and lin.C.shape == (10, 15)
    assert lin.output_names[:5] == tuple(f"gap_{c}_m" for c in range(5))
    assert lin.output_names[5:] == tuple(f"coil_current_{c}_a" for c in range(5))
    np.testing.assert_allclose(lin.y_eq[:5], 5e-3, rtol=1e-10)
    np.testing.assert_allclose(lin.y_eq[5:], plate.currents_a(lin.x_eq))
    poles = lin.poles()
    assert np.sum(poles.real > 0) == 5  # every modal coordinate sees a negative magnetic stiffness
    # uniform heave with currents ~ I_p is invariant (the layout loads no other mode): the ball-like cubic
    # (s^2 - 2g/Z0)(s + R/(2Lz)) + 2 g Leff / (Lz Z0^2) s = 0 from eqs. (3)-(5) with the derivative gains
    a, r = 2 * G / 5e-3, 20.6 / (2 * 0.225)
    c = 2 * G * plate.params.effective_inductance_h_m / (0.225 * 5e-3**2)
    for root in np.roots([1.0, r, c - a, -a * r]):
        assert np.min(np.abs(poles - root)) < 1e-6 * abs(root)


def test_modal_design_model(plate):
    design = plate.modal_design_model()
    lin = plate.linearize()
    np.testing.assert_array_equal(design.A, lin.A)
    np.testing.assert_array_equal(design.C, np.eye(5, 15))
    np.testing.assert_allclose(design.y_eq, np.linalg.solve(plate.sensor_shapes, lin.y_eq[:5]), atol=1e-15)
    thin = plate.with_thickness(0.18e-3).modal_design_model()
    assert thin.A.shape == (15, 15) and not np.allclose(thin.A, design.A)
    fewer = load_model("plate_hasegawa", overrides={"mode_x_index": [0, 1, 0], "mode_y_index": [0, 0, 1]})
    assert fewer.n_states == 11
    with pytest.raises(ModelArgumentError, match="needs 5 modes"):
        fewer.modal_design_model()


def test_kernels_are_the_plate_kernels(plate):
    kern = plate.kernels()
    x_eq, u_eq = plate.equilibrium()
    gaps, ok = kern.sense(x_eq, kern.params)
    assert gaps.shape == (5,) and ok.all()
    np.testing.assert_allclose(gaps, 5e-3, atol=0.02 / 2**16)  # 16-bit ADC over 20 mm
    applied, sat = kern.actuate(u_eq, np.zeros(5), kern.params)
    np.testing.assert_allclose(applied, u_eq, atol=60 / 2**12)
    assert not sat.any()
    x = x_eq.copy()
    x[0] += 20e-3  # heave far below: out of the sensor range
    assert not kern.sense(x, kern.params)[1].any()
    np.testing.assert_allclose(kern.sense(x, kern.params)[0], 10e-3, atol=1e-6)


@pytest.mark.parametrize(
    ("overrides", "field", "message"),
    [
        ({"thickness_m": 0.6e-3}, "thickness_m", "must lie in"),
        ({"mode_x_index": [1, 2, 0, 1, 0]}, "mode_x_index", "the heave mode"),
        ({"mode_y_index": [0, 0, 1, 1]}, "mode_y_index", "must have as many"),
        ({"mode_x_index": [0, 0, 0, 1, 0], "mode_y_index": [0, 0, 1, 1, 2]}, "mode_y_index", "repeated"),
        ({"resistance_ohm": [20.6] * 4}, "resistance_ohm", "must have 5 entries"),
        ({"resistance_ohm": [20.6, 20.6, -1.0, 20.6, 20.6]}, "resistance_ohm[2]", "must be > 0"),
        ({"magnet_x_m": [0.5] + [0.0] * 9}, "magnet_x_m", "positions must lie on the plate"),
        ({"leakage_inductance_h": 0.3}, "leakage_inductance_h", "must be < coil_inductance_h"),
        ({"mode_x_index": "00"}, "mode_x_index", "must be a non-empty list"),
    ],
)
def test_bad_parameters_name_the_field(overrides, field, message):
    with pytest.raises(ParameterError, match=f"{message}") as info:
        load_model("plate_hasegawa", overrides=overrides)
    assert info.value.field == field


def test_flat_vector_layout(plate):
    flat = plate.kernels().params
    assert flat[kn.P_MASS] == pytest.approx(1.08)
    assert flat[kn.P_FORCE_K] == pytest.approx(0.5 * plate.params.effective_inductance_h_m)
    assert flat[kn.P_GAP_OFFSET] == 0.0
