"""Spinning helpers shared by the nodes' entry points and the in-process graphs.

``rclpy.experimental.EventsExecutor`` is about ten times faster than the SingleThreadedExecutor
here, but its ``spin()`` busy-loops and ignores SIGINT, and its constructor takes SIGINT/SIGTERM
for itself, so we always loop on ``spin_once(timeout_sec=...)`` with a predicate and put the
process's own handler back after building one (:mod:`maglev_plant.process`).
"""

from __future__ import annotations

import contextlib
import gc
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any, NoReturn

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from maglev_plant import process

#: Longest a spin loop sleeps before it looks at its predicate (and the stop flag) again, s.
SPIN_SLICE_S = 0.05


def make_executor(context: Context | None = None) -> Executor:
    """The executor we use everywhere: EventsExecutor (never MultiThreadedExecutor)."""
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor(context=context)
    process.reassert_handlers()  # its constructor installed a one-shot handler of its own
    return executor


@contextlib.contextmanager
def frozen_heap() -> Iterator[None]:
    """While spinning, the objects alive at the start are out of the garbage collector's reach.

    Entered once the nodes are built: ``gc.collect()`` then ``gc.freeze()``, so a full collection
    walks what the run allocates, not the ~70,000 objects the imports and nodes left (one full
    collection of those takes 34 ms here: 170 samples of a 5 kHz realtime loop started late). On
    exit ``gc.unfreeze()``, so a process that runs graph after graph (tests, a reproduction's
    flights) still collects what an earlier one left.
    """
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def spin_until(
    executor: Executor,
    done: Callable[[], bool],
    *,
    timeout_s: float | None = None,
    until_stop: bool = True,
    wake: Future | None = None,
) -> bool:
    """Spin until ``done()`` is true; False if ``timeout_s`` (wall clock) ran out first.

    Also returns (False, unless ``done()``) once the process was asked to stop, so no loop of
    ours outlives a SIGINT / SIGTERM; ``until_stop=False`` is for the short, bounded loops of a
    clean stop itself (cancel a goal, drain a recorder), which the stop watchdog bounds.

    ``wake``: a future that is done once ``done()`` may have turned true (the plant's
    ``finished_future``, or a future nothing completes). With it, the executor
    runs every event in C++ (``spin_until_future_complete``; the per-event Python round trip of
    ``spin_once`` costs about a fifth of a lock-step sample) and comes back to Python when ``wake``
    is done, when a stop is requested (the signal handler completes the future the C++ loop waits
    on) or when no event came for :data:`SPIN_SLICE_S` -- not after a slice of busy spinning: the
    C++ loop looks at its timeout only while it waits. So ``done()`` is looked at then: give
    ``wake`` only where it cannot turn true unseen. ``timeout_s`` holds while busy too (a timer
    thread completes the future the C++ loop waits on). Without ``wake``, one ``spin_once`` an event.
    """
    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    context = executor.context
    stop = process.current() if until_stop else None
    woken = _woken_by(wake, stop) if wake is not None else None
    alarm = None
    if woken is not None and timeout_s is not None:  # the C++ loop would not look at the deadline while busy
        alarm = threading.Timer(max(timeout_s, 0.0), woken.wake)  # (Future.set_result is thread-safe)
        alarm.daemon = True
        alarm.start()
    try:
        while context.ok() and not done():
            if stop is not None and stop.requested:
                return done()
            if deadline is not None and time.monotonic() > deadline:
                return False
            if woken is not None and not woken.done():
                executor.spin_until_future_complete(woken, timeout_sec=SPIN_SLICE_S)
            else:
                executor.spin_once(timeout_sec=SPIN_SLICE_S)
        return done()
    finally:
        if alarm is not None:
            alarm.cancel()
        if woken is not None and stop is not None:
            stop.remove_on_stop(woken.wake)


class _Woken(Future):
    """Done once ``wake`` is done or a stop was requested: what the C++ spin loop waits on."""

    def wake(self, _done: object = None) -> None:
        if not self.done():
            self.set_result(True)


def _woken_by(wake: Future, stop: process.StopRequest | None) -> _Woken:
    woken = _Woken()
    wake.add_done_callback(woken.wake)
    if stop is not None:
        stop.on_stop(woken.wake)
    return woken


def close_graph(executor: Executor | None, nodes: Sequence[Node], *, timeout_s: float = 0.5,
                destroy: bool = True) -> None:
    """Tear down: take every node off the executor, shut the executor down, then destroy the nodes.

    In that order: a node destroyed while still attached wakes its executor from ``destroy_node``.
    Every node's optional ``stop_sampling()`` runs first (a realtime plant ends the thread its
    samples run on, which publishes through the other nodes of the process and into their
    listeners), then every node's optional ``on_exit()`` (the plant flushes its last events, the
    recorder closes its bag), and only then is any node destroyed. ``destroy=False`` (a process about to exit) stops
    after ``on_exit``: the process then calls :func:`release_endpoints` under a time budget
    (:func:`maglev_plant.process.finish`).
    """
    for node in nodes:
        if node.executor is not None:
            # (rclpy's setter removes it from the executor; its annotation omits the None it handles)
            node.executor = None  # type: ignore[assignment]
    if executor is not None:
        executor.shutdown(timeout_sec=timeout_s)
    for node in nodes:
        stop_sampling = getattr(node, "stop_sampling", None)
        if stop_sampling is not None:
            stop_sampling()
    for node in nodes:
        on_exit = getattr(node, "on_exit", None)
        if on_exit is not None:
            on_exit()
    if destroy:
        for node in nodes:
            node.destroy_node()


def release_endpoints(nodes: Sequence[Node]) -> None:
    """Destroy every publisher, subscription, service, client and timer of ``nodes``, so peers unmatch
    them at once and stop sending (a reliable writer re-sends to a reader that never acknowledges) --
    but not the nodes themselves, whose last ``rcl_node_fini`` deletes the DDS participant: that
    deletion crashed (SIGSEGV in ``destroy_when_not_in_use``, 2 of 8 stops of a controller whose
    plant had been SIGKILLed), and an exiting process loses nothing by skipping it.
    """
    for node in nodes:
        # Any: each destroy_* takes the entity type of the iterator it is paired with
        kinds: tuple[tuple[Iterable[Any], Callable[[Any], bool]], ...] = (
            (node.publishers, node.destroy_publisher), (node.subscriptions, node.destroy_subscription),
            (node.clients, node.destroy_client), (node.services, node.destroy_service),
            (node.timers, node.destroy_timer))
        for entities, destroy in kinds:
            for entity in list(entities):
                destroy(entity)


#: Errors that mean "the user gave bad input" at a node's start: one line, exit status 2.
def _bad_input_errors() -> tuple[type[BaseException], ...]:
    from rclpy.exceptions import NameValidationException, ParameterException

    from maglev_plant.errors import MaglevPlantError

    return (MaglevPlantError, ValueError, OSError, ParameterException, NameValidationException)


def run_node_process(
    label: str,
    build: Callable[[], Sequence[Node]],
    *,
    args: list[str] | None = None,
    done: Callable[[], bool] = lambda: False,
    exit_code: Callable[[], int] = lambda: 0,
    after: Callable[[], None] | None = None,
    bad_input: tuple[type[BaseException], ...] = (),
) -> NoReturn:
    """The whole life of a node executable: signals, init, build, spin, bounded teardown, exit.

    ``build`` makes the nodes (bad input raises one of ``bad_input`` or the common errors: one
    line on stderr, exit 2); the process spins until ``done()`` or SIGINT / SIGTERM; ``after``
    runs after the nodes' ``on_exit`` (e.g. the recorder's final report); the exit status is 0
    after a stop signal, else ``exit_code()``. The stop is bounded (:mod:`maglev_plant.process`).
    """
    stop = process.install(label=label)
    errors = (*_bad_input_errors(), *bad_input)
    nodes: list[Node] = []
    executor: Executor | None = None
    try:
        # A stop signal during start-up unwinds it (KeyboardInterrupt, when the entry point asked
        # for that); while spinning it only sets the flag the spin loop looks at.
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except KeyboardInterrupt:
            raise
        except Exception as exc:  # malformed --ros-args and the like: rclpy says what is wrong
            _fail(label, exc)
        try:
            nodes = list(build())
        except errors as exc:
            _fail(label, exc)
        stop.raise_in_main = False
        if not stop.requested:
            executor = make_executor()
            for node in nodes:
                executor.add_node(node)
            # Every event in C++ until a node's finished future (the plant's) is done, or a slice ends
            # and the stop flag and done() are looked at (a node without one: a future never done).
            wake = next((f for f in (getattr(n, "finished_future", None) for n in nodes) if isinstance(f, Future)),
                        Future())
            try:
                with frozen_heap():
                    spin_until(executor, lambda: stop.requested or done(), wake=wake)
            except (KeyboardInterrupt, ExternalShutdownException):
                pass
            stop.arm_watchdog()  # a stop of our own (done) is bounded too
    except (KeyboardInterrupt, SystemError):
        # SystemError: a KeyboardInterrupt raised inside a C extension's callback during start-up
        if not stop.requested:
            raise
    finally:
        stop.raise_in_main = False
        close_graph(executor, nodes, destroy=False)
    if after is not None:
        after()
    process.finish(stop.exit_code(exit_code()), lambda: release_endpoints(nodes))


def _fail(label: str, exc: BaseException) -> NoReturn:
    """One line for a user, exit status 2 (no traceback)."""
    message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    print(f"{label}: {message}", file=sys.stderr)
    rclpy.try_shutdown()
    process.exit_now(process.EXIT_BAD_INPUT)
