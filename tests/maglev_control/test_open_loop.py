"""The ``open_loop`` law: a fixed command, no feedback (what identification experiments run)."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_control import (
    ControllerRejected,
    ControllerRuntime,
    OpenLoopSettings,
    SettingsError,
    design_controller,
    get_law,
    validate_controller,
)

DT = 1e-3


def test_open_loop_outputs_its_command_whatever_it_measures(ball_plant) -> None:
    controller, report = design_controller(ball_plant, "open_loop", DT, {"command": 1.25})
    assert controller.n_states == 0 and np.all(controller.Dd == 0.0) and np.all(controller.Dc == 0.0)
    assert report is not None and not report.stable_discrete  # accepted though the loop is open and unstable
    runtime = ControllerRuntime(controller)
    rng = np.random.default_rng(5)
    for _ in range(50):
        y = ball_plant.y_eq + rng.normal(0.0, [1e-3, 0.1])
        command, saturated = runtime.step(y)
        assert command.tolist() == [1.25] and not saturated.any()


def test_the_default_is_the_coil_off_in_the_commands_unit(ball_plant) -> None:
    controller, _ = design_controller(ball_plant, "open_loop", DT)
    assert ControllerRuntime(controller).step(ball_plant.y_eq)[0].tolist() == [0.0]
    (spec,) = get_law("open_loop").describe_settings(ball_plant)
    assert spec.name == "command" and spec.default == 0.0
    assert spec.unit == ("A" if ball_plant.command_mode == "current" else "V")


def test_a_command_outside_the_amplifier_is_refused_naming_the_setting(hata_plant) -> None:
    with pytest.raises(ControllerRejected, match="command") as info:
        design_controller(hata_plant, "open_loop", DT, {"command": 60.0})  # Hata's amplifier: +-50 V
    assert info.value.field == "command" and "outside the amplifier's limits [-50.0, 50.0] V" in info.value.reason
    with pytest.raises(SettingsError, match="command: must be finite"):
        OpenLoopSettings(command=float("nan"))


def test_the_stability_check_is_waived_for_it_only(hata_plant) -> None:
    """Another law with the same open loop (a zero gain) is still refused by the acceptance check."""
    controller, _ = design_controller(hata_plant, "open_loop", DT, {"command": 5.0})
    with pytest.raises(ControllerRejected, match="UNSTABLE"):
        validate_controller(hata_plant, controller, DT)
    assert validate_controller(hata_plant, controller, DT, require_stable=False).stable_discrete is False


def test_switching_to_open_loop_jumps_to_its_command_and_back_is_bumpless(ball_plant) -> None:
    pd, _ = design_controller(ball_plant, "pd", DT)
    open_loop, _ = design_controller(ball_plant, "open_loop", DT, {"command": 0.5})
    runtime = ControllerRuntime(pd)
    y = ball_plant.y_eq + np.array([0.1e-3, 0.0])
    last, _ = runtime.step(y)
    report = runtime.switch_to(open_loop, y, last)
    assert report.mode == "command_matched"
    assert report.command_jump == pytest.approx(0.5 - last)  # no state to match: the jump is stated
    assert runtime.step(y)[0].tolist() == [0.5]
    report = runtime.switch_to(pd, y, np.array([0.5]))
    assert np.abs(report.command_jump).max() < 1e-9
    assert runtime.step(y)[0] == pytest.approx([0.5], abs=1e-9)
