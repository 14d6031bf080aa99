"""The ROS-free state machine of one experiment: from armed to its outcome, sample by sample.

The experiment node owns the ROS side (topics, the action's goal handle, parameter clients, timers)
and forwards every input here: a new gap sample (:meth:`ExperimentSession.on_sample`), a plant
event (:meth:`~ExperimentSession.on_event`), the controller's answer to a set-point change
(:meth:`~ExperimentSession.on_setpoint_answer`), a cancel request. Each call returns what the node
must do (publish these dwell reports, hold this sample's force until the set point is taken, end
with this outcome); the node does it and decides nothing itself. So every rule of a run (when it
starts, which events abort it, what a rejected set point does, what the summary says) is tested
without a ROS graph.

States: *armed* (no sample seen; :attr:`run` is ``None`` for a goal until its first sample),
*running* (:attr:`running`), *ended* (:attr:`outcome` set; nothing changes any more).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from maglev_experiments.errors import ExperimentStateError
from maglev_experiments.protocols import Protocol
from maglev_experiments.protocols.experiment_run import ExperimentRun, StepReport

if TYPE_CHECKING:  # the rig record is read by the node (over ROS); the session only reads its fields
    from maglev_experiments.rig.info import RigInfo

#: Event details kept in the summary (the counts are complete).
MAX_EVENT_DETAILS = 20


@dataclass(frozen=True)
class SampleOutcome:
    """What the node does with one gap sample.

    ``reports``: dwells finished by this sample (publish them first). ``started``: the sample is the
    run's first (publish the start record). ``ended``: ``(outcome, message)`` when the run ended at
    this sample (answer the sample as idle). Otherwise the sample is answered with ``force_n`` and
    ``offset``, unless ``setpoint_gap_m`` is set: then that force is held until the controller has
    taken the new set point (:meth:`ExperimentSession.on_setpoint_answer`).
    """

    reports: tuple[StepReport, ...] = ()
    started: bool = False
    ended: tuple[str, str] | None = None
    force_n: float = 0.0
    offset: tuple[float, ...] = ()
    setpoint_gap_m: float | None = None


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
        A run made by the caller (then ``rig`` may be ``None``).
    """

    protocol: Protocol
    rig: RigInfo | None = None
    run: ExperimentRun | None = None
    setpoints: list[tuple[int, float]] = field(default_factory=list)
    applied: list[dict[str, Any]] = field(default_factory=list)
    events: dict[str, int] = field(default_factory=dict)
    event_details: list[str] = field(default_factory=list)
    cancel_requested: bool = False
    started_s: float | None = None  # wall clock at the first sample
    outcome: tuple[str, str] | None = None

    def __post_init__(self) -> None:
        if self.rig is None and self.run is None:
            raise ExperimentStateError("an experiment needs the rig it runs on or a run made for it")

    @property
    def running(self) -> bool:
        """True from the first sample until the outcome."""
        return self.run is not None and self.outcome is None

    @property
    def needs_commands(self) -> bool:
        """True while set-point changes are pending (the node then watches ``coil_command``)."""
        return bool(self.setpoints) and self.outcome is None

    def _begin(self, index: int) -> ExperimentRun:
        rig = self.rig
        assert rig is not None  # __post_init__: without a run there is a rig
        run = ExperimentRun(self.protocol, rate_hz=rig.rate_hz, start_index=index,
                            reference_gap_m=rig.setpoint_gap_m, n_actuators=rig.n_actuators)
        self.run = run
        # a change due at the first sample is applied at the next: the first was already sent
        self.setpoints = [(max(k, index + 1), g) for k, g in run.setpoints]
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
        if self.setpoints and self.setpoints[0][0] <= index + 1:
            return SampleOutcome(reports, started, None, force_n, offset, self.setpoints[0][1])
        return SampleOutcome(reports, started, None, force_n, offset)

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

    def on_setpoint_answer(self, sample_index: int, setpoint_gap_m: float, accepted: bool | None,
                           reason: str) -> tuple[str, str] | None:
        """The controller's answer (``None``: none came) to the change first used at ``sample_index``;
        a refusal ends the run (its outcome is returned: then answer the held sample with no force)."""
        if self.setpoints:
            self.setpoints.pop(0)
        self.applied.append({"sample_index": sample_index, "setpoint_gap_m": setpoint_gap_m,
                             "accepted": bool(accepted), "reason": reason})
        if accepted:
            return None
        why = "no answer" if accepted is None else reason
        return self.end("aborted", f"controller rejected setpoint_gap_m = {setpoint_gap_m} m: {why}")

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
        return json.loads(self.rig.metadata(self.protocol.name, self.run.metadata_params(), goal_id=goal_id).to_json())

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
            setpoint_changes=self.applied,
            wall_s=None if self.started_s is None else wall_now_s - self.started_s,
        )
        return record
