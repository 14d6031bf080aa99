"""Hata chapter 8 on the simulated rig, ROS-free parts: the disturbance size, why the controller must
not clip its own output, set-point changes of a file law, and the Table 8.2.x quantities."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from maglev_control.bumpless import initial_state
from maglev_control.controller import unclipped
from maglev_control.robust.synthesis import design_controller_file
from maglev_experiments.protocols.step import StepProtocol
from maglev_experiments.repro.hata1998.flights import (
    FlightOptions,
    analyze_flight,
    disturbance_voltage_v,
    flight_programme,
)
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.models import load_model

RATE_HZ = 5000.0


@pytest.fixture(scope="module")
def k_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("k") / "k_add.npz"
    assert design_controller_file("hata1998-additive", "dk", path, max_iter=1)["success"]
    return path


def test_disturbance_is_2_85_weights_through_the_force_law() -> None:
    p = load_model("ball_hata").params
    gap = p.setpoint_gap_m + p.gap_offset_m
    i0 = gap * np.sqrt(p.mass_kg * p.gravity_m_s2 / p.force_constant_n_m2_a2)  # eq. (3.15)
    ki = 2.0 * p.force_constant_n_m2_a2 * i0 / gap**2  # Table 5.1.1
    expected = 2.85 * p.mass_kg * p.gravity_m_s2 * p.resistance_ohm / ki
    assert disturbance_voltage_v(2.85) == pytest.approx(expected, rel=1e-12)
    # "this value is the amplifier's output limit": R0 I0 + de lies just inside +-50 V
    headroom_v = p.command_max_v - (p.resistance_ohm * i0 + expected)
    assert 0.0 < headroom_v < 3.0


@pytest.mark.parametrize("clipped, falls", [(True, True), (False, False)])
def test_downward_step_is_survivable_only_when_the_sum_is_clipped(k_file: Path, clipped: bool, falls: bool) -> None:
    model = load_model("ball_hata")
    controller = design(model, "mu", RATE_HZ, {"controller_file": str(k_file)})
    if not clipped:
        controller = unclipped(controller)
    step = StepProtocol(amplitude=-disturbance_voltage_v(2.85), unit_hint="V", at_s=0.05, hold_s=0.3, duration_s=0.5)
    run = run_loop(model, controller, rate_hz=RATE_HZ, duration_s=0.5, protocol=step)
    assert run.faulted is falls
    if falls:
        assert run.events[0][1] == "DROP"
    else:
        assert np.max(np.abs(run.gap_m[:, 0] - 5e-3)) < 2.5e-3


def test_setpoint_change_of_a_file_law_keeps_its_state(k_file: Path) -> None:
    model = load_model("ball_hata")
    old = design(model, "mu", RATE_HZ, {"controller_file": str(k_file)})
    new = design(model, "mu", RATE_HZ, {"controller_file": str(k_file)}, setpoint_gap_m=4.1e-3)
    assert not np.array_equal(old.y_ref, new.y_ref)
    state = np.linspace(-1.0, 1.0, old.n_states)
    xc, report = initial_state(new, old.y_ref, old.u_ref, previous=old, previous_state=state)
    assert report.mode == "state_kept"
    np.testing.assert_array_equal(xc, state)
    # flown: 5.00 -> 4.10 mm in one step settles at the new set point without touching the magnet
    run = run_loop(model, old, rate_hz=RATE_HZ, duration_s=0.8, switches=[(0.05, new)])
    assert not run.faulted
    assert abs(np.mean(run.gap_m[-500:, 0]) - 4.1e-3) < 5e-6


def test_flight_quantities_of_a_known_trace() -> None:
    opts = FlightOptions(rate_hz=1000.0, setpoints_m=(5e-3,), hold_s=0.4, step_s=0.2, recover_s=0.1, tail_s=0.2)
    segments = flight_programme(opts, 28.0)
    assert [s.kind for s in segments] == ["hold", "up", "down"]
    assert segments[1].params["amplitude"] == 28.0 and segments[2].params["amplitude"] == -28.0
    samples = [400, 350, 350]
    t = np.arange(sum(samples)) / 1000.0
    y = np.full(t.shape, 5e-3)
    y[200:400] += 1e-5 * np.where(np.arange(200) % 2, 1.0, -1.0)  # steady: mean 5 mm, std 1e-5 m
    up = (t >= 0.45) & (t < 0.65)
    y[up] -= 0.7e-3 * np.exp(-(t[up] - 0.45) / 0.02)  # pulled 0.7 mm towards the magnet, decays
    down = (t >= 0.80) & (t < 1.00)
    y[down] += 0.6e-3 * np.exp(-(t[down] - 0.80) / 0.02)
    result = analyze_flight(t, y, segments, samples, opts, "synthetic", 28.0)
    row = result.rows[0]
    assert row["average_m"] == pytest.approx(5e-3, abs=1e-12)
    assert row["std_m"] == pytest.approx(1e-5, rel=1e-9)
    assert row["mean_abs_error_m"] == pytest.approx(1e-5, rel=1e-9)
    assert row["width_up_m"] == pytest.approx(0.7e-3, rel=1e-9)
    assert row["width_down_m"] == pytest.approx(0.6e-3, rel=1e-9)
    # into +-0.05 mm: 0.7 exp(-t/0.02) = 0.05 at t = 0.02 ln 14 = 52.8 ms
    assert row["settling_up_s"] == pytest.approx(0.02 * np.log(14), abs=1.5e-3)


def test_options_name_the_bad_field() -> None:
    with pytest.raises(ValueError, match="tail_s"):
        FlightOptions(hold_s=0.1, tail_s=0.2)
    with pytest.raises(ValueError, match="weight_factor"):
        FlightOptions(weight_factor=-1.0)
