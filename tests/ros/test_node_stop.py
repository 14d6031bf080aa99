"""Every node process stops cleanly within STOP_DEADLINE_S of SIGINT or SIGTERM, in every state.

States: realtime and behind schedule, lock-step waiting for a peer, after a contact, beside a
second plant on the domain, with its peer killed; the controller, the experiment node and the
recorder. Each test waits for the state to be reached (a message, an event, an exit), sends the
signal, and asserts exit status 0 within the deadline (the watchdog would exit 1 after
STOP_GRACE_S, so status 0 proves the clean stop itself was in time).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from maglev_interfaces.msg import PlantEvent
from node_processes import LOCKSTEP_RIG, START_TIMEOUT_S, Processes, rig_whose_controller_was_killed, stop_and_time

from maglev_plant.process import STOP_DEADLINE_S


def _assert_clean_stop(procs: Processes, proc, signum: int) -> None:
    code, seconds = stop_and_time(proc, signum)
    assert code == 0, f"exit status {code} after {signal.Signals(signum).name}:\n{procs.stderr(proc)[-2000:]}"
    assert seconds <= STOP_DEADLINE_S, f"stopped after {seconds:.2f} s (deadline {STOP_DEADLINE_S} s)"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_realtime_plant_behind_schedule(procs, probe, signum) -> None:
    # 20 kHz with a controller answering: more than this machine can compute in real time.
    procs.start("controller", *LOCKSTEP_RIG[:1], "rate_hz:=20000.0")
    plant = procs.start("plant", *LOCKSTEP_RIG[:1], "rate_hz:=20000.0", "mode:=realtime", "duration_s:=600.0")
    assert probe.wait_for_event(PlantEvent.BEHIND_SCHEDULE, START_TIMEOUT_S), "no BEHIND_SCHEDULE event"
    assert probe.wait_for(lambda: any(s.level == DiagnosticStatus.ERROR for d in probe.diagnostics for s in d.status))
    status = next(s for d in probe.diagnostics for s in d.status if s.level == DiagnosticStatus.ERROR)
    assert status.message == "cannot hold 20000 Hz"
    values = {kv.key: kv.value for kv in status.values}
    assert int(values["overruns"]) > 0 and float(values["max_lateness_s"]) > 5e-5
    _assert_clean_stop(procs, plant, signum)
    report = procs.stdout_json(plant)["realtime"]
    assert report["holds_rate"] is False and report["overruns"] > 0 and report["samples"] > 0


def test_lockstep_plant_waiting_for_a_controller(procs, probe) -> None:
    plant = procs.start("plant", *LOCKSTEP_RIG, "duration_s:=600.0", "peer_timeout_s:=0.25")
    assert probe.wait_for(lambda: len(probe.gaps) >= 2, START_TIMEOUT_S), "the plant did not publish"
    assert set(probe.gaps) == {0}, "a lock-step plant alone re-sends sample 0"
    # It says so (after peer_timeout_s, then 4 times later each time), with what DDS matched: this
    # probe (and any other node of the test process) on gap, nothing on coil_command.
    said = re.compile(r"no controller has answered sample 0 in [0-9.]+ s; coil_command: 0 publishers "
                      r"\(0 matched\); gap: ([0-9]+) subscribers? \(([0-9]+) matched\)")

    def counts() -> list[tuple[int, int]]:
        return [(int(m[1]), int(m[2])) for m in said.finditer(procs.stderr(plant))]

    assert probe.wait_for(lambda: any(matched >= 1 for _, matched in counts()), START_TIMEOUT_S), \
        procs.stderr(plant)[-2000:]
    assert all(known >= matched for known, matched in counts())
    _assert_clean_stop(procs, plant, signal.SIGTERM)


def test_plant_after_a_contact(procs, probe) -> None:
    # Realtime, no controller: the held equilibrium command and a start 1 mm closer pull the ball up.
    plant = procs.start("plant", *LOCKSTEP_RIG, "mode:=realtime", "initial_gap_offset_m:=-0.001")
    assert probe.wait_for_event(PlantEvent.CONTACT, START_TIMEOUT_S), "no CONTACT event"
    _assert_clean_stop(procs, plant, signal.SIGINT)


def test_second_plant_stops_itself_and_the_first_stops_on_a_signal(procs, probe) -> None:
    first = procs.start("plant", *LOCKSTEP_RIG, "mode:=realtime", "duration_s:=600.0", name="first")
    assert probe.wait_for(lambda: len(probe.gaps) > 0, START_TIMEOUT_S)
    second = procs.start("plant", *LOCKSTEP_RIG, "duration_s:=600.0", name="second")
    assert probe.wait_for_exit(second, START_TIMEOUT_S) == 3, "the later plant must refuse (exit 3)"
    assert "another plant already holds this rig" in procs.stderr(second)
    event = probe.wait_for_event(PlantEvent.SECOND_PLANT)
    assert event is not None
    _assert_clean_stop(procs, first, signal.SIGTERM)


def test_plant_whose_controller_was_killed(procs, probe) -> None:
    plant = rig_whose_controller_was_killed(procs, probe, "peer_timeout_s:=60.0")
    _assert_clean_stop(procs, plant, signal.SIGINT)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_controller_running_and_after_its_plant_died(procs, probe, signum) -> None:
    ctrl = procs.start("controller", *LOCKSTEP_RIG, "peer_timeout_s:=0.5")
    plant = procs.start("plant", *LOCKSTEP_RIG)
    assert probe.wait_for(lambda: len(probe.statuses) >= 50, START_TIMEOUT_S)
    plant.kill()
    plant.wait()
    # The controller says so once, in its status, then waits quietly.
    assert probe.wait_for(lambda: any("no gap sample from the plant" in s.error for s in probe.statuses))
    _assert_clean_stop(procs, ctrl, signum)
    assert procs.stderr(ctrl).count("no gap sample from the plant") == 1


def test_experiment_node_and_recorder(procs, probe, tmp_path) -> None:
    experiment = procs.start("experiment")
    recorder = procs.start("recorder", f"bag_dir:={tmp_path / 'bag'}",
                           args=("--ros-args", "--log-level", "maglev_recorder:=info"))
    procs.start("controller", *LOCKSTEP_RIG)
    procs.start("plant", *LOCKSTEP_RIG)
    assert probe.wait_for(lambda: len(probe.statuses) >= 50, START_TIMEOUT_S)
    # The recorder says when /gap reached it (the graph listing its subscription is not that: the
    # plant's writer may not have matched it yet).
    assert probe.wait_for(lambda: "recording /gap" in procs.stderr(recorder)), "the recorder hears /gap"
    _assert_clean_stop(procs, experiment, signal.SIGINT)
    _assert_clean_stop(procs, recorder, signal.SIGTERM)
    report = procs.stdout_json(recorder)
    assert report["topics"]["/gap"]["received"] > 0, "the recorder closed its bag with what it heard"


@pytest.mark.parametrize(("processes", "signum"), [("one", signal.SIGINT), ("separate", signal.SIGTERM)])
def test_maglev_up_itself(probe, tmp_path, processes, signum) -> None:
    cli = [sys.executable, "-m", "maglev_experiments.cli.main", "up", "--duration", "600", "--json",
           "--processes", processes]
    out = open(tmp_path / "up.out", "w")
    # Its own session: whatever happens, its children are found and stopped by the group id.
    up = subprocess.Popen(cli, stdout=out, stderr=subprocess.PIPE, text=True, start_new_session=True,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert probe.wait_for(lambda: len(probe.statuses) >= 50, START_TIMEOUT_S), "the rig did not run"
        code, seconds = stop_and_time(up, signum)
    finally:
        try:
            os.killpg(up.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        up.wait()
        out.close()
    assert code == 0, up.stderr.read()
    assert seconds <= STOP_DEADLINE_S, f"stopped after {seconds:.2f} s"
    result = json.loads((tmp_path / "up.out").read_text())
    assert result["stopped"] is True
