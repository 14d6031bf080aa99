"""The experiment's state machine without a ROS graph: start, forcing, set points, faults, cancel, summary."""

from __future__ import annotations

import pytest

from maglev_experiments.errors import ExperimentStateError
from maglev_experiments.protocols import protocol_from_dict
from maglev_experiments.protocols.experiment_run import ExperimentRun
from maglev_experiments.protocols.experiment_session import MAX_EVENT_DETAILS, ExperimentSession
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


def test_set_point_change_holds_its_sample_and_a_refusal_aborts_with_the_reason() -> None:
    protocol = protocol_from_dict("setpoint", {"setpoint_gaps_m": [4.5e-3, 4e-3], "change_times_s": [0.01, 0.02],
                                               "duration_s": 0.05})
    session = ExperimentSession(protocol, rig=_rig())
    steps = _feed(session, 0, 10)
    assert session.needs_commands
    assert [s.setpoint_gap_m for s in steps] == [None] * 9 + [4.5e-3]  # the sample before it is first used
    assert session.on_setpoint_answer(10, 4.5e-3, True, "") is None
    steps = _feed(session, 10, 10)
    assert steps[-1].setpoint_gap_m == 4e-3
    ended = session.on_setpoint_answer(20, 4e-3, False, "setpoint_gap_m: 0.004 m is outside the range")
    assert ended == ("aborted", "controller rejected setpoint_gap_m = 0.004 m: setpoint_gap_m: 0.004 m is "
                                "outside the range")
    assert not session.running and not session.needs_commands
    assert [c["accepted"] for c in session.summary(11.0)["setpoint_changes"]] == [True, False]
    assert session.on_setpoint_answer(30, 4e-3, None, "")[0] == "aborted"  # the first outcome stays


def test_no_answer_to_a_set_point_change_aborts() -> None:
    protocol = protocol_from_dict("setpoint", {"setpoint_gaps_m": [4.5e-3], "change_times_s": [0.0],
                                               "duration_s": 0.02})
    session = ExperimentSession(protocol, rig=_rig())
    first = _feed(session, 7, 1)[0]
    assert first.setpoint_gap_m == 4.5e-3  # due at protocol time 0: applied from the next sample on
    assert session.setpoints == [(8, 4.5e-3)]
    assert session.on_setpoint_answer(8, 4.5e-3, None, "") == (
        "aborted", "controller rejected setpoint_gap_m = 0.0045 m: no answer")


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
