"""ControllerRuntime: bumpless switching, estimate carry-over, saturation, misuse."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from control_sim import LinearSim

from maglev_control import ControllerRuntime, MeasurementError, get_law

DT = 1e-3


def _force_n(k: int) -> float:
    return 0.3 * np.sin(2 * np.pi * 12.0 * k * DT)  # keeps the loop moving through the switches


def test_pd_lqr_pd_switches_are_bumpless(ball_plant) -> None:
    pd = get_law("pd").design(ball_plant, DT)
    lqr = get_law("lqr").design(ball_plant, DT)
    sim = LinearSim(ball_plant, DT, dx0=[0.2e-3, 0.0, 0.0])
    runtime = ControllerRuntime(pd)
    last = ball_plant.u_eq.copy()
    commands = []
    for k in range(900):
        y = sim.measure()
        if k in (300, 600):
            report = runtime.switch_to(lqr if k == 300 else pd, y, last)
            assert report.mode == "command_matched"
            assert np.abs(report.command_jump).max() < 1e-9
        command, _ = runtime.step(y)
        if k in (300, 600):
            assert np.abs(command - last).max() < 1e-9  # A or V
            assert np.abs(command - commands[-2]).max() > 1e-6  # the loop was moving
        commands.append(command)
        sim.apply(command, _force_n(k))
        last = command
    assert runtime.controller is pd
    assert np.all(np.isfinite(sim.dx)) and abs(sim.dx[0]) < 1e-3


def test_estimate_is_carried_over_between_plant_estimate_laws(inoue_plant) -> None:
    law = get_law("lqr")
    lqr_a = law.design(inoue_plant, DT)
    lqr_b = law.design(inoue_plant, DT, law.make_settings(inoue_plant, {"q_gap": 3e7}))
    sim = LinearSim(inoue_plant, DT, dx0=[0.2e-3, 0.0, 0.0])
    runtime = ControllerRuntime(lqr_a)
    command = inoue_plant.u_eq
    for k in range(50):
        command, _ = runtime.step(sim.measure())
        sim.apply(command, _force_n(k))
    before = runtime.state
    report = runtime.switch_to(lqr_b, sim.measure(), command)
    assert report.mode == "estimate_carried"
    np.testing.assert_array_equal(runtime.state, before)
    # a law designed at another operating point gets the estimate shifted by x_ref_old - x_ref_new
    shifted = dataclasses.replace(lqr_b, x_ref=lqr_b.x_ref + np.array([1e-4, 0.0, 0.01]))
    runtime.switch_to(shifted, sim.measure(), command)
    np.testing.assert_allclose(runtime.state, before - np.array([1e-4, 0.0, 0.01]), rtol=0, atol=1e-15)


def test_reset(inoue_plant) -> None:
    runtime = ControllerRuntime(get_law("pd").design(inoue_plant, DT))
    runtime.step(inoue_plant.y_eq + np.array([1e-4, 0.0]))
    assert np.any(runtime.state != 0)
    assert runtime.reset().mode == "zero" and np.all(runtime.state == 0)
    y = inoue_plant.y_eq + np.array([1e-4, 0.0])
    report = runtime.reset(y, np.array([2.5]))
    assert report.mode == "command_matched"
    assert runtime.step(y)[0][0] == pytest.approx(2.5, abs=1e-9)
    with pytest.raises(MeasurementError, match="both"):
        runtime.reset(y)


def test_saturation_keeps_the_estimate_consistent(make_inoue) -> None:
    # command limited to [0, 3] A (2.29 A at equilibrium); a 2 N push opening the gap for 80 ms
    # needs more than the 0.71 A of headroom, so the command saturates. Feeding the applied
    # (clipped) command to the estimator keeps its current estimate right; an estimator fed
    # the unclipped command (controller limits removed, amplifier still clipping) is off by ~0.5 A.
    plant = make_inoue(command_max_a=3.0)
    ctrl = get_law("lqr").design(plant, DT)
    naive = dataclasses.replace(ctrl, command_min=np.array([-np.inf]), command_max=np.array([np.inf]))

    def run(controller):
        sim, runtime = LinearSim(plant, DT), ControllerRuntime(controller)
        n_sat, worst_current_error, commands = 0, 0.0, []
        for k in range(500):
            command, saturated = runtime.step(sim.measure())
            sim.apply(command, 2.0 if 20 <= k < 100 else 0.0)
            n_sat += int(saturated[0])
            commands.append(command[0])
            worst_current_error = max(worst_current_error, abs(runtime.state[2] - sim.dx[2]))
        return n_sat, worst_current_error, np.array(commands), sim.dx

    n_sat, err, commands, dx = run(ctrl)
    assert n_sat > 20
    assert commands.min() >= 0.0 and commands.max() == 3.0
    assert err < 1e-4  # A
    assert np.abs(dx).max() < 1e-9  # recovered, no blow-up
    _, err_naive, commands_naive, _ = run(naive)
    assert commands_naive.max() > 3.5 and err_naive > 0.1


def test_step_and_switch_refuse_bad_input(inoue_plant, hata_plant) -> None:
    runtime = ControllerRuntime(get_law("pd").design(inoue_plant, DT))
    state = runtime.state
    with pytest.raises(MeasurementError, match="y_measured has length 3, expected 2"):
        runtime.step([0.0, 0.0, 0.0])
    with pytest.raises(MeasurementError, match="non-finite"):
        runtime.step([np.nan, 2.29])
    lqr = get_law("lqr").design(inoue_plant, DT)
    with pytest.raises(MeasurementError, match="last_command"):
        runtime.switch_to(lqr, inoue_plant.y_eq, [np.inf])
    np.testing.assert_array_equal(runtime.state, state)
    assert runtime.controller.name == "pd"  # nothing changed
