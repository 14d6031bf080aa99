"""The experiment's state machine without a ROS graph: start, forcing, parameter changes (when each is
sent, which sample is held, what a refusal does), faults, cancel, summary."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import pytest

from maglev_experiments.errors import ExperimentStateError
from maglev_experiments.protocols import Excitation, ParameterChange, Protocol, ProtocolError, protocol_from_dict
from maglev_experiments.protocols.experiment_run import ExperimentRun
from maglev_experiments.protocols.experiment_session import MAX_EVENT_DETAILS, ExperimentSession, schedule_changes
from maglev_experiments.rig.info import RigInfo

RATE_HZ = 1000.0
GAP_M = 5e-3


def _rig(n_actuators: int = 1) -> RigInfo:
    return RigInfo("/maglev_plant", "/maglev_controller", "ball_inoue", "inoue2004_theory", "inoue2004_theory",
                   RATE_HZ, "lockstep", True, "pd", GAP_M, n_actuators)


def _feed(session: ExperimentSession, first: int, count: int) -> list:
    """Samples ``first ..`` at ``RATE_HZ`` (stamps from 0) with the gap at its set point."""
    return [session.on_sample(k, round(k * 1e9 / RATE_HZ), GAP_M, 10.0 + k / RATE_HZ)
            for k in range(first, first + count)]


def test_a_goal_starts_at_its_first_sample_and_forces_as_the_run_does() -> None:
    protocol = protocol_from_dict("impulse", {"impulse": 0.002, "pulse_s": 0.002, "at_s": 0.01, "duration_s": 0.05})
    session = ExperimentSession(protocol, rig=_rig())
    assert session.run is None and not session.running
    steps = _feed(session, 40, 51)
    assert steps[0].started and not any(s.started for s in steps[1:])
    assert session.run is not None and session.run.start_index == 40
    reference = ExperimentRun(protocol, rate_hz=RATE_HZ, start_index=40, reference_gap_m=GAP_M)
    assert [s.force_n for s in steps[:50]] == [reference.force_values(k)[0] for k in range(40, 90)]
    assert sum(s.force_n for s in steps[:50]) * (1 / RATE_HZ) == pytest.approx(0.002)  # the impulse, N s
    assert [s.ended for s in steps[:50]] == [None] * 50
    assert steps[50].ended == ("succeeded", "")  # the sample after the last forced one
    assert _feed(session, 91, 1)[0].ended == ("succeeded", "")  # ended stays ended


def test_set_point_change_holds_the_sample_before_and_a_refusal_aborts_with_the_reason() -> None:
    protocol = protocol_from_dict("setpoint", {"setpoint_gaps_m": [4.5e-3, 4e-3], "change_times_s": [0.01, 0.02],
                                               "duration_s": 0.05})
    session = ExperimentSession(protocol, rig=_rig())
    steps = _feed(session, 0, 10)
    assert session.needs_commands
    # the sample before it is first used: command 10 is computed from gap 10, which follows force 9
    assert [s.changes for s in steps[:9]] == [()] * 9
    (batch,) = steps[9].changes
    assert (batch.node, batch.hold_index, batch.index, batch.needs_command) == ("controller", 9, 10, True)
    assert batch.changes == (ParameterChange(0.01, "controller", "setpoint_gap_m", 4.5e-3),)
    assert steps[9].force_n == 0.0 and steps[9].ended is None  # the force the node holds
    assert session.on_change_answer(batch, (True, "")) is None
    steps = _feed(session, 10, 10)
    (batch,) = steps[-1].changes
    assert batch.index == 20
    ended = session.on_change_answer(batch, (False, "setpoint_gap_m: 0.004 m is outside the range"))
    assert ended == ("aborted", "controller /maglev_controller rejected setpoint_gap_m = 0.004: setpoint_gap_m: "
                                "0.004 m is outside the range")
    assert not session.running and not session.needs_commands
    records = session.summary(11.0)["parameter_changes"]
    assert [(c["sample_index"], c["name"], c["value"], c["accepted"]) for c in records] == [
        (10, "setpoint_gap_m", 4.5e-3, True), (20, "setpoint_gap_m", 4e-3, False)]
    assert session.on_change_answer(batch, None)[0] == "aborted"  # the first outcome stays


def test_no_answer_to_a_set_point_change_aborts() -> None:
    protocol = protocol_from_dict("setpoint", {"setpoint_gaps_m": [4.5e-3], "change_times_s": [0.0],
                                               "duration_s": 0.02})
    session = ExperimentSession(protocol, rig=_rig())
    (batch,) = _feed(session, 7, 1)[0].changes
    # due at protocol time 0: used from the next sample on (the first's command went out before the run)
    assert (batch.hold_index, batch.index) == (7, 8)
    assert session.on_change_answer(batch, None) == (
        "aborted", "controller /maglev_controller rejected setpoint_gap_m = 0.0045: no answer")


@dataclass(frozen=True)
class _Changes(Protocol):
    """No excitation, the given parameter changes."""

    name: ClassVar[str] = "changes"
    changes: tuple[ParameterChange, ...] = ()
    duration_s: float = 0.05

    @property
    def total_duration_s(self) -> float:
        return self.duration_s

    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        return Excitation(actuator_offset=1.0)

    def parameter_changes(self) -> list[ParameterChange]:
        return list(self.changes)


FIXTURE = ParameterChange(0.0, "plant", "fixture_gap_m", 3e-3)
OPEN_LOOP = ParameterChange(0.0, "controller", "controller", "open_loop")
RESISTOR = ParameterChange(0.01, "plant", "series_resistor_ohm", 1.3)
CLAMP = ParameterChange(0.01, "plant", "fixture_travel_m", 0.0)
SETPOINT = ParameterChange(0.011, "controller", "setpoint_gap_m", 5e-3)


def test_plant_changes_hold_their_own_sample_and_go_before_the_controllers() -> None:
    # At 1 kHz from sample 40: the plant's changes at 0 s and 0.01 s act from samples 40 and 50, so the
    # node holds the force of 40 and 50; the controller's at 0 s is used from 41 (the first command went
    # out before the run) and the one at 0.011 s from 51: both are sent while 40 and 50 are held, after
    # the plant's. Changes of one node at one sample go in one call, in the protocol's order.
    session = ExperimentSession(_Changes((FIXTURE, OPEN_LOOP, RESISTOR, CLAMP, SETPOINT)), rig=_rig())
    steps = _feed(session, 40, 20)
    held = {k: s.changes for k, s in zip(range(40, 60), steps, strict=True) if s.changes}
    assert sorted(held) == [40, 50]
    assert [(b.node, b.hold_index, b.index, b.changes) for b in held[40]] == [
        ("plant", 40, 40, (FIXTURE,)), ("controller", 40, 41, (OPEN_LOOP,))]
    assert [(b.node, b.index, b.changes) for b in held[50]] == [
        ("plant", 50, (RESISTOR, CLAMP)), ("controller", 51, (SETPOINT,))]
    assert [b.needs_command for b in held[50]] == [False, True]
    assert steps[0].offset == (1.0,) and steps[10].offset == (1.0,)  # the held force is the sample's own
    for batch in (*held[40], *held[50]):
        assert session.on_change_answer(batch, (True, "")) is None
    assert not session.needs_commands
    records = session.summary(1.0)["parameter_changes"]
    assert [(r["sample_index"], r["node"], r["name"]) for r in records] == [
        (40, "plant", "fixture_gap_m"), (41, "controller", "controller"), (50, "plant", "series_resistor_ohm"),
        (50, "plant", "fixture_travel_m"), (51, "controller", "setpoint_gap_m")]
    meta = session.metadata("g")
    assert meta is not None and meta["protocol_params"]["parameter_changes"] == records  # into the bag


def test_a_refused_plant_change_aborts_naming_the_node_the_parameters_and_the_reason() -> None:
    session = ExperimentSession(_Changes((RESISTOR, CLAMP)), rig=_rig())
    (batch,) = _feed(session, 0, 11)[10].changes
    reason = "series_resistor_ohm: ball_inoue is current-driven"  # (the node's reason names the culprit)
    ended = session.on_change_answer(batch, (False, reason))  # one atomic call: all or nothing
    assert ended == ("aborted", "plant /maglev_plant rejected series_resistor_ohm = 1.3, fixture_travel_m = 0.0 "
                                f"(set together): {reason}")
    assert [(r["name"], r["accepted"], r["reason"]) for r in session.applied] == [
        ("series_resistor_ohm", False, reason), ("fixture_travel_m", False, reason)]
    assert _feed(session, 11, 1)[0].ended == ended


def test_what_the_rig_cannot_run_fails_when_the_session_is_made() -> None:
    with pytest.raises(ProtocolError, match="Nyquist") as info:  # 600 Hz at 1 kHz
        ExperimentSession(protocol_from_dict("coil_sine", {"frequencies_hz": [10.0, 600.0]}), rig=_rig())
    assert info.value.field == "frequencies_hz[1]"
    late = ParameterChange(0.05, "plant", "fixture_gap_m", 3e-3)  # at the end: never applied
    with pytest.raises(ProtocolError, match="before the run's end") as info:
        ExperimentSession(_Changes((FIXTURE, late)), rig=_rig())
    assert info.value.field == "parameter_changes[1]"
    run = ExperimentRun(_Changes((FIXTURE,)), rate_hz=RATE_HZ, start_index=0, reference_gap_m=None)
    with pytest.raises(ExperimentStateError, match="rig"):
        ExperimentSession(run.protocol, run=run)  # the changes go to the rig's nodes


def test_schedule_changes_orders_by_held_sample_then_plant_first() -> None:
    changes = [(5, SETPOINT), (5, RESISTOR), (4, CLAMP), (4, FIXTURE)]
    batches = schedule_changes(changes, start_index=0)
    assert [(b.node, b.hold_index, b.changes) for b in batches] == [
        ("plant", 4, (CLAMP, FIXTURE)), ("controller", 4, (SETPOINT,)), ("plant", 5, (RESISTOR,))]
    assert schedule_changes([(3, OPEN_LOOP)], start_index=3)[0].index == 4  # the first command is gone


def test_fault_aborts_other_events_are_counted_and_events_before_the_start_ignored() -> None:
    session = ExperimentSession(protocol_from_dict("harmonic", {"freq_hz": 10.0, "amplitude_n": 0.5,
                                                                "duration_s": 1.0}), rig=_rig())
    assert session.on_event("CONTACT", 3, "gap 0", fault=True) is None  # not started: not the run's
    _feed(session, 100, 5)
    assert session.on_event("CONTACT", 99, "gap 0", fault=True) is None  # before its first sample
    for k in range(MAX_EVENT_DETAILS + 5):
        assert session.on_event("SATURATION", 101 + k, "coil 0", fault=False) is None
    ended = session.on_event("DROP", 104, "gap 9 mm", fault=True)
    assert ended == ("aborted", "plant DROP at sample 104: gap 9 mm")
    summary = session.summary(10.2)
    assert summary["events"] == {"SATURATION": MAX_EVENT_DETAILS + 5, "DROP": 1}
    assert len(summary["event_details"]) == MAX_EVENT_DETAILS  # the details are capped, the counts are not
    assert (summary["outcome"], summary["samples"]) == ("aborted", 4)
    assert summary["wall_s"] == pytest.approx(0.1)  # from the first sample (wall 10.1 s)
    assert session.on_event("DROP", 105, "", fault=True) is None  # ended: nothing changes


def test_cancel_ends_at_the_next_sample_and_metadata_names_the_rig() -> None:
    session = ExperimentSession(protocol_from_dict("harmonic", {"freq_hz": 10.0, "amplitude_n": 0.5,
                                                                "duration_s": 1.0}), rig=_rig(n_actuators=2))
    assert session.metadata("ab") is None  # not started
    _feed(session, 0, 3)
    meta = session.metadata("ab")
    assert meta is not None and meta["sample_rate_hz"] == RATE_HZ and meta["extra"]["goal_id"] == "ab"
    session.request_cancel()
    step = _feed(session, 3, 1)[0]
    assert step.ended == ("canceled", "cancelled on request") and step.force_n == 0.0


def test_a_session_needs_a_rig_or_a_run() -> None:
    protocol = protocol_from_dict("impulse", {})
    with pytest.raises(ExperimentStateError):
        ExperimentSession(protocol)
    run = ExperimentRun(protocol, rate_hz=RATE_HZ, start_index=5, reference_gap_m=None)
    session = ExperimentSession(protocol, run=run)
    assert session.metadata("") is None  # no rig: no bag metadata
    assert _feed(session, 5, 1)[0].started
