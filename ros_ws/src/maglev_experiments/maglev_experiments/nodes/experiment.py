"""The experiment node: serves the ``run_experiment`` action over the protocol cores.

Topics (relative names):
  subscribes ``gap`` (raw), ``plant_events``, and ``coil_command`` (raw) while a controller
  parameter change is to come (in its own process it also hears the controller's commands from
  their publisher, :mod:`maglev_plant.local_delivery`, all the time: a call a sample); publishes
  ``force`` (ExternalForce: one per gap sample, so a lock-step plant with ``wait_for_force`` sees
  deterministic forcing), ``experiment/info`` (std_msgs/String, JSON:
  ``{"event": "start", "metadata": ...}`` / ``"end"`` / ``"rejected"``) and
  ``experiment/sweep_step`` (std_msgs/String, JSON of a :class:`~.experiment_run.StepReport`,
  one per finished dwell, as it finishes).
Action ``run_experiment`` (maglev_interfaces/action/RunExperiment); service
``validate_experiment`` (ValidateExperiment: the goal's validation with the bad field named).

Every rule of a run lives in the ROS-free :class:`~.experiment_session.ExperimentSession`: per gap
sample the node makes one call on it (``on_sample``) and does what it answers (publish the dwell
reports and the forcing, hold the sample for parameter changes, end the goal); plant events,
the nodes' answers and cancel requests are forwarded the same way. When idle the node answers
with zero force (or, with ``hold_when_idle``, holds the lock-step plant until a goal starts).
A protocol's parameter changes (a set point, a law, a fixture, a series resistor) go through the
plant's or the controller's parameter service (the nodes the rig query found), one
``set_parameters_atomically`` call per node and held sample, timed so each acts on the held input
of its scheduled sample: the node holds back the force of the sample the session names (for a controller
change the sample before, once the controller has answered it; for a plant change the sample
itself) until the call is answered (the rule: :mod:`~maglev_experiments.protocols.experiment_session`).
A call unanswered for ``CALL_TIMEOUT_S`` counts as refused. A CONTACT, DROP, PEER_TIMEOUT or
SECOND_PLANT on ``plant_events`` aborts the goal, and so does a plant silent for ``peer_timeout_s``
during a goal or a second plant claiming the rig (``rig_claim``).
At a goal's start the node reads the rig from the plant's and controller's parameters
(:mod:`maglev_experiments.rig.info`) and, in lock-step, switches the plant's ``wait_for_force`` on for the run.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from maglev_interfaces.action import RunExperiment
from maglev_interfaces.msg import PlantEvent
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from std_msgs.msg import String

from maglev_experiments.errors import ExperimentStateError
from maglev_experiments.nodes.goal_server import GoalServer
from maglev_experiments.protocols import Protocol, ProtocolError
from maglev_experiments.protocols.experiment_run import ExperimentRun, StepReport
from maglev_experiments.protocols.experiment_session import ChangeBatch, ExperimentSession
from maglev_experiments.rig.info import CALL_TIMEOUT_S
from maglev_plant.graph_contract import (
    COIL_COMMAND,
    EXPERIMENT_INFO,
    EXPERIMENT_SWEEP_STEP,
    FORCE,
    GAP,
    PLANT_EVENTS,
    Unpublished,
    publisher,
    subscription,
)
from maglev_plant.local_delivery import local_delivery
from maglev_plant.rig_claim import Claim
from maglev_plant.rig_claim_ros import ClaimWatcher
from maglev_plant.ros_spin import run_node_process
from maglev_plant.steady_timer import steady_timer
from maglev_plant.wire_index import sample_index_of

if TYPE_CHECKING:
    from rclpy.timer import Timer

#: The experiment node's own queues: deeper than the publishers' history, so a busy goal server
#: drops nothing; events volatile (a goal cares about events from its start on).
GAP_QOS = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
EVENTS_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
FAULT_KINDS = {
    PlantEvent.CONTACT: "CONTACT",
    PlantEvent.DROP: "DROP",
    PlantEvent.PEER_TIMEOUT: "PEER_TIMEOUT",
    PlantEvent.SECOND_PLANT: "SECOND_PLANT",
}
EVENT_NAMES = {
    **FAULT_KINDS,
    PlantEvent.SATURATION: "SATURATION",
    PlantEvent.RECOVERED: "RECOVERED",
    PlantEvent.REJECTED_INPUT: "REJECTED_INPUT",
    PlantEvent.PEER_RETURNED: "PEER_RETURNED",
    PlantEvent.BEHIND_SCHEDULE: "BEHIND_SCHEDULE",
    # A fixture (force_law, coil_sine) holding the body and letting it go: the experiment, not a fault.
    PlantEvent.FIXTURE_HELD: "FIXTURE_HELD",
    PlantEvent.FIXTURE_RELEASED: "FIXTURE_RELEASED",
}
#: How often a running goal checks that the plant is still heard, s.
WATCH_PERIOD_S = 0.25


@dataclass
class _Held:
    """A sample's force held back while parameter changes are made (``batches``, sent in order)."""

    header: Any
    index: int
    force_n: float
    offset: tuple[float, ...]
    batches: list[ChangeBatch]
    sent: ChangeBatch | None = None  # the batch whose call is out
    sent_s: float = 0.0  # when it went out (monotonic), s


@dataclass
class _Active:
    """The experiment in progress: its ROS-free session and what the node holds for it."""

    session: ExperimentSession
    outcome: Future
    goal_handle: Any = None


class ExperimentNode(Node):
    """ROS adapter: gap samples in, ``ExperimentRun`` forcing out; goals through the action."""

    def __init__(self, *, node_name: str = "maglev_experiment", **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        d = self._declare
        self.plant_node = d("plant_node", "maglev_plant", "Plant node whose parameters describe the rig")
        self.controller_node = d("controller_node", "maglev_controller", "Controller node (law, set point)")
        self.hold_when_idle = d(
            "hold_when_idle", False, "Do not answer gap samples while no goal runs (holds a lock-step plant)"
        )
        self.feedback_period_s = d("feedback_period_s", 0.1, "Time between action feedback messages, s (plant "
                                   "time with use_sim_time, else wall time)")
        self.rig_timeout_s = d("rig_timeout_s", 10.0, "Wait this long for the plant/controller services, s")
        self.channel = d("channel", 0, "Gap sensor whose sample drives the analysis (0 = first)")
        self.peer_timeout_s = d("peer_timeout_s", 3.0, "A running goal aborts when the plant is silent this long, s")
        self.unpublished = Unpublished(self)
        self.pub_force = publisher(self, FORCE)
        self.pub_info = publisher(self, EXPERIMENT_INFO)
        self.pub_step = publisher(self, EXPERIMENT_SWEEP_STEP)
        # Deep queue: a free-running plant in another process must not make the idle node skip samples.
        subscription(self, GAP, self._on_gap, GAP_QOS, raw=True)
        subscription(self, PLANT_EVENTS, self._on_event, EVENTS_QOS)
        self.param_clients: dict[str, AsyncParameterClient] = {}
        self._active: _Active | None = None
        self.busy = False  # from goal acceptance (or start()) to the end of the experiment
        self._held: _Held | None = None
        self._idle_gap: Any = None  # the held-back sample while idle with hold_when_idle
        self._last_index = -1
        self._last_msg: bytes | None = None
        self._last_command_index = -1
        self._command_sub = None
        # In this process the controller's commands come from its publisher as well (a call a sample,
        # not a DDS delivery): the command of the sample a goal starts at went out before the goal did.
        self._command_topic = self.resolve_topic_name(COIL_COMMAND.name)
        local_delivery(self.context).listen(self._command_topic, self._note_command)
        self._feedback_timer: Timer | None = None
        self.last_summary: dict[str, Any] | None = None
        self.goals = GoalServer(self)
        self._last_gap_s = time.monotonic()
        self.claims = ClaimWatcher(self, self._on_second_plant)
        steady_timer(self, WATCH_PERIOD_S, self._watch_plant)  # (a liveness check: never on /clock)

    def _declare(self, name: str, default: Any, description: str) -> Any:
        return self.declare_parameter(name, default, ParameterDescriptor(description=description)).value

    # -- starting ---------------------------------------------------------------------------------
    def start(
        self,
        protocol: Protocol,
        *,
        rate_hz: float,
        n_actuators: int = 1,
        start_index: int | None = None,
        reference_gap_m: float | None = None,
    ) -> Future:
        """Run ``protocol`` without the action (protocol time 0 at ``start_index``, default: the next sample).

        Returns the future of the ``(outcome, message)`` pair. Parameter changes need the action path
        (they go to the nodes found by the rig query) and are refused here.
        """
        if protocol.parameter_changes():
            raise ProtocolError("protocol", "parameter changes need a goal through the run_experiment action")
        if self.busy:
            raise ExperimentStateError("an experiment is already running on this node")
        first = self._last_index + 1 if start_index is None else start_index
        run = ExperimentRun(
            protocol,
            rate_hz=rate_hz,
            start_index=first,
            reference_gap_m=reference_gap_m,
            n_actuators=n_actuators,
        )
        return self.arm(ExperimentSession(protocol, run=run), None).outcome

    def arm(self, session: ExperimentSession, goal_handle: Any) -> _Active:
        """Make ``session`` the experiment, started at the next (or the held) gap sample.

        The returned record's ``outcome`` future completes with ``(outcome, message)``.
        """
        self._active = _Active(session, Future(), goal_handle)
        self._last_gap_s = time.monotonic()
        self.busy = True
        if self.feedback_period_s > 0 and goal_handle is not None:
            self._feedback_timer = self.create_timer(self.feedback_period_s, self._publish_feedback)
        if self._idle_gap is not None:  # a held plant: this sample is the experiment's first
            data, self._idle_gap = self._idle_gap, None
            self._on_gap(data)
        return self._active

    # -- per sample -------------------------------------------------------------------------------
    def _on_gap(self, data: bytes) -> None:
        gap = GAP.wire.decode(data)
        self._last_gap_s = time.monotonic()
        k = gap.sample_index
        if k <= self._last_index:
            if k == self._last_index and self._held is None and self._last_msg is not None:
                self.unpublished.publish(self.pub_force, self._last_msg)  # the plant re-sent a stalled sample
            return
        active = self._active
        if active is None:
            if self.hold_when_idle:
                self._idle_gap = data
            else:
                self._answer(gap.header, k, 0.0, ())
            return
        session = active.session
        stamp = gap.header.stamp
        step = session.on_sample(k, stamp.sec * 1_000_000_000 + stamp.nanosec, gap.gap_m[self.channel],
                                 time.perf_counter())
        if session.needs_commands and self._command_sub is None:
            self._command_sub = subscription(self, COIL_COMMAND, self._on_command, raw=True)
        for report in step.reports:
            self._publish_step(report)
        if step.started:
            self._publish_info("start")
        if step.ended is not None:
            self._finish(*step.ended)
            self._on_gap(data)  # ended at this sample: answer it as idle
            return
        if step.changes:
            if self._held is None:
                self._held = _Held(gap.header, k, step.force_n, step.offset, list(step.changes))
                self._last_index = k
                self._send_changes()
                return
            self._held.batches.extend(step.changes)  # realtime: the plant went on meanwhile
        self._answer(gap.header, k, step.force_n, step.offset)

    def _answer(self, header: Any, index: int, force_n: float, offset: tuple[float, ...]) -> None:
        out = FORCE.wire.encode_values((header, index, force_n, offset))
        self._last_index, self._last_msg = index, out
        self.unpublished.publish(self.pub_force, out)

    # -- parameter changes ------------------------------------------------------------------------
    def _note_command(self, data: bytes) -> None:
        """A command from the controller's publisher in this process (inside its publishing call, on a
        realtime plant's thread too): noted only; the DDS subscription's callback acts on it."""
        self._last_command_index = max(self._last_command_index, sample_index_of(data))

    def _on_command(self, data: bytes) -> None:
        self._note_command(data)
        if self._held is not None and self._held.sent is None:
            self._send_changes()

    def _send_changes(self) -> None:
        """Send the held sample's next batch, or release the sample once none is left."""
        held, active = self._held, self._active
        if held is None or held.sent is not None:
            return
        if active is None or not held.batches:
            self._release(held)
            return
        batch = held.batches[0]
        if batch.needs_command and self._last_command_index < held.index:
            return  # wait until the controller has answered this sample with the old values
        rig = active.session.rig
        assert rig is not None  # parameter changes come only with a goal, which read the rig
        held.sent, held.sent_s = batch, time.monotonic()
        future = self.param_clients[rig.node_of(batch.node)].set_parameters_atomically(
            [Parameter(c.name, value=c.value) for c in batch.changes])
        future.add_done_callback(lambda f: self._on_changes_done(held, batch, f))

    def _on_changes_done(self, held: _Held, batch: ChangeBatch, future: Future | None) -> None:
        """``batch``'s answer (``future`` ``None``: it timed out); a late answer is dropped."""
        active = self._active
        if self._held is not held or held.sent is not batch or active is None:
            return
        response = None if future is None else future.result()
        result = None if response is None else (bool(response.result.successful), str(response.result.reason))
        held.sent = None
        held.batches.pop(0)
        ended = active.session.on_change_answer(batch, result)
        if ended is not None:
            self._finish(*ended)  # (releases the held sample with no force)
            return
        self._send_changes()

    def _release(self, held: _Held) -> None:
        self._held = None
        if held.index >= self._last_index:  # (realtime: unless a later sample was answered meanwhile)
            force = (held.force_n, held.offset) if self._active is not None else (0.0, ())
            self._answer(held.header, held.index, *force)

    # -- events, cancel, feedback -----------------------------------------------------------------
    def _on_event(self, msg: PlantEvent) -> None:
        if self._active is None:
            return
        name = EVENT_NAMES.get(msg.kind, str(msg.kind))
        ended = self._active.session.on_event(name, msg.sample_index, msg.detail, fault=msg.kind in FAULT_KINDS)
        if ended is not None:
            self._finish(*ended)

    def _on_second_plant(self, keeper: Claim, intruder: Claim) -> None:
        text = f"two plants claim this rig: {keeper.describe()} and {intruder.describe()}"
        self.get_logger().error(text)
        if self._active is not None:
            self._finish("aborted", f"{text}; the samples may be mixed")

    def _watch_plant(self) -> None:
        active = self._active
        if active is None or not active.session.running:
            return
        held = self._held
        if held is not None and held.sent is not None and time.monotonic() - held.sent_s > CALL_TIMEOUT_S:
            self._on_changes_done(held, held.sent, None)  # a node that died never answers
            return
        silent_s = time.monotonic() - self._last_gap_s
        if silent_s >= self.peer_timeout_s:
            text = (f"no gap sample from the plant for {silent_s:.1f} s (peer_timeout_s = {self.peer_timeout_s:g} s) "
                    f"after sample {self._last_index}: the plant or the controller stopped")
            self.get_logger().error(text)
            self._finish("aborted", text)

    def request_cancel(self, goal_handle: Any) -> None:
        """Stop the experiment of ``goal_handle`` at the next sample (zero force from then on)."""
        if self._active is not None and self._active.goal_handle is goal_handle:
            self._active.session.request_cancel()

    def _publish_feedback(self) -> None:
        active = self._active
        if active is None or active.session.run is None or active.goal_handle is None:
            return
        run = active.session.run
        active.goal_handle.publish_feedback(
            RunExperiment.Feedback(
                progress=run.progress,
                time_s=run.time_s,
                freq_hz=run.freq_hz,
                amplitude_m=run.amplitude_m,
                sweep_step=run.sweep_step,
                phase=run.phase,
            )
        )

    def _publish_step(self, report: StepReport) -> None:
        self.pub_step.publish(String(data=json.dumps(report.to_dict())))

    def _publish_info(self, event: str, **fields: Any) -> None:
        active = self._active
        record: dict[str, Any] = {"event": event, **fields}
        if active is not None:
            goal = "" if active.goal_handle is None else bytes(active.goal_handle.goal_id.uuid).hex()
            meta = active.session.metadata(goal)
            if meta is not None:
                record["metadata"] = meta
        self.pub_info.publish(String(data=json.dumps(record)))

    # -- finishing --------------------------------------------------------------------------------
    def _finish(self, outcome: str, message: str) -> None:
        active = self._active
        if active is None:
            return
        outcome, message = active.session.end(outcome, message)
        summary = active.session.summary(time.perf_counter())
        self.last_summary = summary
        self._publish_info(
            "end",
            success=outcome == "succeeded",
            message=message,
            outcome=outcome,
            samples=summary.get("samples", 0),
        )
        if self._feedback_timer is not None:
            self._publish_feedback()
            self.destroy_timer(self._feedback_timer)
            self._feedback_timer = None
        if self._command_sub is not None:
            self.destroy_subscription(self._command_sub)
            self._command_sub = None
        self._active = None
        if self._held is not None:  # the plant waits for this sample: answer it with no force
            self._release(self._held)
        if active.goal_handle is None:
            self.busy = False
        if not active.outcome.done():
            active.outcome.set_result((outcome, message))

    def destroy_node(self) -> None:
        topic = getattr(self, "_command_topic", None)  # (None: the constructor failed before it listened)
        if topic is not None:
            local_delivery(self.context).unlisten(topic, self._note_command)
        goals = getattr(self, "goals", None)
        if goals is not None:
            goals.destroy()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run maglev_experiments experiment`` (exit 0 on SIGINT / SIGTERM)."""
    run_node_process("maglev_experiment", lambda: [ExperimentNode()], args=args)


if __name__ == "__main__":
    main()
