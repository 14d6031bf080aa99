"""use_sim_time: a node with it follows the plant's /clock; liveness timers stay on the steady clock."""

from __future__ import annotations

import rclpy
from rclpy.parameter import Parameter

from maglev_control.controller_node import ControllerNode
from maglev_plant.plant_node import PlantNode
from maglev_plant.ros_spin import close_graph, make_executor, spin_until
from maglev_plant.stamps import sample_stamp_ns
from maglev_plant.steady_timer import steady_timer

SIM_TIME = [Parameter("use_sim_time", value=True)]


def test_a_node_with_use_sim_time_reads_the_plants_clock(ros_context) -> None:
    plant = PlantNode(context=ros_context)
    controller = ControllerNode(context=ros_context)
    listener = rclpy.create_node("sim_time_listener", context=ros_context, parameter_overrides=SIM_TIME)
    executor = make_executor(ros_context)
    nodes = [plant, controller, listener]
    for node in nodes:
        executor.add_node(node)
    try:
        target_ns = 50_000_000  # 50 ms of plant time
        assert spin_until(executor, lambda: listener.get_clock().now().nanoseconds >= target_ns, timeout_s=30.0)
        now_ns = listener.get_clock().now().nanoseconds
        period_ns = sample_stamp_ns(1, plant.sim.rate_hz)
        assert now_ns % period_ns == 0, "a sample's stamp, not a wall time"
        assert now_ns <= sample_stamp_ns(plant.sim.index, plant.sim.rate_hz), "no later than the plant"
        assert plant.get_clock().now().nanoseconds > 10**18, "the plant itself stays on the wall clock"
    finally:
        close_graph(executor, nodes)


def test_steady_timers_fire_with_use_sim_time_and_no_clock(ros_context) -> None:
    node = rclpy.create_node("steady_timer_node", context=ros_context, parameter_overrides=SIM_TIME)
    fired: list[int] = []
    steady_timer(node, 0.01, lambda: fired.append(1))
    executor = make_executor(ros_context)
    executor.add_node(node)
    try:
        assert node.get_clock().now().nanoseconds == 0, "no /clock: sim time stands at 0"
        assert spin_until(executor, lambda: len(fired) >= 3, timeout_s=10.0)
    finally:
        close_graph(executor, [node])
