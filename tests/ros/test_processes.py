"""The installed executables as separate processes, switched from a third process (like ros2 param set)."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import time

import pytest
from maglev_interfaces.msg import ControllerStatus
from node_processes import stacks_of

from maglev_experiments.cli.up import executable
from maglev_experiments.rig.param_client import ParamClient
from maglev_plant.graph_contract import DATA_QOS
from maglev_plant.process import STOP_DEADLINE_S
from maglev_plant.ros_spin import make_executor, spin_until


def _start_rig(mode: str = "lockstep") -> list[subprocess.Popen]:
    args = ["--ros-args", "-p", "model:=ball_inoue", "-p", "rate_hz:=1000.0", "--log-level", "warn"]
    return [subprocess.Popen([executable("maglev_control", "controller"), *args]),
            subprocess.Popen([executable("maglev_plant", "plant"), *args, "-p", "duration_s:=600.0",
                              "-p", f"mode:={mode}"])]


def _stop_rig(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    try:
        codes = []
        for p in procs:
            try:
                codes.append(p.wait(timeout=5 * STOP_DEADLINE_S))
            except subprocess.TimeoutExpired:
                raise AssertionError(f"pid {p.pid} ignored SIGINT; it was doing:\n{stacks_of(p.pid)}") from None
    finally:
        for p in procs:  # never leave one behind, whatever happened
            if p.poll() is None:
                p.kill()
                p.wait()
    assert codes == [0, 0], "nodes must stop cleanly on SIGINT"


@pytest.fixture
def rig():
    """Plant and controller processes in lock-step on this test's domain; stopped with SIGINT."""
    procs = _start_rig()
    yield procs
    _stop_rig(procs)


@pytest.fixture
def realtime_rig():
    """The same rig on the wall clock (1 kHz): it leaves the CPU to others, as a rig does."""
    procs = _start_rig("realtime")
    yield procs
    _stop_rig(procs)


def _statuses(ros_context, count: int, timeout_s: float = 20.0) -> list[ControllerStatus]:
    import rclpy

    node = rclpy.create_node("status_probe", context=ros_context)
    got: list[ControllerStatus] = []
    node.create_subscription(ControllerStatus, "controller_status", got.append, DATA_QOS)
    ex = make_executor(ros_context)
    ex.add_node(node)
    spin_until(ex, lambda: len(got) >= count, timeout_s=timeout_s)
    ex.shutdown()
    node.destroy_node()
    return got


def test_switch_from_another_process(rig, ros_context) -> None:
    first = _statuses(ros_context, 50)
    assert len(first) >= 50, "the lock-step loop runs across processes"
    assert {s.law for s in first} == {"pd"}
    with ParamClient("/maglev_controller", timeout_s=10) as client:
        assert client.set({"controller": "lqr"}) == [("controller", True, "")]
        _, ok, reason = client.set({"controller": "fuzzy"})[0]
        assert not ok and "unknown controller" in reason
        assert client.get(["controller"]) == {"controller": "lqr"}
    later = _statuses(ros_context, 200)
    assert later and later[-1].law == "lqr"
    # Still levitating after the switch: the controller sees a gap error under 0.1 mm.
    assert max(abs(s.gap_error_m[0]) for s in later[-100:]) < 0.1e-3
    with ParamClient("/maglev_controller", timeout_s=10) as client:  # and back: PD -> LQR -> PD
        assert client.set({"controller": "pd"}) == [("controller", True, "")]
    back = _statuses(ros_context, 200)
    assert back[-1].law == "pd"
    assert max(abs(s.gap_error_m[0]) for s in back[-100:]) < 0.1e-3


def test_cli_controller_set_reports_rejection(rig) -> None:
    env = dict(os.environ)
    cli = [sys.executable, "-m", "maglev_experiments.cli.main", "controller", "set"]
    deadline = time.monotonic() + 30
    ok = subprocess.run([*cli, "lqr", "--timeout", "10"], env=env, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert "controller: set" in ok.stdout
    bad = subprocess.run([*cli, "fuzzy", "--timeout", "10"], env=env, capture_output=True, text=True)
    assert bad.returncode == 1
    assert "REJECTED" in bad.stdout and "unknown controller 'fuzzy'" in bad.stdout
    assert time.monotonic() < deadline


@pytest.mark.parametrize("processes", ["one", "separate"])
def test_second_rig_on_the_domain_is_refused(realtime_rig, ros_context, processes) -> None:
    # Refused by the probe (the first rig's claim heard as discovery matches) or, when this loaded
    # machine discovers the first rig later than the probe waits, by the new plant itself once it
    # does: same words, exit status 3, and the first rig goes on levitating. A run long enough to
    # outlast discovery (600 s, as a user's); 60 s bounds a hang, it is not a timing.
    assert _statuses(ros_context, 5), "the first rig did not come up"
    cli = [sys.executable, "-m", "maglev_experiments.cli.main", "up", "--duration", "600", "--processes", processes]
    second = subprocess.run(cli, env=dict(os.environ), capture_output=True, text=True, timeout=60)
    assert second.returncode == 3, second.stderr
    assert "already runs on ROS_DOMAIN_ID" in second.stderr or "already holds this rig" in second.stderr
    assert all(p.poll() is None for p in realtime_rig), "the first rig keeps running"
    # Nothing was mixed: the first rig's controller answers one sample sequence, never going back
    # (a fault status repeats the last index). How well a realtime 1 kHz rig levitates while a new
    # process starts beside it on a starved 2-core machine is not what this test is about: with
    # one core kept busy it can drop.
    later = [s.sample_index for s in _statuses(ros_context, 200)]
    assert all(b >= a for a, b in itertools.pairwise(later)), "the first rig's controller follows one sequence"


def test_plant_refuses_a_rig_held_by_another(realtime_rig, ros_context, tmp_path) -> None:
    # Without the probe: a second plant process hears the first's claim and stops (exit 3).
    assert _statuses(ros_context, 5), "the first rig did not come up"
    second = subprocess.run([executable("maglev_plant", "plant"), "--ros-args", "-p", "duration_s:=600.0"],
                            capture_output=True, text=True, timeout=60)
    assert second.returncode == 3
    assert "another plant already holds this rig" in second.stderr


def test_a_rig_starts_after_the_previous_one_stopped(realtime_rig, ros_context) -> None:
    assert _statuses(ros_context, 5), "the first rig did not come up"
    for p in realtime_rig:  # stop the first rig: its participants may stay listed by discovery for a while
        p.send_signal(signal.SIGINT)
    assert [p.wait(timeout=10) for p in realtime_rig] == [0, 0]
    cli = [sys.executable, "-m", "maglev_experiments.cli.main", "up", "--duration", "0.2", "--json"]
    again = subprocess.run(cli, env=dict(os.environ), capture_output=True, text=True, timeout=60)
    assert again.returncode == 0, again.stderr


def test_up_separate_reports_the_plant_s_samples() -> None:
    # The plant process's last stdout line is its summary; `maglev up` reads it, so the two-process
    # run reports what a one-process run does (samples, steps_per_s with the start-up in the wall time).
    import json

    cli = [sys.executable, "-m", "maglev_experiments.cli.main", "up", "--duration", "0.5", "--processes",
           "separate", "--json"]
    done = subprocess.run(cli, env=dict(os.environ), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout[done.stdout.index("{"):])
    assert result["processes"] == "separate" and result["plant_exit"] == 0 and result["samples"] == 500
    assert result["faulted"] is False and result["steps_per_s"] == pytest.approx(500 / result["wall_s"])
