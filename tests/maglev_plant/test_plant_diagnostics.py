"""What a plant says on /diagnostics: the level and message for each condition, the values it carries."""

from __future__ import annotations

import dataclasses

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus

from maglev_plant.plant_diagnostics import PlantHealth, diagnostic_array
from maglev_plant.realtime import RealtimeReport

HOLDS = RealtimeReport(5000, 3, 0.002, 5000.0, 4999.0, True)
LOCKSTEP = PlantHealth(name="/maglev_plant: lockstep", rig_id="rig", sample_index=7, rate_hz=1000.0, model="ball_inoue",
                       unpublished_messages=0, realtime=None, behind=False, peer_silent=False, second_plant=False,
                       faulted=False)


def _status(health: PlantHealth) -> DiagnosticStatus:
    array = diagnostic_array(health, Time(sec=3, nanosec=5))
    assert (array.header.stamp.sec, array.header.stamp.nanosec) == (3, 5) and len(array.status) == 1
    return array.status[0]


@pytest.mark.parametrize(("change", "level", "message"), [
    ({}, DiagnosticStatus.OK, "ok"),
    ({"peer_silent": True}, DiagnosticStatus.WARN, "lock-step peer silent"),
    ({"unpublished_messages": 4}, DiagnosticStatus.WARN, "messages not published: a slow subscriber"),
    ({"realtime": HOLDS}, DiagnosticStatus.OK, "ok"),
    ({"realtime": HOLDS, "behind": True}, DiagnosticStatus.WARN, "behind schedule"),
    ({"realtime": dataclasses.replace(HOLDS, holds_rate=False), "behind": True}, DiagnosticStatus.ERROR,
     "cannot hold 5000 Hz"),
    ({"second_plant": True, "peer_silent": True}, DiagnosticStatus.ERROR, "a second plant claims this rig"),
])
def test_each_condition_sets_its_level_and_message(change, level, message) -> None:
    status = _status(dataclasses.replace(LOCKSTEP, **change))
    assert (status.level, status.message) == (level, message)


def test_a_fault_is_an_error_whatever_else_holds() -> None:
    assert _status(dataclasses.replace(LOCKSTEP, faulted=True)).level == DiagnosticStatus.ERROR


def test_the_values_carry_the_sample_and_either_the_realtime_accounting_or_the_peer() -> None:
    lockstep = {kv.key: kv.value for kv in _status(LOCKSTEP).values}
    assert lockstep == {"sample_index": "7", "rate_hz": "1000.0", "model": "ball_inoue", "unpublished_messages": "0",
                        "peer_silent": "False"}
    realtime = {kv.key: kv.value for kv in _status(dataclasses.replace(LOCKSTEP, realtime=HOLDS)).values}
    assert realtime["overruns"] == "3" and realtime["holds_rate"] == "True" and "peer_silent" not in realtime
