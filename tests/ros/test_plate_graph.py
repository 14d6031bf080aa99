"""The thin steel plate on the ROS graph: lock-step equals the ROS-free loop, LQR and mu levitate it,
LQR -> mu switch while it levitates, a wrong-dimension controller file is refused."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter

from maglev_control.controller_node import ControllerNode
from maglev_control.robust.synthesis import design_controller_file
from maglev_experiments.repro.hasegawa2006.problem import design_plate_mu
from maglev_experiments.rig.graph import GraphOptions, Switch, run_graph
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.models import load_model

RATE_HZ = 1000.0
LQR_Q_I_R_I = {"lqr.q_gap": 1.0, "lqr.q_velocity": 1.0, "lqr.q_current": 1.0, "lqr.r": 1.0}  # Hasegawa (18)


@pytest.fixture(scope="module")
def plate_mu_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("k") / "plate_mu.npz"
    result = design_plate_mu(path)
    assert result.success, result.message
    return path


def test_lockstep_plate_graph_reproduces_the_ros_free_loop() -> None:
    options = GraphOptions(model="plate_hasegawa", controller="lqr", rate_hz=RATE_HZ, duration_s=0.6,
                           initial_gap_offset_m=0.3e-3, controller_settings=LQR_Q_I_R_I)
    run = run_graph(options)
    assert not run.faulted
    model = load_model("plate_hasegawa")
    settings = {k.split(".", 1)[1]: v for k, v in LQR_Q_I_R_I.items()}
    ref = run_loop(model, design(model, "lqr", RATE_HZ, settings), rate_hz=RATE_HZ, duration_s=0.6,
                   initial_gap_offset_m=0.3e-3)
    assert run.gaps_m.shape == (601, 5)
    np.testing.assert_array_equal(run.sample_index, np.arange(601))
    assert np.max(np.abs(run.gaps_m - ref.gap_m)) < 1e-12  # every sample, every sensor
    assert np.max(np.abs(run.gaps_m[0] - 5.3e-3)) < 1e-6  # started 0.3 mm below the magnets (heave)
    assert np.max(np.abs(run.gaps_m[-1] - 5e-3)) < 20e-6


def test_lqr_to_mu_switch_while_the_plate_levitates(plate_mu_file) -> None:
    options = GraphOptions(model="plate_hasegawa", controller="lqr", rate_hz=RATE_HZ, duration_s=2.0,
                           initial_gap_offset_m=0.2e-3,
                           controller_settings={**LQR_Q_I_R_I, "mu.controller_file": str(plate_mu_file)})
    run = run_graph(options, switches=[Switch(1.0, "mu")])
    assert [(law, ok) for _, law, ok, _ in run.switches] == [("mu", True)]
    assert not run.faulted
    t = run.sample_index / RATE_HZ
    dev = run.gaps_m - 5e-3
    assert np.max(np.abs(dev[(t > 0.9) & (t < 1.0)])) < 20e-6  # LQR has it at 5 mm
    assert np.max(np.abs(dev[(t >= 1.0) & (t < 1.2)])) < 50e-6  # no jump at the switch
    assert np.max(np.abs(dev[t > 1.8])) < 20e-6  # mu holds it


def test_plate_mu_law_refuses_a_ball_controller_file(ros_context, tmp_path) -> None:
    ball_file = tmp_path / "ball.npz"
    assert design_controller_file("hata1998-additive", "dk", ball_file, max_iter=1)["success"]
    node = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter("model", value="plate_hasegawa"), Parameter("controller", value="lqr"),
        *[Parameter(k, value=v) for k, v in LQR_Q_I_R_I.items()]])
    try:
        result = node.set_parameters([Parameter("mu.controller_file", value=str(ball_file)),
                                      Parameter("controller", value="mu")])
        assert not all(r.successful for r in result)
        reason = " ".join(r.reason for r in result)
        assert "ball.npz" in reason and node.runtime_law == "lqr"
    finally:
        node.destroy_node()
