"""Bring up the rig's node graph in this process (plant + controller [+ forcing, recorder]).

``run_graph`` is what ``maglev up`` (in-process) and ``maglev demo`` call and what the
tests use: it builds the nodes on one private rclpy context with an EventsExecutor,
spins in lock-step until the plant has simulated ``duration_s``, applies scheduled
controller switches through the controller node's ``controller`` parameter (exactly
what ``ros2 param set`` does, minus the service hop) and reports the gap trace.
"""

from __future__ import annotations

import time
from array import array
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.parameter import Parameter
from std_msgs.msg import Empty

from maglev_control.controller_node import ControllerNode
from maglev_plant import process
from maglev_plant.errors import ParameterError
from maglev_plant.graph_contract import FORCE, GAP
from maglev_plant.local_delivery import local_delivery
from maglev_plant.plant_node import PlantNode
from maglev_plant.ros_spin import close_graph, frozen_heap, make_executor, spin_until

IN_PROCESS_PEER_TIMEOUT_S = 1e9
#: After the run, how long the graph waits at most for its DDS subscribers to take the last samples, s.
DRAIN_TIMEOUT_S = 2.0


@dataclass(frozen=True)
class GraphOptions:
    """What to bring up. Units: Hz, s, m."""

    model: str = "ball_inoue"
    params: str = ""
    controller: str = "pd"
    rate_hz: float = 1000.0
    mode: str = "lockstep"
    duration_s: float = 1.0
    initial_gap_offset_m: float = 0.0
    controller_settings: Mapping[str, float | str] = field(default_factory=dict)  # read only
    #: More parameters of the plant node by name (a fixture, a series resistor, measurement noise:
    #: ``gap_noise_m``, ``current_noise_a``, ``noise_seed``), each of the parameter's own type (a float
    #: parameter takes 0.0, not 0); the node refuses an unknown one.
    plant_settings: Mapping[str, float | int | str | bool] = field(default_factory=dict)
    publish_state: bool = True
    state_decimation: int = 1  # plant_state and /clock on every N-th sample
    record_gaps: bool = True
    #: The controller takes gap and coil_current from the plant's publishers in this process
    #: (ControllerNode.take_inputs_in_process), and a realtime plant its coil_command from the
    #: controller's (PlantNode.take_commands_in_process); False: through DDS, as from another process.
    local_inputs: bool = True

    def __post_init__(self) -> None:
        if self.mode not in ("lockstep", "realtime"):
            raise ParameterError("mode", f"must be 'lockstep' or 'realtime', not {self.mode!r}")
        if not (np.isfinite(self.duration_s) and self.duration_s > 0):
            raise ParameterError("duration_s", "must be a positive finite number of seconds")
        if not (np.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ParameterError("rate_hz", "must be a positive finite number of samples per second")


@dataclass(frozen=True)
class Switch:
    """Set the controller parameter to ``law`` once the plant has reached ``at_time_s``."""

    at_time_s: float
    law: str


@dataclass
class GraphRun:
    """What happened: the measured gaps per sample, switches applied, wall time.

    ``gaps_m`` (N, n_channels) every sensor; ``gap_m`` (N,) the first (the ball's only) sensor.
    ``fault``: why the plant stopped early ('' if it did not: a peer timeout, a second plant);
    ``stopped``: a SIGINT / SIGTERM ended the run; ``realtime``: the plant's realtime accounting
    (:class:`maglev_plant.realtime.RealtimeReport` as a dict; None in lock-step).
    """

    sample_index: np.ndarray
    gaps_m: np.ndarray
    switches: list[tuple[int, str, bool, str]]
    wall_s: float
    samples: int
    faulted: bool
    events: list[str]
    fault: str = ""
    stopped: bool = False
    realtime: dict | None = None

    @property
    def gap_m(self) -> np.ndarray:
        return self.gaps_m[:, 0] if self.gaps_m.size else np.zeros(0)

    @property
    def steps_per_s(self) -> float:
        return self.samples / self.wall_s if self.wall_s > 0 else float("nan")


class _GapTrace:
    """Records the gap samples the plant of this process publishes: the bytes every subscriber gets,
    taken in-process (:mod:`maglev_plant.local_delivery`) rather than through DDS, where they were
    an executor callback a sample that the rig itself does not need. Kept in typed arrays, not
    lists of tuples: no object a sample for the garbage collector to walk."""

    def __init__(self, node: rclpy.node.Node) -> None:
        self.index = array("q")
        self.gap = array("d")  # every channel of a sample, one sample after the other
        self.n_channels = 0
        local_delivery(node.context).listen(node.resolve_topic_name(GAP.name), self._on_gap)

    def _on_gap(self, data: bytes) -> None:
        msg = GAP.wire.decode(data)
        if self.index and msg.sample_index <= self.index[-1]:
            return  # a lock-step re-send of the same sample
        self.index.append(msg.sample_index)
        self.gap.extend(msg.gap_m)
        self.n_channels = len(msg.gap_m)

    def gaps_m(self) -> np.ndarray:
        """(samples, channels) gaps, m."""
        if not self.index:
            return np.zeros((0, 1))
        return np.frombuffer(self.gap, dtype=float).reshape(len(self.index), self.n_channels).copy()


class _Drain:
    """Spins the executor until what the graph published before now has been taken by this process's
    DDS subscribers (an extra node's probe, a recorder told not to take messages in-process).

    A marker goes out on a hidden topic after the last sample; DDS delivers to a reader in the same
    process inside the writer's call, and the EventsExecutor runs what arrived in arrival order, so
    once the marker is heard every message queued before it has been handled. (The graph's own gap
    trace takes its samples in-process and needs no draining.)
    """

    TOPIC = "_maglev_graph_drain"  # (a name starting with "_" is hidden: recorders and listings skip it)

    def __init__(self, node: rclpy.node.Node) -> None:
        self._heard = 0
        self._pub = node.create_publisher(Empty, self.TOPIC, 1)
        self._sub = node.create_subscription(Empty, self.TOPIC, self._on_marker, 1)

    def _on_marker(self, _msg: Empty) -> None:
        self._heard += 1

    def __call__(self, executor: Executor, timeout_s: float) -> bool:
        """Publish a marker and spin until it is heard (False if ``timeout_s`` ran out first)."""
        deadline = time.monotonic() + timeout_s
        if not spin_until(executor, lambda: self._pub.get_subscription_count() > 0, timeout_s=timeout_s,
                          until_stop=False):
            return False
        heard = self._heard
        self._pub.publish(Empty())
        return spin_until(executor, lambda: self._heard > heard, timeout_s=max(0.0, deadline - time.monotonic()),
                          until_stop=False)


def build_rig(options: GraphOptions, context: Context, *, wait_for_force: bool,
              duration_s: float | None = None) -> tuple[PlantNode, ControllerNode]:
    """The plant and controller nodes of ``options`` on ``context`` (not yet spinning).

    ``duration_s`` overrides ``options.duration_s`` for the plant (0: run until stopped).
    """
    plant = PlantNode(
        context=context,
        parameter_overrides=[
            Parameter("model", value=options.model),
            Parameter("params", value=options.params),
            Parameter("rate_hz", value=float(options.rate_hz)),
            Parameter("mode", value=options.mode),
            Parameter("duration_s", value=float(options.duration_s if duration_s is None else duration_s)),
            Parameter("initial_gap_offset_m", value=float(options.initial_gap_offset_m)),
            Parameter("publish_state", value=options.publish_state),
            Parameter("state_decimation", value=int(options.state_decimation)),
            Parameter("wait_for_force", value=wait_for_force),
            # Peers in this process cannot die apart from it, and an experiment node here may hold
            # the lock-step plant between goals on purpose: no peer timeout.
            Parameter("peer_timeout_s", value=IN_PROCESS_PEER_TIMEOUT_S),
            *[Parameter(k, value=v) for k, v in options.plant_settings.items()],
        ],
    )
    unknown = sorted(k for k in options.plant_settings if not plant.has_parameter(k))
    if unknown:
        plant.destroy_node()
        raise ParameterError("plant_settings", f"{unknown[0]} is not a parameter of the plant node")
    controller = ControllerNode(
        context=context,
        parameter_overrides=[
            Parameter("model", value=options.model),
            Parameter("params", value=options.params),
            Parameter("rate_hz", value=float(options.rate_hz)),
            Parameter("controller", value=options.controller),
            *[Parameter(k, value=v if isinstance(v, str | bool) else float(v))
              for k, v in options.controller_settings.items()],
        ],
    )
    if options.local_inputs:
        controller.take_inputs_in_process()
        if options.mode == "realtime":  # (lock-step: the plant's next sample would nest in the call)
            plant.take_commands_in_process()
    return plant, controller


def _publishes_force(nodes: Sequence[rclpy.node.Node]) -> bool:
    return any(pub.topic_name == node.resolve_topic_name(FORCE.name) for node in nodes for pub in node.publishers)


def run_graph(
    options: GraphOptions,
    *,
    switches: Sequence[Switch] = (),
    extra_nodes: Callable[[Context], Sequence[rclpy.node.Node]] | None = None,
    domain_id: int | None = None,
    on_progress: Callable[[float, float], None] | None = None,
    wait_for_force: bool | None = None,
) -> GraphRun:
    """Run plant + controller in lock-step (or real time) for ``options.duration_s`` of plant time.

    ``extra_nodes(context)``: more nodes of the run (a forcing node, a view); ``wait_for_force``:
    the plant waits for each sample's force (default: when one of the extra nodes publishes
    ``force``; a view or a recorder does not, and a graph of those alone would wait for ever).

    A SIGINT / SIGTERM (with :mod:`maglev_plant.process` installed) ends the run early and cleanly:
    the result then has ``stopped`` set and holds what ran.
    """
    with process.flag_only() as stop:
        run = _run_graph(options, switches, extra_nodes, domain_id, on_progress, wait_for_force)
        if stop is not None and stop.requested:
            run.stopped = True
        return run


def _run_graph(
    options: GraphOptions,
    switches: Sequence[Switch],
    extra_nodes: Callable[[Context], Sequence[rclpy.node.Node]] | None,
    domain_id: int | None,
    on_progress: Callable[[float, float], None] | None,
    wait_for_force: bool | None,
) -> GraphRun:
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        plant, controller = build_rig(options, context, wait_for_force=wait_for_force is not False)
        nodes: list[rclpy.node.Node] = [plant, controller]
        trace = _GapTrace(controller) if options.record_gaps else None
        drain = _Drain(controller)
        if extra_nodes is not None:
            nodes.extend(extra_nodes(context))
        if wait_for_force is None and not _publishes_force(nodes[2:]):  # (before the first sample is taken)
            plant.set_parameters([Parameter("wait_for_force", value=False)])
        executor = make_executor(context)
        for node in nodes:
            executor.add_node(node)
        pending = sorted(switches, key=lambda s: s.at_time_s)
        applied: list[tuple[int, str, bool, str]] = []
        events: list[str] = []
        dt = plant.sim.dt_s

        def after_sample(index: int) -> None:
            # In the plant's callback, right after sample `index` went out: a switch lands before the
            # controller sees that sample, as a `ros2 param set` between the two callbacks would.
            while pending and index * dt >= pending[0].at_time_s:
                sw = pending.pop(0)
                result = controller.set_parameters([Parameter("controller", value=sw.law)])[0]
                applied.append((index, sw.law, result.successful, result.reason))
            if on_progress is not None:
                on_progress(index * dt, options.duration_s)

        if pending or on_progress is not None:
            plant.on_sample = after_sample
            after_sample(plant.sim.index)  # a switch at t = 0 and the first progress line
        started = time.perf_counter()
        with frozen_heap():
            spin_until(executor, lambda: plant.finished, timeout_s=None, wake=plant.finished_future)
        end = time.perf_counter()
        plant.stop_sampling()  # (realtime: its thread may be publishing the last sample)
        drain(executor, timeout_s=DRAIN_TIMEOUT_S)  # the extra nodes take the last samples
        realtime = plant.realtime_report()
        events = [str(e) for e in controller.log_lines]
        close_graph(executor, nodes)
        idx = np.frombuffer(trace.index, dtype=np.int64).copy() if trace else np.zeros(0, dtype=np.int64)
        gap = trace.gaps_m() if trace else np.zeros((0, 1))
        return GraphRun(idx, gap, applied, end - started, plant.sim.index, plant.faulted, events,
                        fault=plant.fault_detail, realtime=realtime)
    finally:
        context.try_shutdown()
