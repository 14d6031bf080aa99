"""``maglev up`` (plant + controller) and ``maglev demo``."""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from typing import Any

import numpy as np
from ament_index_python.packages import get_package_prefix

from maglev_experiments.cli.common import CliError, emit, parse_settings, progress
from maglev_experiments.graph import GraphOptions, run_graph


def executable(package: str, name: str) -> str:
    """Path of an installed node executable (where ``ros2 run`` would look)."""
    path = os.path.join(get_package_prefix(package), "lib", package, name)
    if not os.access(path, os.X_OK):
        raise CliError(f"{path} is not installed; run 'make setup'")
    return path


def node_commands(options: GraphOptions) -> list[list[str]]:
    """Command lines of the plant and controller processes (``--ros-args -p name:=value``)."""
    def p(name: str, value: Any) -> list[str]:
        if isinstance(value, bool):
            value = str(value).lower()
        return ["-p", f"{name}:={value}"]

    common = p("model", options.model) + p("params", options.params or "''") + p("rate_hz", float(options.rate_hz))
    plant = [executable("maglev_plant", "plant"), "--ros-args", *common, *p("mode", options.mode),
             *p("duration_s", float(options.duration_s)), *p("initial_gap_offset_m", options.initial_gap_offset_m)]
    ctrl = [executable("maglev_control", "controller"), "--ros-args", *common, *p("controller", options.controller)]
    for k, v in options.controller_settings.items():
        ctrl += p(k, v if isinstance(v, str | bool) else float(v))
    return [plant, ctrl]


def refuse_if_a_plant_runs(listen_s: float = 3.0) -> None:
    """CliError if a live plant publishes ``gap`` on this domain (two plants break each other's lock-step).

    Listening is the test, not the node list: discovery keeps a plant that was killed listed for its
    lease time, and node names arrive later than the topic match (1.7 s measured on this machine),
    while a live plant is heard within ``listen_s`` (a lock-step plant re-sends its last sample every
    0.25 s while it waits). An empty domain costs the full ``listen_s``.
    """
    import rclpy
    from maglev_interfaces.msg import GapMeasurement
    from rclpy.context import Context

    from maglev_plant.plant_node import DATA_QOS
    from maglev_plant.ros_spin import make_executor, spin_until

    context = Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("maglev_up_probe", context=context)
        executor = make_executor(context)
        executor.add_node(node)
        heard: list[bool] = []
        node.create_subscription(GapMeasurement, "gap", lambda _data: heard.append(True), DATA_QOS, raw=True)
        spin_until(executor, lambda: bool(heard), timeout_s=listen_s)
        if heard:
            domain = os.environ.get("ROS_DOMAIN_ID", "0")
            raise CliError(f"a maglev_plant already runs on ROS_DOMAIN_ID={domain}: one rig per domain "
                           "(stop it, or start this one with another ROS_DOMAIN_ID)")
    finally:
        context.try_shutdown()


def up_separate(options: GraphOptions) -> dict[str, Any]:
    """Start the plant and controller as two processes; wait for the plant to finish its run."""
    plant_cmd, ctrl_cmd = node_commands(options)
    started = time.perf_counter()
    ctrl = subprocess.Popen(ctrl_cmd)
    plant = subprocess.Popen(plant_cmd)
    try:
        plant_rc = plant.wait()
    except KeyboardInterrupt:
        plant.send_signal(signal.SIGINT)
        plant_rc = plant.wait()
    finally:
        ctrl.send_signal(signal.SIGINT)
        try:
            ctrl.wait(timeout=5)
        except subprocess.TimeoutExpired:
            ctrl.kill()
    wall = time.perf_counter() - started
    return {"processes": "separate", "plant_exit": plant_rc, "wall_s": wall,
            "samples": round(options.duration_s * options.rate_hz)}


def up_inprocess(options: GraphOptions, show_progress: bool) -> dict[str, Any]:
    t0 = time.monotonic()
    last = [0.0]

    def on_progress(t_s: float, total_s: float) -> None:
        now = time.monotonic()
        if show_progress and now - last[0] > 0.2:
            last[0] = now
            progress("simulating", t_s, total_s, started_s=t0, now_s=now)

    run = run_graph(options, on_progress=on_progress)
    if show_progress:
        progress("simulating", 1, 1, started_s=t0, now_s=time.monotonic())
    gap = run.gap_m
    return {"processes": "one", "samples": run.samples, "wall_s": run.wall_s, "steps_per_s": run.steps_per_s,
            "faulted": run.faulted, "final_gap_m": float(gap[-1]) if gap.size else None,
            "max_gap_deviation_m": float(np.max(np.abs(gap - gap[0]))) if gap.size else None}


def _options(args: argparse.Namespace) -> GraphOptions:
    settings = parse_settings(args.set)
    return GraphOptions(model=args.model, params=args.params or "", controller=args.controller, rate_hz=args.rate,
                        mode=args.mode, duration_s=args.duration, controller_settings=settings,
                        initial_gap_offset_m=args.initial_offset_mm * 1e-3)


def _handle_up(args: argparse.Namespace) -> int:
    options = _options(args)
    refuse_if_a_plant_runs()
    if args.processes == "separate":
        result = up_separate(options)
    else:
        result = up_inprocess(options, show_progress=not args.json and sys.stderr.isatty())
    emit(result, args.json, lambda r: "\n".join(f"{k}: {v}" for k, v in r.items()))
    return 1 if result.get("faulted") or result.get("plant_exit", 0) else 0


def add_graph_arguments(p: argparse.ArgumentParser, *, duration_default: float) -> None:
    p.add_argument("--model", default="ball_inoue", help="plant model: ball_inoue | ball_hata | plate_hasegawa")
    p.add_argument("--params", default=None, help="parameter set name or YAML file")
    p.add_argument("--controller", default="pd", help="initial control law (pd, lqr, ...)")
    p.add_argument("--set", action="append", metavar="LAW.SETTING=VALUE",
                   help="law setting (SI units, see 'maglev param list'), e.g. pd.kp=1400 or mu.controller_file=k.npz")
    p.add_argument("--rate", type=float, default=1000.0, help="sample rate, Hz")
    p.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep",
                   help="lockstep: deterministic, as fast as the graph goes; realtime: wall-clock timer")
    p.add_argument("--duration", type=float, default=duration_default, help="simulated time, s")
    p.add_argument("--initial-offset-mm", type=float, default=0.0, help="initial gap minus set point, mm")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "up", help="bring up plant + controller (one process, or --processes separate)",
        description="Brings up the plant and controller nodes and runs them for --duration s of plant time. "
        "While it runs, 'maglev controller set NAME' from another shell switches the law.")
    add_graph_arguments(p, duration_default=5.0)
    p.add_argument("--processes", choices=("one", "separate"), default="one",
                   help="one process (EventsExecutor) or the installed plant/controller executables")
    p.set_defaults(handler=_handle_up)
    from maglev_experiments.cli import demo

    demo.add_parser(subparsers)
