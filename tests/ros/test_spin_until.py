"""``maglev_plant.ros_spin.spin_until``: its deadline holds while the C++ spin loop is busy."""

from __future__ import annotations

import threading
import time

import rclpy
from rclpy.qos import QoSProfile
from rclpy.task import Future
from std_msgs.msg import Float64

from maglev_plant.ros_spin import frozen_heap, make_executor, spin_until


def test_the_deadline_holds_while_every_event_runs_in_cpp(ros_context):
    """A ping-pong keeps the executor busy without end; the C++ loop never waits, so it never looks
    at its own timeout (an earlier scratch loop like this one spun for hours): the deadline must."""
    node = rclpy.create_node("spin_until_busy", context=ros_context)
    executor = make_executor(ros_context)
    executor.add_node(node)
    qos = QoSProfile(depth=10)
    pub_ping = node.create_publisher(Float64, "spin_ping", qos)
    pub_pong = node.create_publisher(Float64, "spin_pong", qos)
    bounces = [0]

    def pong(msg: Float64) -> None:
        bounces[0] += 1
        pub_ping.publish(msg)

    node.create_subscription(Float64, "spin_ping", lambda m: pub_pong.publish(m), qos)
    node.create_subscription(Float64, "spin_pong", pong, qos)
    try:
        assert spin_until(executor, lambda: pub_ping.get_subscription_count() == 1, timeout_s=10.0)
        pub_ping.publish(Float64(data=1.0))
        never = Future()
        rescue = threading.Timer(10.0, never.set_result, (True,))  # without the deadline: fail, not hang
        rescue.start()
        started = time.monotonic()
        assert spin_until(executor, lambda: False, timeout_s=0.5, wake=never) is False
        took = time.monotonic() - started
        rescue.cancel()
        assert bounces[0] > 100  # it was busy all along
        assert took < 5.0, f"spin_until came back {took:.1f} s after a 0.5 s deadline"
        assert not never.done()  # the caller's future is not touched
    finally:
        executor.shutdown()
        node.destroy_node()


def test_frozen_heap_unfreezes_after_the_block():
    import gc

    with frozen_heap():
        assert gc.get_freeze_count() > 0
    assert gc.get_freeze_count() == 0
