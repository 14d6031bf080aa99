"""Parameter handling of the controller node: validate on-set, apply post-set, reject with a reason."""

from __future__ import annotations

import math

import pytest
import rclpy
from maglev_interfaces.msg import CoilCommand, CoilCurrent, ControllerStatus, GapMeasurement
from rclpy.parameter import Parameter

from maglev_control.controller_node import ControllerNode
from maglev_control.errors import ControllerRejected
from maglev_plant.graph_contract import DATA_QOS
from maglev_plant.models import load_model
from maglev_plant.ros_spin import make_executor, spin_until


@pytest.fixture
def node(ros_context):
    n = ControllerNode(context=ros_context)
    yield n
    n.destroy_node()


def _set(node: ControllerNode, name: str, value: object):
    return node.set_parameters([Parameter(name, value=value)])[0]


def _feed_samples(context, node: ControllerNode, indices: range) -> tuple[list, list]:
    """Publish equilibrium gap/current samples; return the commands and statuses the node answers."""
    x_eq, _ = load_model("ball_inoue").equilibrium()
    probe = rclpy.create_node("probe", context=context)
    pub_gap = probe.create_publisher(GapMeasurement, "gap", DATA_QOS)
    pub_cur = probe.create_publisher(CoilCurrent, "coil_current", DATA_QOS)
    commands: list[CoilCommand] = []
    statuses: list[ControllerStatus] = []
    probe.create_subscription(CoilCommand, "coil_command", commands.append, DATA_QOS)
    probe.create_subscription(ControllerStatus, "controller_status", statuses.append, DATA_QOS)
    ex = make_executor(context)
    ex.add_node(node)
    ex.add_node(probe)
    spin_until(ex, lambda: pub_gap.get_subscription_count() > 0, timeout_s=5)
    for k in indices:
        pub_cur.publish(CoilCurrent(sample_index=k, current_a=[x_eq[2]]))
        pub_gap.publish(GapMeasurement(sample_index=k, gap_m=[x_eq[0]], in_range=[True]))
        spin_until(ex, lambda k=k: bool(statuses) and statuses[-1].sample_index == k, timeout_s=5)
    ex.remove_node(node)
    probe.destroy_node()
    return commands, statuses


def test_switch_takes_effect_at_the_next_sample(ros_context, node: ControllerNode) -> None:
    assert node.active.law == "pd"
    result = _set(node, "controller", "lqr")
    assert result.successful, result.reason
    assert node.active.law == "lqr"
    assert node.runtime.controller.name == "pd"  # nothing changes in the middle of a sample
    commands, statuses = _feed_samples(ros_context, node, range(3))
    assert [s.law for s in statuses] == ["lqr", "lqr", "lqr"]
    assert node.runtime.controller.name == "lqr"
    i0 = load_model("ball_inoue").equilibrium()[1][0]
    assert [c.sample_index for c in commands] == [0, 1, 2]
    assert all(c.mode == CoilCommand.MODE_CURRENT and c.value[0] == pytest.approx(i0, abs=1e-9) for c in commands)


def test_unknown_law_rejected_nothing_changes(node: ControllerNode) -> None:
    before = node.runtime.controller
    result = _set(node, "controller", "fuzzy")
    assert not result.successful
    assert "unknown controller 'fuzzy'" in result.reason and "lqr" in result.reason
    assert node.runtime.controller is before
    assert node.get_parameter("controller").value == "pd"


def test_nan_gain_rejected(node: ControllerNode) -> None:
    before = node.runtime.controller
    result = _set(node, "pd.kp", math.nan)
    assert not result.successful
    assert result.reason  # rclpy's range check or ours: either way a reason is given
    assert node.runtime.controller is before
    assert math.isfinite(node.get_parameter("pd.kp").value)


def test_destabilising_gain_rejected_with_reason(node: ControllerNode) -> None:
    before = node.runtime.controller
    result = _set(node, "pd.kp", 100.0)  # far below the magnet's negative stiffness: unstable loop
    assert not result.successful
    assert "unstable" in result.reason
    assert node.runtime.controller is before
    assert node.get_parameter("pd.kp").value != 100.0


def test_gain_change_of_active_law_redesigns(node: ControllerNode) -> None:
    result = _set(node, "pd.kp", 1500.0)
    assert result.successful, result.reason
    assert node.active.controller.metadata["kp"] == pytest.approx(1500.0)


def test_structural_parameters_are_read_only(node: ControllerNode) -> None:
    result = _set(node, "model", "ball_hata")
    assert not result.successful


def test_destabilising_initial_law_refuses_to_start(ros_context) -> None:
    with pytest.raises(ControllerRejected, match="unstable"):
        ControllerNode(context=ros_context, parameter_overrides=[Parameter("pd.kp", value=100.0)])
