"""A peer killed with SIGKILL mid-run ends in a stated fault and clean exits, never in a hang.

Controller killed: the lock-step plant publishes PEER_TIMEOUT after ``peer_timeout_s`` and, with a
``duration_s``, exits 3; without one it waits with near-zero CPU. Plant killed: the experiment goal
aborts naming it. Experiment node killed: the plant (waiting for its force) times out the same way.
"""

from __future__ import annotations

import json

import pytest
import rclpy
from maglev_interfaces.action import RunExperiment
from maglev_interfaces.msg import PlantEvent
from node_processes import LOCKSTEP_RIG, START_TIMEOUT_S, cpu_seconds, rig_whose_controller_was_killed
from rclpy.action import ActionClient

RIG = LOCKSTEP_RIG
PEER_TIMEOUT = "peer_timeout_s:=1.0"
INFO_LOG = ("--ros-args", "--log-level", "maglev_experiment:=info")  # its goal log, for a failure message


def test_controller_killed_plant_with_duration_exits_with_the_fault(procs, probe) -> None:
    plant = rig_whose_controller_was_killed(procs, probe, PEER_TIMEOUT, "duration_s:=600.0")
    event = probe.wait_for_event(PlantEvent.PEER_TIMEOUT)
    assert event is not None and "waiting for the coil_command (controller)" in event.detail
    assert probe.wait_for_exit(plant) == 3
    assert procs.stderr(plant).count("no answer for sample") == 1, "logged once"


def test_controller_killed_plant_without_duration_waits_idle(procs, probe) -> None:
    plant = rig_whose_controller_was_killed(procs, probe, PEER_TIMEOUT, "publish_clock:=false")
    assert probe.wait_for_event(PlantEvent.PEER_TIMEOUT) is not None
    # Waiting: a re-send every 0.25 s and nothing else. Measured over the next 40 re-sends.
    before, at = cpu_seconds(plant.pid), len(probe.gaps)
    import time

    t0 = time.monotonic()
    assert probe.wait_for(lambda: len(probe.gaps) >= at + 40)
    used = (cpu_seconds(plant.pid) - before) / (time.monotonic() - t0)
    assert used < 0.1, f"the waiting plant used {used:.0%} of a core"
    assert plant.poll() is None and procs.stderr(plant).count("no answer for sample") == 1
    # The controller comes back: the loop resumes, PEER_RETURNED says so.
    procs.start("controller", *RIG, name="controller_again")
    assert probe.wait_for_event(PlantEvent.PEER_RETURNED, START_TIMEOUT_S) is not None
    n = len(probe.gaps)
    assert probe.wait_for(lambda: len(probe.gaps) >= n + 100), "lock-step resumed"


@pytest.fixture
def goal_client(ros_context, probe):
    """An action client made before the experiment node starts, so the node learns of it in its
    first discovery rather than while the goal is in flight; destroyed after the test (an action
    client is a waitable, which ``destroy_node`` leaves, and with it the node, on the domain)."""
    node = rclpy.create_node("test_action_client", context=ros_context)
    probe.executor.add_node(node)
    client = ActionClient(node, RunExperiment, "run_experiment")
    yield client
    probe.executor.remove_node(node)
    client.destroy()
    node.destroy_node()


#: One goal request waits this long for its response before it is sent again (s).
GOAL_RESPONSE_S = 10.0
GOAL_ATTEMPTS = 3


def _send_goal(client: ActionClient, executor, params: dict, procs=None, experiment=None) -> object:
    """Send a harmonic goal and wait until it runs (its feedback reports progress).

    A goal request can go unanswered at start-up (seen 2 times in about 30 runs of the suite on a
    loaded machine, with nothing in the experiment node's log: the request or its response lost
    between discovery and matching -- ``server_is_ready`` reads the graph, not the matching; see
    rclpy issue 1123 and rmw_fastrtps' response dropped to an unmatched reader). A client sends it
    again, as any action client must; a second acceptance of a lost first one would be refused
    ("already running") and fail the test below, so this cannot hide a goal that ran twice.
    """
    from maglev_plant.ros_spin import spin_until

    assert spin_until(executor, client.server_is_ready, timeout_s=START_TIMEOUT_S)
    feedback: list[float] = []
    for _ in range(GOAL_ATTEMPTS):
        goal = client.send_goal_async(RunExperiment.Goal(protocol="harmonic", params_json=json.dumps(params)),
                                      feedback_callback=lambda fb: feedback.append(fb.feedback.progress))
        if spin_until(executor, goal.done, timeout_s=GOAL_RESPONSE_S):
            break
    log = "" if procs is None or experiment is None else procs.stderr(experiment)[-2000:]
    assert goal.done() and goal.result().accepted, f"no goal accepted in {GOAL_ATTEMPTS} requests:\n{log}"
    assert spin_until(executor, lambda: any(p > 0 for p in feedback), timeout_s=START_TIMEOUT_S), "it runs"
    return goal.result()


def test_plant_killed_mid_experiment_aborts_the_goal(procs, probe, goal_client) -> None:
    client = goal_client
    experiment = procs.start("experiment", PEER_TIMEOUT, args=INFO_LOG)
    procs.start("controller", *RIG)
    plant = procs.start("plant", *RIG)
    assert probe.wait_for(lambda: len(probe.statuses) >= 50, START_TIMEOUT_S)
    handle = _send_goal(client, probe.executor, {"freq_hz": 12.0, "amplitude_n": 0.1, "n_periods": 10000},
                        procs, experiment)
    result = handle.get_result_async()
    plant.kill()
    plant.wait()
    assert probe.wait_for(result.done), "the goal ended"
    outcome = result.result().result
    assert not outcome.success and "no gap sample from the plant" in outcome.message
    assert experiment.poll() is None


def test_experiment_node_killed_plant_times_out_waiting_for_force(procs, probe, goal_client) -> None:
    client = goal_client
    experiment = procs.start("experiment", args=INFO_LOG)
    procs.start("controller", *RIG)
    # 3 s: a generous bound for a force a process away on a loaded machine (the plant counts the
    # forcing peer silent only once it has sent a force for this goal, so arming takes what it takes).
    plant = procs.start("plant", *RIG, "peer_timeout_s:=3.0", "duration_s:=600.0")
    assert probe.wait_for(lambda: len(probe.statuses) >= 50, START_TIMEOUT_S)
    _send_goal(client, probe.executor, {"freq_hz": 12.0, "amplitude_n": 0.1, "n_periods": 10000}, procs, experiment)
    assert probe.wait_for(probe.hears_plant_events, START_TIMEOUT_S), "the probe never matched the plant's events"
    experiment.kill()  # mid-run: the plant waits for its force
    experiment.wait()
    event = probe.wait_for_event(PlantEvent.PEER_TIMEOUT)
    assert event is not None and "waiting for the force (experiment node)" in event.detail
    assert probe.wait_for_exit(plant) == 3
