"""The ROS-free state machine of one experiment: from armed to its outcome, sample by sample.

The experiment node owns the ROS side (topics, the action's goal handle, parameter clients, timers)
and forwards every input here: a new gap sample (:meth:`ExperimentSession.on_sample`), a plant
event (:meth:`~ExperimentSession.on_event`), a node's answer to a parameter change
(:meth:`~ExperimentSession.on_change_answer`), a cancel request. Each call returns what the node
must do (publish these dwell reports, hold this sample's force while these parameter changes are
made, end with this outcome); the node does it and decides nothing itself. So every rule of a run
(when it starts, when a change is sent, which events abort it, what a rejected change does, what
the summary says) is tested without a ROS graph.

Parameter changes (:meth:`Protocol.parameter_changes`) act on the held input of their sample ``k``
(the interval ``[k dt, (k + 1) dt)``, :class:`~maglev_experiments.protocols.base.ParameterChange`).
The node makes them while it holds back the force of one sample, which stops a lock-step plant
exactly there (:func:`schedule_changes` says which sample):

* a **controller** change for sample ``k`` is sent while the force of sample ``k - 1`` is held,
  once the controller has answered ``k - 1`` (its command went out with the old value): the plant
  cannot publish gap ``k``, from which the controller computes command ``k``, before the force
  of ``k - 1`` is released. A change due at the run's first sample is used from the second: the
  first sample's command went out before the run began.
* a **plant** change for sample ``k`` is sent while the force of sample ``k`` itself is held: the
  plant has published sample ``k`` (its state at ``k dt``, under the old value) and cannot
  integrate from it before that force arrives, so it applies the change at that sample boundary.
  The first sample published under the new value is ``k + 1``.

So a plant change at ``k`` and a controller change at ``k + 1`` share a held sample; the changes of
one node at one sample go in one ``set_parameters_atomically`` call (in the protocol's order:
validated together, all or nothing, as a law and its settings must be), and at one held sample
the plant's call goes first, then the controller's. A refused call (or none answering) ends the
run ``aborted``, naming the node, the parameters and the node's reason. In realtime the plant does
not wait for the force: a change lands at the first sample boundary after the node took it.

States: *armed* (no sample seen; :attr:`run` is ``None`` for a goal until its first sample),
*running* (:attr:`running`), *ended* (:attr:`outcome` set; nothing changes any more).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from maglev_experiments.errors import ExperimentStateError
from maglev_experiments.protocols import Protocol
from maglev_experiments.protocols.base import NODE_ORDER, NodeRole, ParameterChange
from maglev_experiments.protocols.experiment_run import ExperimentRun, StepReport

if TYPE_CHECKING:  # the rig record is read by the node (over ROS); the session only reads its fields
    from maglev_experiments.rig.info import RigInfo

#: Event details kept in the summary (the counts are complete).
MAX_EVENT_DETAILS = 20


@dataclass(frozen=True)
class ChangeBatch:
    """The changes of one node made in one ``set_parameters_atomically`` call while the force of sample
    ``hold_index`` is held; ``index`` is the sample whose held input first has them."""

    node: NodeRole
    hold_index: int
    index: int
    changes: tuple[ParameterChange, ...]

    @property
    def needs_command(self) -> bool:
        """A controller change waits until the controller has answered the held sample (with the old
        values): the node then watches ``coil_command``."""
        return self.node == "controller"


def schedule_changes(changes: Sequence[tuple[int, ParameterChange]], start_index: int) -> list[ChangeBatch]:
    """The ``(sample index, change)`` pairs of a run started at ``start_index`` as the batches the
    node sends, in the order it sends them (by held sample, then plant before controller); see the
    module docstring for the rule."""
    groups: dict[tuple[NodeRole, int], list[ParameterChange]] = {}
    for index, change in changes:
        if change.node == "controller":
            index = max(index, start_index + 1)  # the first sample's command went out before the run
        groups.setdefault((change.node, index), []).append(change)
    batches = [ChangeBatch(node, index - 1 if node == "controller" else index, index, tuple(group))
               for (node, index), group in groups.items()]
    return sorted(batches, key=lambda b: (b.hold_index, NODE_ORDER.index(b.node)))


@dataclass(frozen=True)
class SampleOutcome:
    """What the node does with one gap sample.

    ``reports``: dwells finished by this sample (publish them first). ``started``: the sample is the
    run's first (publish the start record). ``ended``: ``(outcome, message)`` when the run ended at
    this sample (answer the sample as idle). Otherwise the sample is answered with ``force_n`` and
    ``offset``, unless ``changes`` are given: then that force is held until each batch, in order,
    has been answered (:meth:`ExperimentSession.on_change_answer`).
    """

    reports: tuple[StepReport, ...] = ()
    started: bool = False
    ended: tuple[str, str] | None = None
    force_n: float = 0.0
    offset: tuple[float, ...] = ()
    changes: tuple[ChangeBatch, ...] = ()


@dataclass
class ExperimentSession:
    """One experiment: its protocol, the rig it runs on, its run once started, and its record.

    Parameters
    ----------
    protocol : Protocol
        The validated protocol.
    rig : RigInfo or None
        The rig read for a goal; the run is made at the first sample with its rate, set point and
        actuators. ``None`` with ``run`` given (an experiment started without the action).
    run : ExperimentRun or None
        A run made by the caller (then ``rig`` may be ``None``; parameter changes need the rig: its
        node names say where they go).

    Raises
    ------
    ProtocolError
        The rig cannot run the protocol (a frequency at or above its Nyquist rate, a parameter
        change after the end), naming the field: at construction, not at the first sample.
    """

    protocol: Protocol
    rig: RigInfo | None = None
    run: ExperimentRun | None = None
    pending: list[ChangeBatch] = field(default_factory=list)  # not yet handed to the node
    sent: list[ChangeBatch] = field(default_factory=list)  # handed to the node, not yet answered
    applied: list[dict[str, Any]] = field(default_factory=list)
    events: dict[str, int] = field(default_factory=dict)
    event_details: list[str] = field(default_factory=list)
    cancel_requested: bool = False
    started_s: float | None = None  # wall clock at the first sample
    outcome: tuple[str, str] | None = None

    def __post_init__(self) -> None:
        if self.rig is None and self.run is None:
            raise ExperimentStateError("an experiment needs the rig it runs on or a run made for it")
        if self.run is None:  # a protocol the rig cannot run fails here, not at its first sample
            self._make_run(0)
        elif self.run.changes:
            if self.rig is None:
                raise ExperimentStateError("parameter changes need the rig the experiment runs on (a goal)")
            self.pending = schedule_changes(self.run.changes, self.run.start_index)

    @property
    def running(self) -> bool:
        """True from the first sample until the outcome."""
        return self.run is not None and self.outcome is None

    @property
    def needs_commands(self) -> bool:
        """True while controller changes are to come (the node then watches ``coil_command``)."""
        return self.outcome is None and any(b.needs_command for b in (*self.pending, *self.sent))

    def _make_run(self, index: int) -> ExperimentRun:
        rig = self.rig
        assert rig is not None  # __post_init__: without a run there is a rig
        return ExperimentRun(self.protocol, rate_hz=rig.rate_hz, start_index=index,
                             reference_gap_m=rig.setpoint_gap_m, n_actuators=rig.n_actuators)

    def _begin(self, index: int) -> ExperimentRun:
        run = self._make_run(index)
        self.run = run
        self.pending = schedule_changes(run.changes, index)
        return run

    def on_sample(self, index: int, stamp_ns: int, gap_m: float, wall_s: float) -> SampleOutcome:
        """Account for gap sample ``index`` (header stamp ns, gap m, wall clock s); what to answer."""
        if self.outcome is not None:
            return SampleOutcome(ended=self.outcome)
        run = self.run if self.run is not None else self._begin(index)
        reports = tuple(run.observe(index, stamp_ns, gap_m))
        started = index == run.start_index
        if started:
            self.started_s = wall_s
        if self.cancel_requested:
            return SampleOutcome(reports, started, self.end("canceled", "cancelled on request"))
        if run.done:
            return SampleOutcome(reports, started, self.end("succeeded", ""))
        force_n, offset = run.force_values(index)
        due = 0
        while due < len(self.pending) and self.pending[due].hold_index <= index:
            due += 1
        if not due:
            return SampleOutcome(reports, started, None, force_n, offset)
        batches, self.pending = tuple(self.pending[:due]), self.pending[due:]
        self.sent.extend(batches)
        return SampleOutcome(reports, started, None, force_n, offset, batches)

    def on_event(self, name: str, sample_index: int, detail: str, *, fault: bool) -> tuple[str, str] | None:
        """Record plant event ``name`` of ``sample_index``; a fault ends the run (its outcome is returned).

        Events before the run's first sample, or after its outcome, are not the run's and are ignored.
        """
        if not self.running or sample_index < self.run.start_index:  # type: ignore[union-attr]
            return None
        self.events[name] = self.events.get(name, 0) + 1
        if len(self.event_details) < MAX_EVENT_DETAILS:
            self.event_details.append(f"sample {sample_index}: {name}: {detail}")
        if fault:
            return self.end("aborted", f"plant {name} at sample {sample_index}: {detail}")
        return None

    def on_change_answer(self, batch: ChangeBatch, result: tuple[bool, str] | None) -> tuple[str, str] | None:
        """The node's answer to ``batch`` (one atomic call): ``(successful, reason)``, ``None`` when none came.

        Every change is recorded (:meth:`summary`, the bag metadata); a refusal ends the run (its
        outcome is returned: then answer the held sample with no force), naming the node, the
        parameters of the call and the node's reason (which names the one it refused).
        """
        if batch in self.sent:
            self.sent.remove(batch)
        accepted, reason = (False, "no answer") if result is None else (bool(result[0]), str(result[1]))
        for change in batch.changes:
            self.applied.append({"sample_index": batch.index, **change.to_dict(), "accepted": accepted,
                                 "reason": reason})
        if accepted:
            return None
        what = ", ".join(f"{c.name} = {c.value!r}" for c in batch.changes)
        together = " (set together)" if len(batch.changes) > 1 else ""
        return self.end("aborted", f"{batch.node} {self._node_name(batch.node)} rejected {what}{together}: {reason}")

    def _node_name(self, node: NodeRole) -> str:
        return "" if self.rig is None else self.rig.node_of(node)

    def request_cancel(self) -> None:
        """End the run with ``canceled`` at the next sample (zero force from then on)."""
        self.cancel_requested = True

    def end(self, outcome: str, message: str) -> tuple[str, str]:
        """Set the outcome (the first one stays) and return it."""
        if self.outcome is None:
            self.outcome = (outcome, message)
        return self.outcome

    def metadata(self, goal_id: str) -> dict[str, Any] | None:
        """The bag metadata of the run (``None`` before its first sample or without a rig)."""
        if self.run is None or self.rig is None:
            return None
        params = {**self.run.metadata_params(), "parameter_changes": list(self.applied)}
        return json.loads(self.rig.metadata(self.protocol.name, params, goal_id=goal_id).to_json())

    def summary(self, wall_now_s: float) -> dict[str, Any]:
        """JSON-able record of the experiment (the action result's ``summary_json``)."""
        record: dict[str, Any] = (
            self.run.summary() if self.run is not None else {"protocol": self.protocol.describe()})
        outcome, message = self.outcome if self.outcome is not None else ("", "")
        record.update(
            outcome=outcome,
            message=message,
            events=self.events,
            event_details=self.event_details,
            parameter_changes=self.applied,
            wall_s=None if self.started_s is None else wall_now_s - self.started_s,
        )
        return record
