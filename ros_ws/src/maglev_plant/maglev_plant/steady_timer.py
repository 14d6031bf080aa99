"""Timers on the steady clock: liveness and housekeeping that must not follow ``use_sim_time``.

rclpy puts a node's timers on the node's clock, which follows ``/clock`` once the node's
``use_sim_time`` parameter is true. A watchdog on that clock never fires when the plant stops,
which is exactly when it must (a silent peer, a stalled lock-step sample to re-send), and a claim
or a discovery period has nothing to do with plant time. So these run on the steady clock, and a
node's plant time comes from the samples themselves (their stamps and indices, exact), never from
a timer.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node


def steady_timer(node: Node, period_s: float, callback: Callable[[], None], **kwargs: Any) -> Any:
    """``node.create_timer(period_s, callback)`` on a steady clock of its own (``kwargs``:
    callback_group, ...). Not one clock for the process: the EventsExecutor's timer manager prints
    "the number of timers associated with this clock is large" on stdout (into a ``--json``
    output) once one clock carries more than 7 timers of its nodes, as the graphs of a reproduction
    did; a clock per timer costs nothing and prints nothing (measured with 39 timers)."""
    return node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME), **kwargs)


__all__ = ["steady_timer"]
