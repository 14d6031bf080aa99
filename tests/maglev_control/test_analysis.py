"""Closed loops, the nominal stability check and the node's acceptance path."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from maglev_control import (
    ControllerRejected,
    check_nominal_stability,
    closed_loop,
    design_controller,
    get_law,
    validate_controller,
)

DT = 1e-3


def test_closed_loop_signals_and_static_response(inoue_plant) -> None:
    ctrl = get_law("pd").design(inoue_plant, DT)
    for form, dt in (("continuous", 0), ("discrete", DT)):
        sys = closed_loop(inoue_plant, ctrl, form)
        assert sys.dt == dt
        assert sys.input_labels == ["force_n", "d_current_command_a_dist"]
        assert sys.output_labels == ["d_gap_m", "d_current_a", "d_current_command_a"]
        assert sys.nstates == 3 + (1 if form == "continuous" else 2)
        # a constant force F under PD: Kx x + F = Ki kP x at rest -> x = F / (Ki kP - Kx)
        kx = inoue_plant.A[1, 0] * 0.615
        ki = -inoue_plant.A[1, 2] * 0.615
        dc = sys.dcgain()
        assert dc[0, 0] == pytest.approx(1.0 / (ki * 1368.0 - kx), rel=1e-6)
        assert dc[2, 0] == pytest.approx(1368.0 / (ki * 1368.0 - kx), rel=1e-6)  # du = kP x


def test_open_loop_is_reported_unstable(inoue_plant) -> None:
    ctrl = get_law("pd").design(inoue_plant, DT, get_law("pd").make_settings(inoue_plant, {"kp": 0.0}))
    report = check_nominal_stability(inoue_plant, ctrl)
    assert not report.stable_continuous and not report.stable_discrete
    assert "UNSTABLE" in report.message
    # unstable mechanical pole sqrt(Kx/m) = 51.5 rad/s survives (kD alone cannot hold a static load)
    assert report.closed_loop_poles_continuous.real.max() > 0


def test_design_controller_accepts_the_defaults(ball_plant) -> None:
    for name in ("pd", "lqr"):
        ctrl, report = design_controller(ball_plant, name, DT)
        assert ctrl.name == name and report.stable_discrete


@pytest.mark.parametrize(
    ("law", "values", "field", "match"),
    [
        ("pid", {}, "controller", "unknown control law 'pid'; known laws: hinf, lqr, mu, open_loop, pd"),
        ("pd", {"kp": float("nan")}, "kp", "setting kp: must be finite"),
        ("pd", {"kp": -1368.0}, "kp", "setting kp: -1368.0 is below its minimum 0.0"),
        ("pd", {"kp": 0.0}, "controller", r"nominal loop unstable: .*discrete loop at 1000 Hz UNSTABLE"),
        ("pd", {"kp": 300.0}, "controller", "UNSTABLE"),  # Ki kP = 1578 N/m < Kx = 1629 N/m
        ("pd", {"kd": 0.0}, "controller", "UNSTABLE"),
        ("pd", {"gain": 1.0}, "gain", "setting gain: unknown setting; known: kp, kd, kc"),
        ("lqr", {"r": "big"}, "r", "setting r: expected a number"),
    ],
)
def test_rejections_name_the_reason(inoue_plant, law, values, field, match) -> None:
    with pytest.raises(ControllerRejected, match=match) as info:
        design_controller(inoue_plant, law, DT, values)
    assert info.value.field == field
    assert info.value.reason == str(info.value)


def test_validate_rejects_wrong_rate_and_wrong_plant(inoue_plant, hata_plant) -> None:
    ctrl = get_law("pd").design(inoue_plant, DT)
    with pytest.raises(ControllerRejected, match=r"designed for dt = 0.001 s, node runs at 0.0005 s"):
        validate_controller(inoue_plant, ctrl, 0.5e-3)
    wide = dataclasses.replace(hata_plant, C=np.vstack([hata_plant.C, hata_plant.C]), D=np.zeros((4, 1)),
                               y_eq=np.tile(hata_plant.y_eq, 2),
                               output_names=("gap_m", "gap2_m", "current_a", "current2_a"),
                               output_kinds=("position", "position", "current", "current"))
    with pytest.raises(ControllerRejected, match="reads 2 outputs"):
        validate_controller(wide, ctrl, DT)
    assert validate_controller(inoue_plant, ctrl, DT).stable_discrete


def test_closed_loop_form_is_checked(inoue_plant) -> None:
    with pytest.raises(ValueError, match="form must be"):
        closed_loop(inoue_plant, get_law("pd").design(inoue_plant, DT), "sampled")
