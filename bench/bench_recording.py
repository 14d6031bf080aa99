"""Recording throughput: messages/s the recorder writes with nothing lost, against the graph's own rate.

Same run, four ways, each the lock-step graph (plant, controller, experiment node on a harmonic
goal) in this process: without a recorder; with the recorder node in the same executor, taking the
graph's per-sample topics from their publishers (``maglev_plant.local_delivery``, its default there)
and with that off (everything through DDS); with the recorder in its own process. Figures:
samples/s, messages/s published by the graph (7 per sample: gap, coil_current, plant_state, /clock,
coil_command, controller_status, force) and written to the bag, messages lost by the accounting;
each recorder's samples/s is a figure against the graph without a recorder, the rest goes in its note.
Usage: python bench/bench_recording.py [--seconds S]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from maglev_experiments.nodes.experiment import ExperimentNode
from maglev_experiments.nodes.recorder import RecorderNode, report_dict
from maglev_experiments.protocols import HarmonicProtocol
from maglev_experiments.rig.graph import GraphOptions, build_rig
from maglev_plant.ros_spin import make_executor, spin_until

from figures import Figure, print_table

RATE_HZ = 1000.0
DOMAIN_ID = int(os.environ.get("MAGLEV_BENCH_DOMAIN_ID", "57"))
MESSAGES_PER_SAMPLE = 7


def run(seconds: float, recorder: str, bag: Path) -> dict[str, Any]:
    """One lock-step run of ``seconds`` plant time; ``recorder``: none | inprocess (in-process delivery)
    | inprocess_dds (the same node, every topic through DDS) | process."""
    proc = None
    if recorder == "process":
        env = {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN_ID)}
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "maglev_experiments.nodes.recorder",
                "--ros-args",
                "-p",
                f"bag_dir:={bag}",
                "--log-level",
                "warn",
            ],
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    for name in ("maglev_plant", "maglev_controller", "maglev_experiment", "maglev_recorder"):
        rclpy.logging.set_logger_level(name, rclpy.logging.LoggingSeverity.WARN)
    plant, ctrl = build_rig(GraphOptions(rate_hz=RATE_HZ), ctx, wait_for_force=True, duration_s=0.0)
    exp = ExperimentNode(context=ctx, parameter_overrides=[Parameter("hold_when_idle", value=True)])
    nodes = [plant, ctrl, exp]
    local = [Parameter("local_delivery", value=recorder == "inprocess")]
    in_process = recorder.startswith("inprocess")
    rec = RecorderNode(bag_dir=bag, context=ctx, parameter_overrides=local) if in_process else None
    if rec is not None:
        nodes.append(rec)
    ex = make_executor(ctx)
    for n in nodes:
        ex.add_node(n)
    try:
        # gap's DDS subscribers: the experiment node (the controller takes it in-process) [+ a recorder process]
        if rec is not None:
            matched = spin_until(ex, rec.matched, timeout_s=20)
        elif proc is not None:  # the recorder process has matched the graph's publishers
            matched = spin_until(ex, lambda: plant.pub_gap.get_subscription_count() >= 2
                                 and exp.pub_force.get_subscription_count() >= 2, timeout_s=30)
        else:
            matched = spin_until(ex, lambda: plant.pub_gap.get_subscription_count() >= 1, timeout_s=20)
        if not matched:
            raise RuntimeError(f"bench_recording ({recorder}): the graph did not match within its timeout")
        spin_until(ex, lambda: False, timeout_s=0.5)
        done = exp.start(HarmonicProtocol(freq_hz=12.0, duration_s=seconds), rate_hz=RATE_HZ)
        k0, t0 = plant.sim.index, time.perf_counter()
        spin_until(ex, done.done, timeout_s=600)
        wall = time.perf_counter() - t0
        samples = plant.sim.index - k0
        spin_until(ex, lambda: False, timeout_s=0.5)  # drain
    finally:
        ex.shutdown()
        for n in nodes:
            n.destroy_node()
        ctx.try_shutdown()
    out: dict[str, Any] = {"samples_per_s": samples / wall, "published_per_s": MESSAGES_PER_SAMPLE * samples / wall}
    report = None
    if rec is not None:
        report = report_dict(rec.close())
    elif proc is not None:
        proc.send_signal(signal.SIGINT)
        report = json.loads(proc.communicate(timeout=30)[0].strip().splitlines()[-1])
    if report is not None:
        hot = (
            "/gap",
            "/coil_current",
            "/plant_state",
            "/clock",
            "/coil_command",
            "/controller_status",
            "/force",
        )
        written = sum(report["topics"][t]["written"] for t in hot)
        out.update(recorded_per_s=written / wall, lost=report["lost"], complete=report["complete"])
    return out


NO_RECORDER = "lock-step graph without a recorder"
LABELS = {"inprocess": "graph + recorder in the same process (in-process delivery)",
          "inprocess_dds": "graph + recorder in the same process, through DDS (local_delivery off)",
          "process": "graph + recorder in its own process"}
GOALS = {"inprocess": ">= 0.6"}


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=5.0, help="plant seconds per run (1 kHz)")
    args, _ = parser.parse_known_args(argv)
    scratch = Path(tempfile.mkdtemp(prefix="maglev_bench_rec_"))
    try:
        runs = {mode: run(args.seconds, mode, scratch / mode) for mode in ("none", *LABELS)}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    base = runs["none"]["samples_per_s"]
    figures = []
    for mode, label in LABELS.items():
        r = runs[mode]
        complete = "complete" if r["complete"] else "INCOMPLETE"
        figures.append(Figure(
            "bench_recording", label, r["samples_per_s"], "samples/s", NO_RECORDER, base, goal=GOALS.get(mode, ""),
            note=f"lost {r['lost']}, bag {complete}; {r['published_per_s']:,.0f} msg/s published, "
                 f"{r['recorded_per_s']:,.0f} msg/s written to the bag",
        ))  # fmt: skip
    return figures


if __name__ == "__main__":
    print_table(main())
