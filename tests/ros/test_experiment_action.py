"""The run_experiment action: validation, cancel, abort on a plant fault, set-point changes, attaching."""

from __future__ import annotations

import gc
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
import rclpy
from experiment_helpers import options, per_sample
from maglev_interfaces.action import RunExperiment
from maglev_interfaces.srv import ValidateExperiment
from rclpy.action import ActionClient
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from maglev_experiments.cli.up import executable
from maglev_experiments.nodes.experiment import ExperimentNode
from maglev_experiments.protocols import ProtocolError, protocol_from_dict
from maglev_experiments.rig.session import run_experiment
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.models import load_model
from maglev_plant.ros_spin import close_graph, make_executor, spin_until

RATE_HZ = 1000.0
BAD_SWEEP = json.dumps({"from_hz": 13.0, "to_hz": 12.0, "step_hz": 0.5})  # step_hz must be < 0 going down


def test_node_rejects_a_bad_goal_and_names_the_field(ros_context) -> None:
    node = ExperimentNode(context=ros_context)
    client = rclpy.create_node("goal_probe", context=ros_context)
    infos: list[dict] = []
    client.create_subscription(String, "experiment/info", lambda m: infos.append(json.loads(m.data)), 10)
    executor = make_executor(ros_context)
    executor.add_node(node)
    executor.add_node(client)
    validate = client.create_client(ValidateExperiment, "validate_experiment")
    action = ActionClient(client, RunExperiment, "run_experiment")
    try:
        assert spin_until(
            executor,
            lambda: (
                validate.service_is_ready()
                and action.server_is_ready()
                and node.pub_info.get_subscription_count() > 0
            ),
            timeout_s=10,
        )
        answer = validate.call_async(ValidateExperiment.Request(protocol="sweep", params_json=BAD_SWEEP))
        spin_until(executor, answer.done, timeout_s=5)
        response = answer.result()
        assert not response.valid and response.field == "step_hz" and "must be < 0" in response.message
        good = validate.call_async(
            ValidateExperiment.Request(protocol="harmonic", params_json='{"freq_hz": 12, "n_periods": 6}')
        )
        spin_until(executor, good.done, timeout_s=5)
        assert good.result().valid and good.result().duration_s == pytest.approx(0.5)
        goal = action.send_goal_async(RunExperiment.Goal(protocol="sweep", params_json=BAD_SWEEP))
        spin_until(executor, lambda: goal.done() and infos, timeout_s=5)
        assert not goal.result().accepted
        assert infos[-1]["event"] == "rejected" and infos[-1]["field"] == "step_hz"
    finally:
        executor.shutdown()
        action.destroy()  # (a waitable: destroy_node leaves it, and the node with it, on the domain)
        node.destroy_node()
        client.destroy_node()


def test_session_refuses_a_bad_field_before_starting(tmp_path) -> None:
    with pytest.raises(ProtocolError, match="step_hz") as info:
        run_experiment("sweep", json.loads(BAD_SWEEP), tmp_path / "bag", options())
    assert info.value.field == "step_hz"
    assert not (tmp_path / "bag").exists()


def test_cancel_keeps_what_was_recorded(tmp_path) -> None:
    bag = tmp_path / "cancelled"
    result = run_experiment("harmonic", {"freq_hz": 12.0, "n_periods": 2400}, bag, options(timeout_s=1.0))
    goal = result.goals[0]
    assert not goal.success and goal.outcome == "canceled" and "cancel" in goal.message
    assert 0 < goal.samples < goal.summary["planned_samples"]
    assert result.recording["complete"]
    with AnyReader([bag]) as reader:  # a cancelled run is a complete, readable bag
        assert {c.topic for c in reader.connections} >= {"/gap", "/force", "/experiment/info"}


def test_plant_contact_aborts_the_goal_and_the_cli_exits_nonzero(tmp_path) -> None:
    # A 0.2 N s knock downward: the PD loop overshoots and the ball hits the magnet (CONTACT at sample 155).
    params = {"impulse": 0.2, "pulse_s": 0.01, "at_s": 0.1, "duration_s": 3.0}
    result = run_experiment("impulse", params, tmp_path / "fault", options())
    goal = result.goals[0]
    assert goal.outcome == "aborted" and not result.success
    assert "plant CONTACT at sample 155" in goal.message
    assert goal.samples < 400  # stopped at the fault, not after 3 s
    cli = [
        sys.executable,
        "-m",
        "maglev_experiments.cli.main",
        "experiment",
        "impulse",
        "--bag",
        str(tmp_path / "cli"),
        "--attach",
        "never",
        "--no-analysis",
        "--json",
        *[f"--param={k}={v}" for k, v in params.items()],
    ]
    done = subprocess.run(cli, capture_output=True, text=True, timeout=60)
    assert done.returncode == 1, done.stderr
    assert "plant CONTACT" in done.stderr and json.loads(done.stdout)["goals"][0]["outcome"] == "aborted"


def test_setpoint_change_goes_through_the_controller_parameter(tmp_path) -> None:
    # Hata Table 8.2.1-style set-point change (here on Inoue's ball): 5.25 -> 5.0 mm at 0.3 s. The graph
    # must switch exactly at sample 300, as the ROS-free runner does with a law designed at 5.0 mm.
    params = {"setpoint_gaps_m": [5.0e-3], "change_times_s": [0.3], "duration_s": 1.0}
    bag = tmp_path / "setpoint"
    result = run_experiment("setpoint", params, bag, options())
    assert result.success, result.message
    applied = result.goals[0].summary["parameter_changes"]
    assert applied == [{"sample_index": 300, "time_s": 0.3, "node": "controller", "name": "setpoint_gap_m",
                        "value": 5.0e-3, "accepted": True, "reason": ""}]
    model = load_model("ball_inoue")
    protocol = protocol_from_dict("setpoint", params)
    ref = run_loop(
        model,
        design(model, "pd", RATE_HZ),
        rate_hz=RATE_HZ,
        duration_s=1.0,
        protocol=protocol,
        switches=[(0.3, design(model, "pd", RATE_HZ, setpoint_gap_m=5.0e-3))],
    )
    index, fields = per_sample(bag, "/gap")
    np.testing.assert_array_equal(index, np.arange(1001))
    assert np.max(np.abs(fields["gap_m"][:, 0] - ref.gap_m[:, 0])) < 1e-12
    assert abs(fields["gap_m"][-1, 0] - 5.0e-3) < 20e-6  # and it went there
    with AnyReader([bag]) as reader:  # the change is on /parameter_events too
        conns = [c for c in reader.connections if c.topic == "/parameter_events"]
        names = [
            p.name
            for c, _, raw in reader.messages(connections=conns)
            for p in reader.deserialize(raw, c.msgtype).changed_parameters
        ]
    assert "setpoint_gap_m" in names


def test_attaches_to_a_running_rig(tmp_path) -> None:
    # Plant and controller as their own processes (as 'maglev up --processes separate'); the session
    # finds the plant, starts only experiment + recorder and sends the goal through the action.
    args = ["--ros-args", "-p", "model:=ball_inoue", "-p", f"rate_hz:={RATE_HZ}", "--log-level", "warn"]
    procs = [
        subprocess.Popen([executable("maglev_control", "controller"), *args]),
        subprocess.Popen([executable("maglev_plant", "plant"), *args]),
    ]
    try:
        bag = tmp_path / "attached"
        result = run_experiment(
            "harmonic", {"freq_hz": 12.0, "n_periods": 12}, bag, options(attach="always", discovery_s=20.0)
        )
        assert result.attached and result.success, result.message
        assert result.recording["complete"], result.recording
        index, _ = per_sample(bag, "/force")
        start = result.goals[0].summary["start_sample_index"]
        assert set(range(start, start + 1000)) <= set(index.tolist())  # every forced sample recorded
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT)
        assert [p.wait(timeout=10) for p in procs] == [0, 0]
    assert os.path.isdir(bag)


#: The DDS topic of run_experiment's goal requests: a server reads it, a client writes it.
SEND_GOAL = "rq/run_experiment/_action/send_goalRequest"


def _goal_participants(probe: rclpy.node.Node) -> set[bytes]:
    """The GUID prefixes of every participant with a run_experiment server or client on the graph."""
    infos = [*probe.get_publishers_info_by_topic(SEND_GOAL, no_mangle=True),
             *probe.get_subscriptions_info_by_topic(SEND_GOAL, no_mangle=True)]
    return {bytes(info.endpoint_gid[:12]) for info in infos}


def test_a_session_leaves_nothing_on_the_domain(ros_context, tmp_path) -> None:
    # An action server or client is a waitable, which Node.destroy_node leaves to the garbage collector;
    # while it lives it keeps its node's handle and the session's whole participant on the domain (three
    # sessions left three experiment nodes with live run_experiment servers until a gc.collect(), and
    # a later client saw all of them). With the collector off, only destroying them passes this.
    probe = rclpy.create_node("leftover_probe", context=ros_context)
    executor = make_executor(ros_context)
    executor.add_node(probe)
    before = _goal_participants(probe)  # (a peer of an earlier test may still be on the graph)
    seen: set[bytes] = set()
    gc.disable()
    try:
        result = run_experiment("harmonic", {"freq_hz": 12.0, "n_periods": 6}, tmp_path / "bag", options(),
                                on_feedback=lambda _: seen.update(_goal_participants(probe)))
        assert result.success, result.message
        session = seen - before
        assert session, "the probe never saw the session's server and client"
        assert spin_until(executor, lambda: not _goal_participants(probe) & session, timeout_s=10.0), \
            [i.node_name for i in probe.get_subscriptions_info_by_topic(SEND_GOAL, no_mangle=True)]
    finally:
        gc.enable()
        close_graph(executor, [probe])
