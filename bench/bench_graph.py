"""Closed-loop lock-step throughput: ROS graph in one process, across two processes, ROS-free runner.

Figures are steps (samples) per second of wall time; ratios are against real time at the
sample rate and against the bare two-message rclpy loop measured in the same run.
Usage: python bench/bench_graph.py [--seconds S]
"""

from __future__ import annotations

import argparse
import subprocess
import time

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from maglev_experiments.cli.up import executable
from maglev_experiments.rig.graph import GraphOptions, run_graph
from maglev_experiments.simulation.compiled import compile_loop
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.models import load_model
from maglev_plant.plant_node import PlantNode
from maglev_plant.ros_spin import make_executor, spin_until

RATE_HZ = 1000.0


def bare_ping_pong(seconds: float) -> float:
    """Round trips/s of two Float64 topics between two nodes (the rclpy ceiling here)."""
    ctx = Context()
    rclpy.init(context=ctx)
    a = rclpy.create_node("ping", context=ctx)
    b = rclpy.create_node("pong", context=ctx)
    pub_a = a.create_publisher(Float64, "ping", 10)
    pub_b = b.create_publisher(Float64, "pong", 10)
    count = [0]
    b.create_subscription(Float64, "ping", lambda m: pub_b.publish(m), 10)

    def on_pong(m: Float64) -> None:
        count[0] += 1
        pub_a.publish(m)

    a.create_subscription(Float64, "pong", on_pong, 10)
    ex = make_executor(ctx)
    ex.add_node(a)
    ex.add_node(b)
    pub_a.publish(Float64(data=1.0))
    t0 = time.perf_counter()
    spin_until(ex, lambda: time.perf_counter() - t0 > seconds)
    rate = count[0] / (time.perf_counter() - t0)
    ex.shutdown()
    ctx.try_shutdown()
    return rate


def in_process(seconds: float, publish_state: bool, model: str = "ball_inoue", controller: str = "pd",
               settings: dict[str, float | str] | None = None) -> float:
    run = run_graph(GraphOptions(model=model, controller=controller, duration_s=seconds, rate_hz=RATE_HZ,
                                 record_gaps=False, publish_state=publish_state,
                                 controller_settings=dict(settings or {})))
    return run.steps_per_s


def plate_rows(seconds: float) -> list[tuple[str, float]]:
    """The five-channel plate (15 states, 10 measurements, 5 commands) under LQR and under mu."""
    import tempfile
    from pathlib import Path

    from maglev_control.robust.synthesis import design_controller_file

    lqr = {"lqr.q_gap": 1.0, "lqr.q_velocity": 1.0, "lqr.q_current": 1.0, "lqr.r": 1.0}
    rows = [("plate, lock-step, one process, LQR (Q = I, R = I)",
             in_process(seconds, True, "plate_hasegawa", "lqr", lqr))]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "plate_mu.npz"
        if design_controller_file("hasegawa2006", "dk", path, max_iter=1)["success"]:
            rows.append(("plate, lock-step, one process, mu (controller file)",
                         in_process(seconds, True, "plate_hasegawa", "mu", {"mu.controller_file": str(path)})))
    return rows


def cross_process(seconds: float) -> float:
    """Plant here, controller in its own process (the installed executable)."""
    ctrl = subprocess.Popen([executable("maglev_control", "controller"), "--ros-args", "-p", f"rate_hz:={RATE_HZ}",
                             "--log-level", "warn"])
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        plant = PlantNode(context=ctx, parameter_overrides=[Parameter("duration_s", value=seconds + 0.5),
                                                            Parameter("rate_hz", value=RATE_HZ)])
        ex = make_executor(ctx)
        ex.add_node(plant)
        spin_until(ex, lambda: plant.sim.index >= int(0.5 * RATE_HZ), timeout_s=30)  # discovery and warm-up
        k0, t0 = plant.sim.index, time.perf_counter()
        spin_until(ex, lambda: plant.finished, timeout_s=120)
        rate = (plant.sim.index - k0) / (time.perf_counter() - t0)
        ex.shutdown()
        plant.destroy_node()
    finally:
        ctx.try_shutdown()
        ctrl.terminate()
        ctrl.wait(timeout=10)
    return rate


def ros_free(seconds: float) -> tuple[float, float]:
    model = load_model("ball_inoue")
    ctrl = design(model, "pd", RATE_HZ)
    t0 = time.perf_counter()
    run_loop(model, ctrl, rate_hz=RATE_HZ, duration_s=min(seconds, 2.0))
    python_rate = min(seconds, 2.0) * RATE_HZ / (time.perf_counter() - t0)
    loop = compile_loop(model, ctrl)
    loop.run(RATE_HZ, 1.0)  # compile
    n_s = 100.0
    t0 = time.perf_counter()
    loop.run(RATE_HZ, n_s)
    compiled_rate = n_s * RATE_HZ / (time.perf_counter() - t0)
    return python_rate, compiled_rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds per graph measurement")
    args, _ = parser.parse_known_args()
    ceiling = bare_ping_pong(2.0)
    rows = [("bare rclpy Float64 ping-pong (round trips/s)", ceiling)]
    rows.append(("lock-step, one process, all topics", in_process(args.seconds, True)))
    rows.append(("lock-step, one process, no plant_state", in_process(args.seconds, False)))
    rows.append(("lock-step, plant + controller in two processes", cross_process(args.seconds)))
    rows.extend(plate_rows(args.seconds))
    py_rate, c_rate = ros_free(args.seconds)
    rows.append(("ROS-free runner, Python loop (same cores as nodes)", py_rate))
    rows.append(("ROS-free runner, compiled loop (numba)", c_rate))
    print(f"{'measurement':55s} {'steps/s':>12s} {'x real time':>12s} {'/ ping-pong':>12s}")
    for name, rate in rows:
        print(f"{name:55s} {rate:12,.0f} {rate / RATE_HZ:12.1f} {rate / ceiling:12.2f}")


if __name__ == "__main__":
    main()
