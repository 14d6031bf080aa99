"""``maglev param describe|dump|load`` against a real controller node (like ``ros2 param``).

The node runs in this process, spun on a thread of its own, and the CLI (its private context) calls
its parameter services through DDS as from any other process; the params-file round trip also
starts a fresh controller process from a dumped file (``--ros-args --params-file``). Every wait is
for an event: a service that answers, a process that exits.
"""

from __future__ import annotations

import contextlib
import json
import signal
import subprocess
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from node_processes import START_TIMEOUT_S

from maglev_control.controller_node import ControllerNode
from maglev_experiments.cli.main import main
from maglev_experiments.cli.up import executable
from maglev_experiments.rig.param_client import ParamClient
from maglev_experiments.rig.param_file import read_params_file
from maglev_plant.process import STOP_DEADLINE_S
from maglev_plant.ros_spin import make_executor, spin_until

NODE = "/maglev_controller"
#: A service call to a node of this process: answered in ms; a loaded machine in well under this.
CALL_TIMEOUT = ["--timeout", "30"]


@contextlib.contextmanager
def served_controller(ros_context) -> Iterator[ControllerNode]:
    """A controller node served on a thread of its own until the block ends, then destroyed."""
    node = ControllerNode(context=ros_context)
    executor = make_executor(ros_context)
    executor.add_node(node)
    stop = threading.Event()
    thread = threading.Thread(target=spin_until, args=(executor, stop.is_set), daemon=True)
    thread.start()
    try:
        yield node
    finally:
        stop.set()
        thread.join(timeout=30)
        executor.shutdown()
        node.destroy_node()
    assert not thread.is_alive(), "the node's spin thread did not end"


@pytest.fixture
def controller(ros_context) -> Iterator[ControllerNode]:
    with served_controller(ros_context) as node:
        yield node


def _maglev(capfd, *argv: str) -> tuple[int, str, str]:
    capfd.readouterr()
    code = main(list(argv))
    out, err = capfd.readouterr()
    return code, out, err


def _values(node: ControllerNode) -> dict:
    return {p.name: p.value for p in node.get_parameters(node.list_parameters([], 0).names)}


def _dump(capfd, path: Path) -> dict:
    code, out, err = _maglev(capfd, "param", "dump", NODE, *CALL_TIMEOUT)
    assert code == 0, err
    path.write_text(out, encoding="utf-8")
    return read_params_file(out, NODE)


def test_describe_shows_the_controller_parameter_with_its_description(controller, capfd) -> None:
    code, out, err = _maglev(capfd, "param", "describe", NODE, "controller", "rate_hz", *CALL_TIMEOUT)
    assert code == 0, err
    assert "Parameter name: controller\n  Type: string\n  Description: Active control law, one of: " in out
    assert "hinf, lqr, mu, open_loop, pd" in out
    rate = out[out.index("Parameter name: rate_hz"):]
    assert "Read only: true" in rate and "Min value: 1.0" in rate and "Max value: 1000000.0" in rate

    code, out, err = _maglev(capfd, "param", "describe", NODE, "--json", *CALL_TIMEOUT)  # every parameter
    assert code == 0, err
    described = {d["name"]: d for d in json.loads(out)["parameters"]}
    assert set(described) == set(_values(controller))
    assert described["controller"]["description"].startswith("Active control law") and \
        not described["controller"]["read_only"]
    assert described["pd.kp"]["type"] == "double" and described["pd.kp"]["floating_point_range"][0] == 0.0


def test_dump_then_load_restores_the_parameters_after_they_were_changed(controller, capfd, tmp_path) -> None:
    dumped = _dump(capfd, tmp_path / "controller.yaml")
    text = (tmp_path / "controller.yaml").read_text(encoding="utf-8")
    tree = yaml.safe_load(text)[NODE]["ros__parameters"]
    assert tree["pd"]["kp"] == controller.get_parameter("pd.kp").value  # dotted names as nested maps
    assert dumped == _values(controller) and "use_sim_time" in dumped
    with ParamClient(NODE, timeout_s=30) as client:
        assert client.set_atomically({"controller": "lqr", "pd.kp": 1500.0, "lqr.r": 2.0}) == (True, "")
    assert controller.active.law == "lqr"

    code, out, err = _maglev(capfd, "param", "load", NODE, str(tmp_path / "controller.yaml"), *CALL_TIMEOUT)
    assert code == 0, out + err
    assert _values(controller) == dumped
    assert controller.active.law == "pd"
    lines = dict(line.split(": ", 1) for line in out.splitlines())
    assert lines["controller"] == lines["pd.kp"] == lines["lqr.r"] == "set"
    assert lines["pd.kd"] == "unchanged"
    assert lines["model"].startswith("skipped: read-only")  # in the file for --params-file, never sent


@pytest.mark.parametrize(("bad", "why"), [
    (100.0, "unstable"),  # far below the magnet's negative stiffness: the node's on-set callback refuses it
    (1500, "is a double parameter, the file gives integer 1500"),  # refused before anything is sent
])
def test_load_of_a_bad_value_changes_nothing_and_names_the_parameter(controller, capfd, tmp_path, bad, why) -> None:
    path = tmp_path / "controller.yaml"
    _dump(capfd, path)
    before, law = _values(controller), controller.runtime.controller
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    doc[NODE]["ros__parameters"]["pd"].update(kp=bad, kd=2 * before["pd.kd"])  # kd alone would be taken
    doc[NODE]["ros__parameters"]["controller"] = "lqr"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")

    code, out, err = _maglev(capfd, "param", "load", NODE, str(path), "--json", *CALL_TIMEOUT)
    assert code == 1, out + err
    results = {r["name"]: r for r in json.loads(out)["results"]}
    assert results["pd.kp"]["status"] == "failed" and why in results["pd.kp"]["reason"]
    for name in ("pd.kd", "controller"):  # "not set: pd.kp failed", or "failed: rejected together (... pd.kp)"
        assert results[name]["status"] in ("failed", "not set") and "pd.kp" in results[name]["reason"]
    assert _values(controller) == before
    assert controller.runtime.controller is law and controller.active.law == "pd"


def test_a_dumped_file_starts_a_fresh_node_through_params_file(ros_context, capfd, tmp_path, procs) -> None:
    with served_controller(ros_context):  # gone before the fresh node, which takes its name
        with ParamClient(NODE, timeout_s=30) as client:
            assert client.set_atomically({"controller": "lqr", "lqr.r": 2.0, "pd.kp": 1500.0})[0]
        dumped = _dump(capfd, tmp_path / "controller.yaml")
    assert dumped["controller"] == "lqr" and dumped["lqr.r"] == 2.0 and dumped["pd.kp"] == 1500.0

    fresh = subprocess.Popen([executable("maglev_control", "controller"), "--ros-args", "--params-file",
                              str(tmp_path / "controller.yaml"), "--log-level", "warn"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    procs.procs.append(fresh)  # killed by pid at teardown if the test ends early
    with ParamClient(NODE, timeout_s=START_TIMEOUT_S) as client:  # answers once the node is up
        assert client.values() == dumped
    fresh.send_signal(signal.SIGINT)
    _, err = fresh.communicate(timeout=5 * STOP_DEADLINE_S)
    assert fresh.returncode == 0, err[-2000:]
