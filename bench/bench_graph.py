"""Closed-loop lock-step throughput: ROS graph in one process, across two processes, ROS-free runner.

Figures are steps (samples) per second of wall time, each against the bare two-message rclpy
lock-step loop (message objects) measured in the same run; the note gives the multiple of real time.
Usage: python bench/bench_graph.py [--seconds S]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from maglev_experiments.cli.up import executable
from maglev_experiments.rig.graph import GraphOptions, run_graph
from maglev_experiments.simulation.compiled import compile_loop
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.graph_contract import DATA_QOS
from maglev_plant.models import load_model
from maglev_plant.plant_node import PlantNode
from maglev_plant.ros_spin import make_executor, spin_until

from figures import Figure, print_table

RATE_HZ = 1000.0


def bare_lockstep(seconds: float, *, in_cpp: bool = True, float64: bool = False) -> float:
    """Steps/s of the bare rclpy lock-step loop: a "plant" node publishes a GapMeasurement (a message
    object), a "controller" node answers each with a CoilCommand, whose arrival sends the next gap.

    The ceiling the graph is measured against: the same two messages a sample, nothing else.
    ``in_cpp``: spun as the graph spins (``spin_until`` with a wake future: every event in C++);
    else one ``spin_once`` an event from Python. ``float64``: std_msgs/Float64 both ways, depth 10
    (the cheapest message rclpy moves: what a sample costs rclpy with no message of ours).
    """
    from maglev_interfaces.msg import CoilCommand, GapMeasurement
    from rclpy.task import Future
    from std_msgs.msg import Float64

    def gap_msg(index: int) -> Any:
        return Float64(data=float(index)) if float64 else GapMeasurement(sample_index=index, gap_m=[0.005],
                                                                          in_range=[True])

    def command_for(msg: Any) -> Any:
        return msg if float64 else CoilCommand(sample_index=msg.sample_index, value=[0.0])

    def index_of(msg: Any) -> int:
        return int(msg.data) if float64 else int(msg.sample_index)

    gap_type, command_type, qos = (Float64, Float64, 10) if float64 else (GapMeasurement, CoilCommand, DATA_QOS)
    ctx = Context()
    rclpy.init(context=ctx)
    plant = rclpy.create_node("bare_plant", context=ctx)
    ctrl = rclpy.create_node("bare_controller", context=ctx)
    pub_gap = plant.create_publisher(gap_type, "bare_gap", qos)
    pub_cmd = ctrl.create_publisher(command_type, "bare_command", qos)
    steps, finished = [0], Future[bool]()
    t_end = [float("inf")]

    def on_command(msg: Any) -> None:
        steps[0] += 1
        if time.perf_counter() >= t_end[0]:
            finished.set_result(True)
            return
        pub_gap.publish(gap_msg(index_of(msg) + 1))

    ctrl.create_subscription(gap_type, "bare_gap", lambda msg: pub_cmd.publish(command_for(msg)), qos)
    plant.create_subscription(command_type, "bare_command", on_command, qos)
    ex = make_executor(ctx)
    ex.add_node(plant)
    ex.add_node(ctrl)
    spin_until(ex, lambda: pub_gap.get_subscription_count() > 0 and pub_cmd.get_subscription_count() > 0,
               timeout_s=10)
    t0 = time.perf_counter()
    t_end[0] = t0 + seconds
    pub_gap.publish(gap_msg(0))
    spin_until(ex, finished.done, wake=finished if in_cpp else None)
    rate = steps[0] / (time.perf_counter() - t0)
    ex.shutdown()
    ctx.try_shutdown()
    return rate


def pin(cpus: set[int] | None) -> None:
    """Run this process (and every thread it starts from now on) on ``cpus`` only (None: leave it)."""
    if cpus is not None:
        os.sched_setaffinity(0, cpus)


def cpu_set(text: str | None) -> set[int] | None:
    """``"0,1"`` -> {0, 1}; None or "" -> None."""
    return {int(c) for c in text.split(",")} if text else None


@contextmanager
def beside_a_peer(command: list[str], cpus: set[int] | None, peer_cpus: set[int] | None) -> Iterator[Context]:
    """A fresh rclpy context in this process, run on ``cpus``, with ``command`` in a process of its own on
    ``peer_cpus`` (None: any CPU); afterwards the context is shut down and the peer stopped by its pid."""
    pin(cpus)
    peer = subprocess.Popen(command, preexec_fn=None if peer_cpus is None else lambda: pin(peer_cpus))
    ctx = Context()
    try:
        rclpy.init(context=ctx)
        yield ctx
    finally:
        ctx.try_shutdown()
        peer.terminate()
        peer.wait(timeout=10)


def bare_echo(seconds: float) -> None:
    """The "controller" half of :func:`bare_two_processes`, in a process of its own: answer every
    GapMeasurement on ``bare_gap`` with a CoilCommand on ``bare_command``, spun in C++, for ``seconds``."""
    from maglev_interfaces.msg import CoilCommand, GapMeasurement
    from rclpy.task import Future

    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bare_echo", context=ctx)
    pub = node.create_publisher(CoilCommand, "bare_command", DATA_QOS)
    node.create_subscription(GapMeasurement, "bare_gap",
                             lambda msg: pub.publish(CoilCommand(sample_index=msg.sample_index, value=[0.0])), DATA_QOS)
    ex = make_executor(ctx)
    ex.add_node(node)
    spin_until(ex, lambda: False, timeout_s=seconds, wake=Future())
    ex.shutdown()
    ctx.try_shutdown()


def bare_two_processes(seconds: float, cpus: set[int] | None = None, echo_cpus: set[int] | None = None) -> float:
    """Steps/s of the bare lock-step loop with its two halves in two processes: what rclpy and Fast DDS
    alone cost per sample across processes (the ceiling of every two-process row). ``cpus`` /
    ``echo_cpus``: the CPUs each half runs on (None: any); the environment (Fast DDS's) is inherited."""
    import sys

    from maglev_interfaces.msg import CoilCommand, GapMeasurement
    from rclpy.task import Future

    with beside_a_peer([sys.executable, __file__, "--bare-echo", f"{seconds + 30:g}"], cpus, echo_cpus) as ctx:
        node = rclpy.create_node("bare_plant_alone", context=ctx)
        pub = node.create_publisher(GapMeasurement, "bare_gap", DATA_QOS)
        steps, finished, t_end = [0], Future[bool](), [float("inf")]

        def on_command(msg: Any) -> None:
            steps[0] += 1
            if time.perf_counter() >= t_end[0]:
                finished.set_result(True)
                return
            pub.publish(GapMeasurement(sample_index=msg.sample_index + 1, gap_m=[0.005], in_range=[True]))

        node.create_subscription(CoilCommand, "bare_command", on_command, DATA_QOS)
        ex = make_executor(ctx)
        ex.add_node(node)
        spin_until(ex, lambda: pub.get_subscription_count() > 0 and node.count_publishers("bare_command") > 0,
                   timeout_s=30)
        spin_until(ex, lambda: False, timeout_s=0.5)  # both halves matched both ways
        t0 = time.perf_counter()
        t_end[0] = t0 + seconds
        pub.publish(GapMeasurement(sample_index=0, gap_m=[0.005], in_range=[True]))
        spin_until(ex, finished.done, timeout_s=seconds + 10, wake=finished)
        rate = steps[0] / (time.perf_counter() - t0)
        ex.shutdown()
    return rate


def in_process(seconds: float, publish_state: bool, model: str = "ball_inoue", controller: str = "pd",
               settings: dict[str, float | str] | None = None, local_inputs: bool = True) -> float:
    """``maglev up``'s one-process graph; ``local_inputs``: the controller takes gap and coil_current
    from the plant's publishers (its default), else through DDS."""
    run = run_graph(GraphOptions(model=model, controller=controller, duration_s=seconds, rate_hz=RATE_HZ,
                                 record_gaps=False, publish_state=publish_state,
                                 controller_settings=dict(settings or {}), local_inputs=local_inputs))
    return run.steps_per_s


def plate_rows(seconds: float) -> list[tuple[str, float]]:
    """The five-channel plate (15 states, 10 measurements, 5 commands) under LQR and under mu."""
    import tempfile
    from pathlib import Path

    from maglev_control.robust.synthesis import design_controller_file

    lqr: dict[str, float | str] = {"lqr.q_gap": 1.0, "lqr.q_velocity": 1.0, "lqr.q_current": 1.0, "lqr.r": 1.0}
    rows = [("plate, lock-step, one process, LQR (Q = I, R = I)",
             in_process(seconds, True, "plate_hasegawa", "lqr", lqr))]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "plate_mu.npz"
        if design_controller_file("hasegawa2006", "dk", path, max_iter=1)["success"]:
            rows.append(("plate, lock-step, one process, mu (controller file)",
                         in_process(seconds, True, "plate_hasegawa", "mu", {"mu.controller_file": str(path)})))
    return rows


def cross_process(seconds: float, cpus: set[int] | None = None, controller_cpus: set[int] | None = None) -> float:
    """Plant here, controller in its own process (the installed executable); ``cpus`` /
    ``controller_cpus``: the CPUs each runs on (None: any)."""
    controller = [executable("maglev_control", "controller"), "--ros-args", "-p", f"rate_hz:={RATE_HZ}",
                  "--log-level", "warn"]
    with beside_a_peer(controller, cpus, controller_cpus) as ctx:
        plant = PlantNode(context=ctx, parameter_overrides=[Parameter("duration_s", value=seconds + 0.5),
                                                            Parameter("rate_hz", value=RATE_HZ)])
        ex = make_executor(ctx)
        ex.add_node(plant)
        spin_until(ex, lambda: plant.sim.index >= int(0.5 * RATE_HZ), timeout_s=30)  # discovery and warm-up
        k0, t0 = plant.sim.index, time.perf_counter()
        spin_until(ex, lambda: plant.finished, wake=plant.finished_future)  # as the plant process spins
        rate = (plant.sim.index - k0) / (time.perf_counter() - t0)
        ex.shutdown()
        plant.destroy_node()
    return rate


def ros_free(seconds: float) -> tuple[float, float]:
    model = load_model("ball_inoue")
    ctrl = design(model, "pd", RATE_HZ)
    t0 = time.perf_counter()
    run_loop(model, ctrl, rate_hz=RATE_HZ, duration_s=2.0)
    python_rate = 2.0 * RATE_HZ / (time.perf_counter() - t0)
    loop = compile_loop(model, ctrl)
    loop.run(RATE_HZ, 1.0)  # compile
    n_s = 100.0
    t0 = time.perf_counter()
    loop.run(RATE_HZ, n_s)
    compiled_rate = n_s * RATE_HZ / (time.perf_counter() - t0)
    return python_rate, compiled_rate


def up_separate(seconds: float) -> float:
    """Samples per wall second of ``maglev up --processes separate``, start-up included (what a user waits)."""
    import sys

    out = subprocess.run([sys.executable, "-m", "maglev_experiments.cli.main", "up", "--processes", "separate",
                          "--duration", f"{seconds:g}", "--rate", f"{RATE_HZ:g}", "--json"],
                         capture_output=True, text=True, timeout=600, check=True).stdout
    result = json.loads(out[out.index("{"):])
    return float(result["samples"]) / float(result["wall_s"])


BASELINE = "bare lock-step loop, message objects"


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__)
    # 30 s of plant time (about 3 s of wall time in one process): the graph's own discovery and matching
    # (0.3-0.5 s, inside a run's wall time) is then a tenth of the figure, as in `maglev up --duration 30`.
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per graph measurement")
    parser.add_argument("--bare-echo", type=float, default=None, help=argparse.SUPPRESS)  # (a half's process)
    parser.add_argument("--bare-two", type=float, default=None,
                        help="only the bare two-process loop for this many seconds; print its steps/s as JSON")
    parser.add_argument("--cpus", default=None, help="with --bare-two / --cross: run on these CPUs (0,1)")
    parser.add_argument("--echo-cpus", default=None, help="with --bare-two / --cross: the other process's CPUs")
    parser.add_argument("--cross", type=float, default=None,
                        help="only plant + controller in two processes for this many plant seconds; print JSON")
    args, _ = parser.parse_known_args(argv)
    if args.bare_echo is not None:
        bare_echo(args.bare_echo)
        return []
    if args.cross is not None:
        print(json.dumps({"steps_per_s": cross_process(args.cross, cpu_set(args.cpus), cpu_set(args.echo_cpus))}))
        return []
    if args.bare_two is not None:
        print(json.dumps({"steps_per_s": bare_two_processes(args.bare_two, cpu_set(args.cpus),
                                                            cpu_set(args.echo_cpus))}))
        return []
    ceiling = bare_lockstep(2.0, in_cpp=True)
    rows = [("bare lock-step loop, message objects, spin_once", bare_lockstep(2.0, in_cpp=False)),
            ("bare lock-step loop, std_msgs/Float64", bare_lockstep(2.0, float64=True)),
            ("bare lock-step loop, message objects, two processes", bare_two_processes(2.0))]
    rows.append(("lock-step, one process, all topics", in_process(args.seconds, True)))
    rows.append(("lock-step, one process, no plant_state", in_process(args.seconds, False)))
    rows.append(("lock-step, one process, all topics, controller inputs through DDS",
                 in_process(args.seconds, True, local_inputs=False)))
    rows.append(("lock-step, plant + controller in two processes", cross_process(args.seconds)))
    rows.append(("maglev up --processes separate (start-up included)", up_separate(args.seconds)))
    rows.extend(plate_rows(args.seconds))
    py_rate, c_rate = ros_free(args.seconds)
    rows.append(("ROS-free runner, Python loop (same cores as nodes)", py_rate))
    rows.append(("ROS-free runner, compiled loop (numba)", c_rate))
    return [Figure("bench_graph", name, rate, "steps/s", BASELINE, ceiling,
                   note=f"{rate / RATE_HZ:,.1f}x real time at {RATE_HZ:g} Hz") for name, rate in rows]


if __name__ == "__main__":
    shown = main()
    if shown:
        print_table(shown)
