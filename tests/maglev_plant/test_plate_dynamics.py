"""plate_hasegawa in time: RK4 sample vs DOP853, per-magnet stops and events, simulator and compiled use."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

from maglev_plant import PlantEvent, load_model
from maglev_plant.models import plate_kernels as pk
from maglev_plant.simulator import PlantSimulator

GAP_ERROR_BOUND_M = 1e-10  # per-sample bound promised in hasegawa2006.yaml


@pytest.fixture(scope="module")
def plate():
    return load_model("plate_hasegawa")


def _reference(kern, x0, u, force_n, dt_s):
    sol = solve_ivp(lambda t, x: kern.rhs(t, x, u, force_n, kern.params), (0.0, dt_s), x0,
                    method="DOP853", rtol=1e-13, atol=1e-13)
    assert sol.success
    return sol.y[:, -1]


@pytest.mark.parametrize("thickness_m", [0.3e-3, 0.18e-3])
def test_one_sample_matches_dop853(plate, thickness_m):
    model = plate.with_thickness(thickness_m)
    kern = model.kernels()
    x_eq, u_eq = model.equilibrium()
    lin = model.linearize()
    root_m = np.sqrt(model.params.mass_kg)
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(6):  # magnet gaps within about +-1 mm, gap rates about 0.1 m/s, currents +-0.1 A
        x0 = x_eq.copy()
        x0[:5] += rng.uniform(-0.5, 0.5, 5) * 1e-3 * root_m
        x0[5:10] += rng.uniform(-0.1, 0.1, 5) * root_m
        x0[10:] += rng.uniform(-0.1, 0.1, 5)
        for u in (u_eq, lin.command_min, lin.command_max):
            result = model.step(x0, u, 0.5, 1e-3)
            assert result.event is PlantEvent.NONE
            ref = _reference(kern, x0, u, 0.5, 1e-3)
            worst = max(worst, np.abs(model.magnet_gaps_m(result.x) - model.magnet_gaps_m(ref)).max())
    assert worst < GAP_ERROR_BOUND_M


def test_one_sample_near_the_magnet_matches_dop853(plate):
    kern = plate.kernels()
    x_eq, u_eq = plate.equilibrium()
    x0 = x_eq.copy()
    x0[0] = 1.5e-3 * np.sqrt(plate.params.mass_kg)  # heave at 1.5 mm, rolled: smallest magnet gap 0.91 mm
    x0[2] = 0.5e-3 * np.sqrt(plate.params.mass_kg)
    result = plate.step(x0, u_eq, 0.0, 1e-3)
    ref = _reference(kern, x0, u_eq, 0.0, 1e-3)
    assert np.abs(plate.magnet_gaps_m(result.x) - plate.magnet_gaps_m(ref)).max() < GAP_ERROR_BOUND_M


def test_equilibrium_is_a_fixed_point_and_centre_force_opens_the_gap(plate):
    x_eq, u_eq = plate.equilibrium()
    x = x_eq.copy()
    for _ in range(50):
        x = plate.step(x, u_eq, 0.0, 1e-3).x
    np.testing.assert_allclose(plate.gaps_m(x), 5e-3, atol=1e-12)
    pushed = plate.step(x_eq, u_eq, 2.0, 1e-3).x  # 2 N down at the centre
    assert np.all(plate.rhs(0.0, x_eq, u_eq, 2.0)[5:10] @ plate.sensor_shapes.T > 0)
    assert plate.gaps_m(pushed)[4] > plate.gaps_m(pushed)[0] > 5e-3  # the centre moves most


def test_contact_holds_every_magnet_at_the_stop_then_release_and_drop(plate):
    x_eq, _ = plate.equilibrium()
    contact, drop = plate.params.contact_gap_m, plate.params.drop_gap_m
    x = x_eq.copy()
    x[5 + 2] = -0.05 * np.sqrt(plate.params.mass_kg)  # rolling: one side rises first
    full = np.full(5, plate.params.command_max_v)
    events = []
    for k in range(300):
        result = plate.step(x, full, 0.0, 1e-3)
        gaps = plate.magnet_gaps_m(result.x)
        assert gaps.min() >= contact - 1e-12
        if result.event is not PlantEvent.NONE:
            events.append((k, result.event, result.detail))
        x = result.x
    assert events[0][1] is PlantEvent.CONTACT and "reached the contact gap 0.500 mm" in events[0][2]
    gaps = plate.magnet_gaps_m(x)  # pulled against the magnets; the weakly damped elastic modes still ring
    assert gaps.min() == pytest.approx(contact, abs=1e-12) and gaps.max() < contact + 5e-6
    rates = plate.magnet_shapes @ x[5:10]
    assert np.all(rates >= -1e-12)
    off = np.zeros(5)
    for _ in range(2000):
        result = plate.step(x, off, 0.0, 1e-3)
        if result.event is not PlantEvent.NONE:
            events.append((0, result.event, result.detail))
        x = result.x
        assert plate.magnet_gaps_m(x).max() <= drop + 1e-12
    kinds = [e[1] for e in events]
    assert kinds[1:] == [PlantEvent.RECOVERED, PlantEvent.DROP]
    assert "plate left the magnet" in events[1][2] and "reached the drop gap 12.000 mm" in events[2][2]


def test_projection_removes_only_the_inward_motion():
    model = load_model("plate_hasegawa")
    flat = model.kernels().params
    x_eq, _ = model.equilibrium()
    x = x_eq.copy()
    x[2] = 0.6e-3 * np.sqrt(model.params.mass_kg)  # roll: y = -b side at 5 - 0.6 * ... mm
    x[0] = (0.5e-3 + 0.6e-3 * 2 * np.sqrt(3) * 0.2034 / 0.6 - 0.2e-3) * np.sqrt(model.params.mass_kg)
    x[5:10] = -0.01
    before = model.magnet_gaps_m(x)
    pk.project(x, flat)
    after = model.magnet_gaps_m(x)
    assert after.min() == pytest.approx(0.5e-3, abs=1e-12)
    assert np.all(after[before > 0.5e-3 + 1e-4] > 0.5e-3)
    assert pk.plate_status(x, flat) == 1  # CONTACT
    active = after < 0.5e-3 + 1e-12
    assert np.all(model.magnet_shapes[active] @ x[5:10] >= -1e-15)


def test_simulator_and_compiled_loop_use_the_plate_kernels(plate):
    sim = PlantSimulator(plate, 1000.0)
    s = sim.sample()
    assert s.gap_measured_m.shape == (5,) and s.current_a.shape == (5,)
    out = sim.advance(sim.command_eq)
    assert out.event is PlantEvent.NONE
    kern = plate.kernels()
    step, sense = kern.step, kern.sense

    @njit
    def run(x0, u, params, n):
        x = x0.copy()
        worst = 0.0
        for _ in range(n):
            x, _ = step(x, u, 0.0, 1e-3, params)
            gaps, _ = sense(x, params)
            worst = max(worst, np.max(np.abs(gaps - 5e-3)))
        return worst

    x_eq, u_eq = plate.equilibrium()
    assert run(x_eq, u_eq, kern.params, 20) <= 0.02 / 2**16  # within one ADC count
