"""One recorded experiment from this process: bring up what is missing, send the goal, wait.

:func:`run_experiment` is what ``maglev experiment`` and ``maglev demo`` call and what the ROS
tests use. Unless a plant node already runs on the domain (``attach``), it builds plant,
controller, experiment and recorder nodes on one private context (lock-step, EventsExecutor);
otherwise only the experiment and recorder nodes. Either way the goal goes through the
``run_experiment`` action, so the two paths differ only in who hosts the rig. The recorder is
matched with every graph topic before the goal is sent, so the bag starts with the experiment's
first sample; in-process the experiment node holds the lock-step plant while idle, so protocol
time 0 is plant sample 0, exactly as in :func:`maglev_experiments.simulation.runner.run_loop`.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import rclpy
import rclpy.logging
from maglev_interfaces.action import RunExperiment
from maglev_interfaces.srv import ValidateExperiment
from rclpy.action import ActionClient
from rclpy.context import Context
from rclpy.parameter import Parameter

from maglev_experiments.errors import ExperimentError, GraphError
from maglev_experiments.nodes.experiment import ExperimentNode
from maglev_experiments.nodes.recorder import RecorderNode, report_dict
from maglev_experiments.protocols import ProtocolError, protocol_from_dict
from maglev_experiments.rig.graph import GraphOptions, build_rig
from maglev_plant import process
from maglev_plant.ros_spin import close_graph, make_executor, spin_until

if TYPE_CHECKING:
    from rclpy.client import Client

Attach = Literal["auto", "never", "always"]
QUIET_LOGGERS = (
    "maglev_plant",
    "maglev_controller",
    "maglev_experiment",
    "maglev_recorder",
    "maglev_experiment_client",
)
QUIET_S = 0.15  # the recorder is drained when nothing arrived for this long (the plant re-sends after 0.25 s)


@dataclass(frozen=True)
class SessionOptions:
    """How to run: the rig to bring up (``graph``; ignored when attaching), attach policy, limits (s).

    ``quiet``: the nodes of this process log warnings and errors only. ``extra_nodes(context)``: more
    nodes of this process, made once the rig is (a Foxglove view: ``maglev experiment --view``).
    """

    graph: GraphOptions = field(default_factory=GraphOptions)
    attach: Attach = "auto"
    discovery_s: float = 2.0
    start_timeout_s: float = 30.0
    timeout_s: float | None = None
    domain_id: int | None = None
    plant_node: str = "maglev_plant"
    quiet: bool = True
    extra_nodes: Callable[[Context], Sequence[rclpy.node.Node]] | None = None

    def __post_init__(self) -> None:
        if self.attach not in ("auto", "never", "always"):
            raise ValueError(f"attach: must be 'auto', 'never' or 'always', not {self.attach!r}")


@dataclass
class GoalOutcome:
    """One goal's action result: outcome ``succeeded | aborted | canceled``, summary, wall time (s)."""

    protocol: str
    success: bool
    outcome: str
    message: str
    summary: dict[str, Any]
    wall_s: float
    feedback_count: int = 0

    @property
    def samples(self) -> int:
        """Samples the experiment ran."""
        return int(self.summary.get("samples", 0))

    @property
    def steps_per_s(self) -> float:
        """Experiment samples per second of wall time."""
        return self.samples / self.wall_s if self.wall_s > 0 else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return {
            "protocol": self.protocol,
            "success": self.success,
            "outcome": self.outcome,
            "message": self.message,
            "wall_s": self.wall_s,
            "samples": self.samples,
            "steps_per_s": self.steps_per_s,
            "summary": self.summary,
        }


@dataclass
class SessionResult:
    """The goals run (in order; the first failure ends the session), the bag and its accounting."""

    goals: list[GoalOutcome]
    bag_dir: Path
    recording: dict[str, Any]
    attached: bool
    wall_s: float

    @property
    def success(self) -> bool:
        """Every goal succeeded."""
        return bool(self.goals) and all(g.success for g in self.goals)

    @property
    def message(self) -> str:
        """The first failed goal's message ('' when all succeeded)."""
        return next((g.message for g in self.goals if not g.success), "")

    @property
    def samples(self) -> int:
        """Samples run by all goals."""
        return sum(g.samples for g in self.goals)

    @property
    def steps_per_s(self) -> float:
        """Samples per second of goal wall time."""
        busy = sum(g.wall_s for g in self.goals)
        return self.samples / busy if busy > 0 else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return {
            "success": self.success,
            "message": self.message,
            "bag_dir": str(self.bag_dir),
            "attached": self.attached,
            "wall_s": self.wall_s,
            "samples": self.samples,
            "steps_per_s": self.steps_per_s,
            "goals": [g.to_dict() for g in self.goals],
            "recording": self.recording,
        }


def private_domain_id() -> int:
    """A DDS domain for this process alone (101-200 by pid): a demo, a reproduction's flights or
    recordings must not talk to another graph (a second plant breaks the lock-step)."""
    return 101 + os.getpid() % 100


def plant_running(node: rclpy.node.Node, executor: Any, name: str, wait_s: float) -> bool:
    """Whether a node called ``name`` shows up in the graph within ``wait_s`` (discovery)."""

    def seen() -> bool:
        return any(n == name for n, _ in node.get_node_names_and_namespaces())

    return spin_until(executor, seen, timeout_s=wait_s)


def _goal_rejected(node: rclpy.node.Node, executor: Any, protocol: str, params_json: str) -> Exception:
    client: Client[Any, Any] = node.create_client(ValidateExperiment, "validate_experiment")
    try:
        if client.wait_for_service(timeout_sec=2.0):
            future = client.call_async(ValidateExperiment.Request(protocol=protocol, params_json=params_json))
            spin_until(executor, future.done, timeout_s=5.0)
            response = future.result() if future.done() else None
            if response is not None and not response.valid:
                return ProtocolError(response.field, response.message.split(": ", 1)[-1])
    finally:
        node.destroy_client(client)
    return GraphError("the experiment node rejected the goal (busy with another experiment?)")


Goal = tuple[str, dict[str, Any]]  # (protocol name, parameters)
FeedbackFn = Callable[[int, Any], None]  # (goal index, RunExperiment.Feedback)


def run_experiment(
    protocol: str,
    params: dict[str, Any],
    bag_dir: Path | str,
    options: SessionOptions | None = None,
    *,
    on_feedback: Callable[[Any], None] | None = None,
) -> SessionResult:
    """One goal: :func:`run_experiments` with ``[(protocol, params)]``."""
    relay = None if on_feedback is None else (lambda _i, fb: on_feedback(fb))
    return run_experiments([(protocol, params)], bag_dir, options, on_feedback=relay)


def run_experiments(
    goals: Sequence[Goal],
    bag_dir: Path | str,
    options: SessionOptions | None = None,
    *,
    on_feedback: FeedbackFn | None = None,
) -> SessionResult:
    """Run ``goals`` one after the other, all recorded into one bag ``bag_dir``.

    In-process the experiment node holds the lock-step plant between goals, so the plant state
    carries over exactly from one goal to the next (a sweep in several segments of different
    step sizes behaves as one sweep; the sample straddling a segment's end gets that segment's
    share of force only). Every goal is validated before anything starts; the first goal that
    does not succeed ends the session.

    Raises
    ------
    ProtocolError
        A protocol parameter is wrong (nothing is started), or one the in-process rig's rate cannot
        carry (a frequency at or above its Nyquist rate; attached, the goal aborts naming it).
    GraphError
        ``attach="always"`` and no plant runs, or the graph did not come up in ``start_timeout_s``.
    """
    opts = options or SessionOptions()
    if not goals:
        raise ValueError("goals: need at least one (protocol, params) goal")
    for protocol, params in goals:  # a bad field fails before anything starts
        protocol_from_dict(protocol, params)
    with process.flag_only():  # SIGINT / SIGTERM: cancel the goal, close the bag, return what ran
        return _run_session(goals, bag_dir, opts, on_feedback)


def _stopping() -> bool:
    stop = process.current()
    return stop is not None and stop.requested


def _graph_ready(executor: Any, action: ActionClient[Any, Any, Any], recorder: RecorderNode,
                 timeout_s: float) -> bool:
    """Spin until ``action``'s server is ready and the recorder's topics have publishers; False if
    not within ``timeout_s`` (or a signal came)."""
    return spin_until(executor, lambda: bool(recorder.matched() and action.server_is_ready()), timeout_s=timeout_s)


def _action_server_seen(node: rclpy.node.Node, action: str = "run_experiment") -> str:
    """What the ROS graph has of ``action``'s server, for an error. rmw_fastrtps calls a service
    available when the graph has request readers and response writers in equal numbers and the
    client has matched some of each; an action, when its three services are and its status and
    feedback have publishers. Endpoints are named by node and participant (a GUID prefix), so a
    stale or half-made server shows."""
    def owners(infos: list[Any]) -> str:
        return "[" + ", ".join(f"{i.node_namespace.rstrip('/')}/{i.node_name}@{bytes(i.endpoint_gid[:12]).hex()}"
                               for i in infos) + "]"

    parts = []
    for service in ("send_goal", "cancel_goal", "get_result"):
        base = f"{action}/_action/{service}"
        readers = node.get_subscriptions_info_by_topic(f"rq/{base}Request", no_mangle=True)
        writers = node.get_publishers_info_by_topic(f"rr/{base}Reply", no_mangle=True)
        parts.append(f"{service}: request readers {owners(readers)}, response writers {owners(writers)}")
    for topic in ("status", "feedback"):
        parts.append(f"{topic}: publishers {owners(node.get_publishers_info_by_topic(f'/{action}/_action/{topic}'))}")
    return f"the action client of /{action} is not ready; on the graph: " + "; ".join(parts)


def _run_session(goals: Sequence[Goal], bag_dir: Path | str, opts: SessionOptions,
                 on_feedback: FeedbackFn | None) -> SessionResult:
    context = Context()
    rclpy.init(context=context, domain_id=opts.domain_id)
    if opts.quiet:
        for name in QUIET_LOGGERS:
            rclpy.logging.set_logger_level(name, rclpy.logging.LoggingSeverity.WARN)
    nodes: list[rclpy.node.Node] = []
    executor = make_executor(context)
    started = time.perf_counter()
    action: ActionClient[Any, Any, Any] | None = None
    try:
        client_node = rclpy.create_node("maglev_experiment_client", context=context)
        nodes.append(client_node)
        executor.add_node(client_node)
        attached = False
        if opts.attach != "never":
            attached = plant_running(client_node, executor, opts.plant_node, opts.discovery_s)
            if opts.attach == "always" and not attached:
                raise GraphError(f"no {opts.plant_node} node on this domain within {opts.discovery_s:g} s")
        if not attached:  # the rate is known: what it cannot carry fails before the bag exists
            for protocol, params in goals:
                protocol_from_dict(protocol, params).check_rate(opts.graph.rate_hz)
        recorder = RecorderNode(bag_dir=bag_dir, context=context)
        rig: list[rclpy.node.Node] = []
        if not attached:
            rig = list(build_rig(opts.graph, context, wait_for_force=True, duration_s=0.0))
        experiment = ExperimentNode(
            context=context,
            parameter_overrides=[
                Parameter("hold_when_idle", value=not attached),
                Parameter("plant_node", value=opts.plant_node),
            ],
        )
        extra = list(opts.extra_nodes(context)) if opts.extra_nodes is not None else []
        for node in (recorder, *rig, experiment, *extra):
            nodes.append(node)
            executor.add_node(node)
        action = ActionClient(client_node, RunExperiment, "run_experiment")
        if not _graph_ready(executor, action, recorder, opts.start_timeout_s):
            if _stopping():
                raise ExperimentError("stopped by a signal while the graph came up")
            missing = [t for t in recorder.subscriptions_by_topic if not recorder.matched([t])]
            raise GraphError(
                f"the graph did not come up within {opts.start_timeout_s:g} s; "
                + (f"no publisher on {', '.join(missing)}" if missing else _action_server_seen(client_node))
            )
        outcomes: list[GoalOutcome] = []
        for i, (protocol, params) in enumerate(goals):
            relay = None if on_feedback is None else (lambda fb, i=i: on_feedback(i, fb))
            outcomes.append(_run_goal(client_node, executor, action, protocol, params, opts, relay))
            if not outcomes[-1].success or _stopping():
                break
        _drain(executor, recorder, max_s=0.3 if _stopping() else 2.0)
        report = report_dict(recorder.close())
        return SessionResult(outcomes, recorder.path, report, attached, time.perf_counter() - started)
    finally:
        if action is not None:  # (a waitable: destroy_node leaves it, and with it the participant, to the GC)
            action.destroy()
        close_graph(executor, list(reversed(nodes)))
        context.try_shutdown()


def _run_goal(
    node: rclpy.node.Node,
    executor: Any,
    action: ActionClient,
    protocol: str,
    params: dict[str, Any],
    opts: SessionOptions,
    on_feedback: Callable[[Any], None] | None,
) -> GoalOutcome:
    """Send one goal, spin until its result (Ctrl-C or ``timeout_s`` cancels it)."""
    params_json = json.dumps(params)
    counter = [0]

    def feedback(msg: Any) -> None:
        counter[0] += 1
        if on_feedback is not None:
            on_feedback(msg.feedback)

    started = time.perf_counter()
    goal_future = action.send_goal_async(
        RunExperiment.Goal(protocol=protocol, params_json=params_json), feedback_callback=feedback
    )
    spin_until(executor, goal_future.done, timeout_s=opts.start_timeout_s)
    handle = goal_future.result() if goal_future.done() else None
    if handle is None and _stopping():
        raise ExperimentError("stopped by a signal before the goal started")
    if handle is None or not handle.accepted:
        raise _goal_rejected(node, executor, protocol, params_json)
    result_future = handle.get_result_async()
    try:
        if not spin_until(executor, result_future.done, timeout_s=opts.timeout_s, wake=result_future):
            raise KeyboardInterrupt
    except KeyboardInterrupt:  # Ctrl-C, SIGTERM or the wall-time limit: cancel, keep what was recorded
        cancel = handle.cancel_goal_async()
        # Bounded: a stop signal leaves the process STOP_DEADLINE_S in all (maglev_plant.process).
        spin_until(executor, lambda: cancel.done() and result_future.done(),
                   timeout_s=0.6 if _stopping() else 10.0, until_stop=False)
    if not result_future.done():
        raise ExperimentError("no result from the experiment node (cancelled, and it did not answer)")
    response = result_future.result()
    assert response is not None  # done, and only the goal was cancelled, not this request
    result = response.result
    summary = json.loads(result.summary_json or "{}")
    wall_s = float(summary.get("wall_s") or (time.perf_counter() - started))
    return GoalOutcome(
        protocol,
        bool(result.success),
        str(summary.get("outcome", "aborted")),
        result.message,
        summary,
        wall_s,
        counter[0],
    )


def _drain(executor: Any, recorder: RecorderNode, max_s: float = 2.0) -> None:
    """Spin until the recorder got nothing new for ``QUIET_S`` (or ``max_s``)."""
    deadline = time.monotonic() + max_s

    def total() -> int:
        bag = recorder.recorder
        assert bag is not None  # a built recorder node has its bag open
        return sum(a.received for a in bag.accounts().values())

    last, since = total(), time.monotonic()
    while time.monotonic() < deadline and time.monotonic() - since < QUIET_S:
        executor.spin_once(timeout_sec=0.02)
        now = total()
        if now != last:
            last, since = now, time.monotonic()
