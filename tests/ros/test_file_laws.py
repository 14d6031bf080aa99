"""The hinf / mu laws: controller files on the controller node (loaded, rejected, flown, switched)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter

from maglev_control.controller_node import ControllerNode
from maglev_control.robust.synthesis import design_controller_file
from maglev_experiments.rig.graph import GraphOptions, Switch, run_graph
from maglev_plant.models import load_model


@pytest.fixture(scope="module")
def mu_file(tmp_path_factory) -> Path:
    # One D-K iteration on Hata's additive problem: a 7th-order stabilising design in ~2 s.
    path = tmp_path_factory.mktemp("k") / "k_add.npz"
    result = design_controller_file("hata1998-additive", "dk", path, max_iter=1)
    assert result["success"], result
    return path


@pytest.fixture
def hata_node(ros_context):
    node = ControllerNode(context=ros_context, parameter_overrides=[Parameter("model", value="ball_hata")])
    yield node
    node.destroy_node()


def _set(node: ControllerNode, name: str, value: object):
    return node.set_parameters([Parameter(name, value=value)])[0]


def test_mu_file_is_accepted(hata_node: ControllerNode, mu_file: Path) -> None:
    assert _set(hata_node, "mu.controller_file", str(mu_file)).successful
    result = _set(hata_node, "controller", "mu")
    assert result.successful, result.reason
    assert hata_node.active.law == "mu"
    assert hata_node.active.controller.metadata["order"] == 7


def test_law_without_file_is_rejected(hata_node: ControllerNode) -> None:
    before = hata_node.runtime.controller
    result = _set(hata_node, "controller", "hinf")
    assert not result.successful
    assert "hinf.controller_file is empty" in result.reason
    assert hata_node.runtime.controller is before and hata_node.active.law == "pd"


def test_malformed_file_is_rejected_naming_it(hata_node: ControllerNode, tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a controller")
    result = _set(hata_node, "mu.controller_file", str(bad))
    assert not result.successful
    assert "mu.controller_file" in result.reason and "bad.npz" in result.reason
    assert hata_node.get_parameter("mu.controller_file").value == ""


def test_wrong_kind_is_rejected(hata_node: ControllerNode, mu_file: Path) -> None:
    result = _set(hata_node, "hinf.controller_file", str(mu_file))
    assert not result.successful
    assert "holds a 'mu' design" in result.reason


def test_wrong_plant_is_rejected(ros_context, mu_file: Path) -> None:
    # A voltage-mode Hata design cannot run the current-driven Inoue ball: its loop is not stable.
    node = ControllerNode(context=ros_context)
    result = _set(node, "mu.controller_file", str(mu_file))
    assert not result.successful
    node.destroy_node()


def test_switch_pd_to_mu_while_levitating(mu_file: Path) -> None:
    run = run_graph(GraphOptions(model="ball_hata", controller="pd", rate_hz=1000.0, duration_s=2.0,
                                 initial_gap_offset_m=0.2e-3,
                                 controller_settings={"mu.controller_file": str(mu_file)}),
                    switches=[Switch(1.0, "mu")])
    assert [(law, ok) for _, law, ok, _ in run.switches] == [("mu", True)]
    assert not run.faulted
    setpoint = load_model("ball_hata").equilibrium()[0][0]
    t = run.sample_index / 1000.0
    dev = run.gap_m - setpoint
    assert np.max(np.abs(dev[(t > 0.95) & (t < 1.2)])) < 20e-6  # bumpless: no visible jump at the switch
    assert np.max(np.abs(dev[t > 1.8])) < 5e-6
