"""Spinning helpers shared by the nodes' entry points and the in-process graph.

``rclpy.experimental.EventsExecutor`` is about ten times faster than the
SingleThreadedExecutor here, but its ``spin()`` busy-loops and ignores SIGINT, so
we always loop on ``spin_once(timeout_sec=...)`` with a predicate.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable, Iterable

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node

SPIN_SLICE_S = 0.05


def make_executor(context: Context | None = None) -> Executor:
    """The executor we use everywhere: EventsExecutor (never MultiThreadedExecutor)."""
    from rclpy.experimental import EventsExecutor

    return EventsExecutor(context=context)


def spin_until(
    executor: Executor,
    done: Callable[[], bool],
    *,
    timeout_s: float | None = None,
    on_idle: Callable[[], None] | None = None,
) -> bool:
    """Spin until ``done()`` is true; False if ``timeout_s`` (wall clock) ran out first."""
    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    context = executor.context
    while context.ok() and not done():
        if deadline is not None and time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=SPIN_SLICE_S)
        if on_idle is not None:
            on_idle()
    return done()


def run_nodes(nodes: Iterable[Node], done: Callable[[], bool] = lambda: False) -> None:
    """Entry-point body: spin ``nodes`` until ``done()`` or Ctrl-C / SIGTERM, then clean up."""
    nodes = list(nodes)
    executor = make_executor()
    for node in nodes:
        executor.add_node(node)
    # SIGINT/SIGTERM only set a flag: an exception raised by a signal inside a compiled kernel
    # call surfaces as a SystemError instead of a clean stop (seen at SIGINT during a run).
    stop_requested: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda received, _frame: stop_requested.append(received))
    try:
        spin_until(executor, lambda: bool(stop_requested) or done())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
