"""``maglev up``: plant + controller, in one process or as the installed executables."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any, TypedDict

import numpy as np
from ament_index_python.packages import get_package_prefix

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    CliError,
    check_law_settings,
    count,
    emit,
    load_plant,
    parse_settings,
    progress_option,
    real,
    split_law_settings,
)
from maglev_experiments.cli.view import rig_view, rig_view_options
from maglev_experiments.progress import ProgressLine, progress_enabled
from maglev_experiments.rig.graph import GraphOptions, run_graph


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
             *p("duration_s", float(options.duration_s)), *p("initial_gap_offset_m", options.initial_gap_offset_m),
             *p("state_decimation", int(options.state_decimation))]
    ctrl = [executable("maglev_control", "controller"), "--ros-args", *common, *p("controller", options.controller)]
    for k, v in options.controller_settings.items():
        ctrl += p(k, v if isinstance(v, str | bool) else float(v))
    return [plant, ctrl]


class RigBusyError(CliError):
    """Another plant holds the rig (domain + namespace): exit status 3."""

    exit_code = 3


class _Discovery(TypedDict):
    """What :func:`refuse_if_a_plant_runs` has discovered so far (times: ``time.monotonic()``, s)."""

    seen: tuple[frozenset[tuple[str, str]], int] | None  # (node names and namespaces, claim writers)
    changed: float  # when ``seen`` last changed
    writer_since: float | None  # when a claim writer was first seen


def _busy_message(holder: str) -> str:
    domain = os.environ.get("ROS_DOMAIN_ID", "0")
    return (f"a maglev_plant already runs on ROS_DOMAIN_ID={domain}: {holder}; one rig per domain "
            "(stop it, or start this one with another ROS_DOMAIN_ID)")


def refuse_if_a_plant_runs(min_s: float = 1.5, settle_s: float = 0.5, max_s: float = 6.0) -> None:
    """RigBusyError if a live plant holds the rig's claim on this domain (``rig_claim``, transient-local).

    A fast path, not the guarantee. It waits on discovery: until a claim arrives (busy), or the
    domain has been listened to for ``min_s`` and nothing new was discovered for ``settle_s``
    (then free); a claim writer that is discovered but sends nothing within the claim lease is a
    dead plant's. So a busy domain answers as soon as discovery matches, and a loaded machine whose
    discovery is still turning up nodes is waited for, up to ``max_s``. If the plant is discovered
    later still, the plant this command starts hears the older claim itself and refuses within a
    claim period (:mod:`maglev_plant.rig_claim`), with the same message and exit status.
    """
    import rclpy
    from rclpy.context import Context

    from maglev_plant.graph_contract import RIG_CLAIM
    from maglev_plant.rig_claim import LEASE_S
    from maglev_plant.rig_claim_ros import ClaimWatcher
    from maglev_plant.ros_spin import make_executor, spin_until

    context = Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("maglev_up_probe", context=context)
        watcher = ClaimWatcher(node, lambda _keeper, _intruder: None)
        executor = make_executor(context)
        executor.add_node(node)
        started = time.monotonic()
        state: _Discovery = {"seen": None, "changed": started, "writer_since": None}

        def settled() -> bool:
            if watcher.live_claims():
                return True
            now = time.monotonic()
            seen = (frozenset(node.get_node_names_and_namespaces()), node.count_publishers(RIG_CLAIM.name))
            if seen != state["seen"]:
                state["seen"], state["changed"] = seen, now
            if seen[1] > 0:  # a claim writer is known: its claim follows at once unless it is dead
                writer_since = state["writer_since"] = state["writer_since"] or now
                if now - writer_since < LEASE_S:
                    return False
            return now - started >= min_s and now - state["changed"] >= settle_s

        spin_until(executor, settled, timeout_s=max_s)
        live = watcher.live_claims()
        if live:
            raise RigBusyError(_busy_message(live[0].describe()))
    finally:
        context.try_shutdown()


def _stop_children(procs: list[subprocess.Popen], within_s: float = 1.0) -> None:
    """SIGINT each child still running, then SIGKILL what is left after ``within_s``."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + within_s
    for p in procs:
        try:
            p.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def up_separate(options: GraphOptions) -> dict[str, Any]:
    """Start the plant and controller as two processes; wait for the plant to finish its run.

    A SIGINT / SIGTERM to this command is passed on to both (each stops within its own deadline).
    """
    from maglev_plant import process

    plant_cmd, ctrl_cmd = node_commands(options)
    started = time.perf_counter()
    procs: list[subprocess.Popen] = []
    with process.flag_only() as stop:
        try:
            procs.append(subprocess.Popen(ctrl_cmd))
            plant = subprocess.Popen(plant_cmd, stdout=subprocess.PIPE, text=True)
            procs.append(plant)
            while plant.poll() is None and not (stop is not None and stop.requested):
                try:
                    plant.wait(timeout=0.05)
                except subprocess.TimeoutExpired:
                    pass
        finally:
            _stop_children(procs[::-1])
    out = plant.stdout.read() if plant.stdout is not None else ""
    result: dict[str, Any] = {"processes": "separate", "plant_exit": plant.returncode,
                              "wall_s": time.perf_counter() - started,
                              "stopped": bool(stop is not None and stop.requested)}
    for line in out.splitlines():
        if line.startswith("{"):
            result.update(json.loads(line))
    if "samples" in result:  # start-up included: the rate a user waits for
        result["steps_per_s"] = result["samples"] / result["wall_s"]
    return result


def up_inprocess(options: GraphOptions, show_progress: bool,
                 view: Callable[[Any], list[Any]] | None = None) -> dict[str, Any]:
    """The one-process graph; ``view``: its Foxglove view's ``nodes(context)`` (``cli.view.rig_view``:
    ``maglev view`` in the rig's process, per-sample topics taken from their publishers, not DDS)."""
    bar = ProgressLine(enabled=True) if show_progress else None

    def on_progress(t_s: float, total_s: float) -> None:
        if bar is not None:
            bar.update(f"{options.mode} {options.rate_hz:g} Hz", t_s, total_s)

    run = run_graph(options, on_progress=on_progress, extra_nodes=view, wait_for_force=False)
    if "already holds this rig" in run.fault:
        raise RigBusyError(_busy_message(run.fault.split(": ", 1)[1].split(";")[0]))
    if bar is not None:
        bar.finish(f"{options.model} + {options.controller}, {options.mode}: {run.samples} samples "
                   f"({run.samples / options.rate_hz:g} s of plant time) in {run.wall_s:.1f} s"
                   + (" (stopped by a signal)" if run.stopped else ""))
    gap = run.gap_m
    result: dict[str, Any] = {
        "processes": "one", "samples": run.samples, "wall_s": run.wall_s, "steps_per_s": run.steps_per_s,
        "faulted": run.faulted, "fault": run.fault, "stopped": run.stopped,
        "final_gap_m": float(gap[-1]) if gap.size else None,
        "max_gap_deviation_m": float(np.max(np.abs(gap - gap[0]))) if gap.size else None}
    if run.realtime is not None:
        result["realtime"] = run.realtime
    return result


def _options(args: argparse.Namespace) -> GraphOptions:
    """The rig of the command line, checked before anything starts (errors name the option)."""
    settings = parse_settings(args.set)
    plant = load_plant(args.model, args.params or None)
    check_law_settings(plant, args.controller, split_law_settings(settings)[1])
    offset_m = args.initial_offset_mm * 1e-3
    gap_m = float(plant.gaps_m(plant.displaced_state(plant.equilibrium()[0], offset_m))[0])
    contact, drop = getattr(plant.params, "contact_gap_m", None), getattr(plant.params, "drop_gap_m", None)
    if contact is not None and drop is not None and not contact < gap_m < drop:
        raise CliError(f"--initial-offset-mm {args.initial_offset_mm:g}: puts the gap at {gap_m * 1e3:.3f} mm, "
                       f"outside ({contact * 1e3:g}, {drop * 1e3:g}) mm between the magnet and the catcher")
    return GraphOptions(model=args.model, params=args.params or "", controller=args.controller, rate_hz=args.rate,
                        mode=args.mode, duration_s=args.duration, controller_settings=settings,
                        initial_gap_offset_m=args.initial_offset_mm * 1e-3, state_decimation=args.state_decimation)


def _handle_up(args: argparse.Namespace) -> int:
    view = rig_view(args)
    if view is not None and args.processes == "separate":
        raise CliError("--view serves from the rig's process: use --processes one, or 'maglev view' beside it")
    options = _options(args)
    refuse_if_a_plant_runs()
    if args.processes == "separate":
        result = up_separate(options)
    else:
        result = up_inprocess(options, show_progress=progress_enabled(), view=view)
    realtime = result.get("realtime")
    if realtime and not realtime.get("holds_rate", True):
        print(f"maglev up: this machine could not hold {realtime['rate_hz']:g} Hz in real time "
              f"({realtime['achieved_rate_hz']:.0f} samples/s at the end, {realtime['overruns']} of "
              f"{realtime['samples']} samples late by more than a period)", file=sys.stderr)
    if result.get("plant_exit") == 3:
        raise RigBusyError("the plant stopped with a fault (see its log above)")
    emit(result, args.json, lambda r: "\n".join(f"{k}: {v}" for k, v in r.items()))
    late = bool(realtime and not realtime.get("holds_rate", True))  # a run that did not keep real time failed
    return 1 if result.get("faulted") or result.get("plant_exit", 0) or late else 0


def add_graph_arguments(p: argparse.ArgumentParser, *, duration_default: float) -> None:
    p.add_argument("--model", default="ball_inoue", help="plant model: ball_inoue | ball_hata | plate_hasegawa")
    p.add_argument("--params", default=None, help="parameter set name or YAML file")
    p.add_argument("--controller", default="pd", help="initial control law (pd, lqr, ...)")
    p.add_argument("--set", action="append", metavar="LAW.SETTING=VALUE",
                   help="law setting (SI units, see 'maglev param list'), e.g. pd.kp=1400 or mu.controller_file=k.npz")
    p.add_argument("--rate", type=real("Hz", gt=0), default=1000.0, help="sample rate, Hz")
    p.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep",
                   help="lockstep: deterministic, as fast as the graph goes; realtime: wall-clock timer")
    p.add_argument("--duration", type=real("s", gt=0), default=duration_default, help="simulated time, s")
    p.add_argument("--initial-offset-mm", type=real("mm"), default=0.0, help="initial gap minus set point, mm")
    p.add_argument("--state-decimation", type=count(1, what="samples"), default=1, metavar="N",
                   help="publish plant_state and /clock on every N-th sample only (gap and coil_current: every "
                        "sample); 1 = every sample")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    progress_option(p)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "up", help=help_of("up"),
        description="Brings up the plant and controller nodes and runs them for --duration s of plant time. "
        "While it runs, 'maglev controller set NAME' from another shell switches the law. Refuses (exit 3) "
        "to start beside a live plant on the domain. With --mode realtime the JSON ends with the realtime "
        "accounting (samples, overruns, max_lateness_s), and a rate the machine cannot hold exits 1.")
    add_graph_arguments(p, duration_default=5.0)
    p.add_argument("--processes", choices=("one", "separate"), default="one",
                   help="one process (EventsExecutor) or the installed plant/controller executables")
    rig_view_options(p)
    p.set_defaults(handler=_handle_up)
