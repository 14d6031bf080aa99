"""Node executables as real processes, and a probe that waits for what they publish.

Every wait is for an event (a message arrived, a process exited) with a generous bound for a
loaded 2-core machine (a cold start compiles kernels: several seconds). The one wall-clock bound
that is the behaviour under test, a stop within ``STOP_DEADLINE_S``, is measured, not slept.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from maglev_interfaces.msg import ControllerStatus, PlantEvent

from maglev_experiments.cli.up import executable
from maglev_plant.graph_contract import CONTROLLER_STATUS, DIAGNOSTICS, GAP, PLANT_EVENTS, subscription
from maglev_plant.process import STOP_DEADLINE_S
from maglev_plant.ros_spin import make_executor, spin_until

#: A process start (imports, kernels from the numba cache, discovery) on a loaded machine.
START_TIMEOUT_S = 60.0
#: Any other event the tests wait for.
EVENT_TIMEOUT_S = 30.0

#: A lock-step ball rig at 1 kHz (parameters of both plant and controller).
LOCKSTEP_RIG = ("model:=ball_inoue", "rate_hz:=1000.0")

EXECUTABLES = {
    "plant": ("maglev_plant", "plant"),
    "controller": ("maglev_control", "controller"),
    "experiment": ("maglev_experiments", "experiment"),
    "recorder": ("maglev_experiments", "recorder"),
}


def _restore_default_sigint() -> None:
    # A child of a non-interactive shell may inherit SIGINT ignored; a node must see it as a user would.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class Processes:
    """Started node processes; :meth:`kill_all` at teardown leaves none behind (by pid)."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: list[subprocess.Popen] = []
        self.names: dict[int, str] = {}

    def start(self, kind: str, *params: str, name: str | None = None, args: tuple[str, ...] = (),
              ros_args: tuple[str, ...] = (), log_level: str = "warn") -> subprocess.Popen:
        package, exe = EXECUTABLES[kind]
        label = name or f"{kind}{len(self.procs)}"
        cmd = [executable(package, exe), *args, "--ros-args", *ros_args, "--log-level", log_level]
        for p in params:
            cmd += ["-p", p]
        out = open(self.log_dir / f"{label}.out", "w")
        err = open(self.log_dir / f"{label}.err", "w")
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, preexec_fn=_restore_default_sigint)
        self.procs.append(proc)
        self.names[proc.pid] = label
        return proc

    def stderr(self, proc: subprocess.Popen) -> str:
        return (self.log_dir / f"{self.names[proc.pid]}.err").read_text()

    def stdout_json(self, proc: subprocess.Popen) -> dict[str, Any]:
        lines = [ln for ln in (self.log_dir / f"{self.names[proc.pid]}.out").read_text().splitlines()
                 if ln.startswith("{")]
        return json.loads(lines[-1]) if lines else {}

    def wait(self, proc: subprocess.Popen, timeout_s: float, *peers: subprocess.Popen) -> int:
        """``proc``'s exit status; a process still running after ``timeout_s`` fails the test with
        what it and its ``peers`` were doing and had logged (py-spy stacks, stderr), then is killed."""
        try:
            return proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            told = [f"{self.names[p.pid]} (pid {p.pid}, {'running' if p.poll() is None else f'exit {p.returncode}'}):"
                    f"\nstderr: {self.stderr(p)[-2000:]}\n{stacks_of(p.pid) if p.poll() is None else ''}"
                    for p in (proc, *peers)]
            proc.kill()
            proc.wait()
            raise AssertionError(f"{self.names[proc.pid]} still running after {timeout_s:g} s\n"
                                 + "\n".join(told)) from None

    def kill_all(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.kill()
            p.wait()


def rig_whose_controller_was_killed(procs: Processes, probe: Probe, *plant_params: str) -> subprocess.Popen:
    """A lock-step rig that ran 50 samples, then its controller SIGKILLed; returns the plant."""
    ctrl = procs.start("controller", *LOCKSTEP_RIG)
    plant = procs.start("plant", *LOCKSTEP_RIG, *plant_params)
    assert probe.wait_for(lambda: len(probe.statuses) >= 50, START_TIMEOUT_S), "the lock-step loop did not run"
    assert probe.wait_for(probe.hears_plant_events, START_TIMEOUT_S), "the probe never matched the plant's events"
    ctrl.kill()
    ctrl.wait()
    return plant


def stacks_of(pid: int) -> str:
    """What a live process is doing (py-spy, Python and native frames), for a failure message."""
    try:
        out = subprocess.run(["py-spy", "dump", "--native", "--pid", str(pid)], capture_output=True, text=True,
                             timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"(no stack: {exc})"
    return out.stdout + out.stderr


def stop_and_time(proc: subprocess.Popen, signum: int = signal.SIGINT) -> tuple[int, float]:
    """Send ``signum``; (exit status, seconds until the process was gone). Waits up to 5x the deadline;
    a process still alive then is dumped (py-spy) into an AssertionError, and killed."""
    started = time.monotonic()
    proc.send_signal(signum)
    try:
        code = proc.wait(timeout=5 * STOP_DEADLINE_S)
    except subprocess.TimeoutExpired:
        stacks = stacks_of(proc.pid)
        proc.kill()
        proc.wait()
        raise AssertionError(f"pid {proc.pid} still alive {5 * STOP_DEADLINE_S:g} s after "
                             f"{signal.Signals(signum).name}; it was doing:\n{stacks}") from None
    return code, time.monotonic() - started


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far, s."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    import os

    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Probe:
    """A node in the test process that hears gap, plant_events, controller_status and /diagnostics."""

    def __init__(self, ros_context: Any, name: str = "test_probe") -> None:
        self.node = rclpy.create_node(name, context=ros_context)
        self.gaps: list[int] = []
        self.events: list[PlantEvent] = []
        self.statuses: list[ControllerStatus] = []
        self.diagnostics: list[DiagnosticArray] = []
        subscription(self.node, GAP, self._on_gap, raw=True)
        self._event_sub = subscription(self.node, PLANT_EVENTS, self.events.append)
        subscription(self.node, CONTROLLER_STATUS, self.statuses.append)
        subscription(self.node, DIAGNOSTICS, self.diagnostics.append)
        self.executor = make_executor(ros_context)
        self.executor.add_node(self.node)

    def _on_gap(self, data: bytes) -> None:
        self.gaps.append(GAP.wire.decode(data).sample_index)

    def wait_for(self, done: Callable[[], bool], timeout_s: float = EVENT_TIMEOUT_S) -> bool:
        return spin_until(self.executor, done, timeout_s=timeout_s)

    def hears_plant_events(self) -> bool:
        """The plant's plant_events writer is matched to this probe. Wait on it before provoking an event
        that ends the plant: a probe that discovers the plant only after it exited never gets the
        event (transient-local history lives in the writer), and hearing the controller's statuses
        does not mean this probe has matched the plant yet (seen once on a loaded machine)."""
        return self._event_sub.get_publisher_count() >= 1

    def wait_for_event(self, kind: int, timeout_s: float = EVENT_TIMEOUT_S) -> PlantEvent | None:
        self.wait_for(lambda: any(e.kind == kind for e in self.events), timeout_s)
        return next((e for e in self.events if e.kind == kind), None)

    def wait_for_exit(self, proc: subprocess.Popen, timeout_s: float = EVENT_TIMEOUT_S) -> int | None:
        """Spin (so this node keeps hearing) until ``proc`` exits; its status, or None."""
        self.wait_for(lambda: proc.poll() is not None, timeout_s)
        return proc.poll()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def python_module(module: str, *args: str) -> list[str]:
    return [sys.executable, "-m", module, *args]
