"""Real time: does a realtime ball rig hold its period? Late samples of ``maglev up --mode realtime``
against a bare rclpy timer at the same rate, both in a process of their own, one after the other.

A rig's sample is late when its computation started more than one period after it was due (the
plant's own accounting, ``maglev_plant/realtime.py``); the figure is the fraction of samples on
time. The baseline is what rclpy alone achieves here: an EventsExecutor timer at the rate with an
empty callback, spun the way the plant spins, whose schedule slot ``k`` is on time when a callback
ran within one period of ``t0 + k / rate`` (a slot a late timer skips is late).

    source scripts/env.sh && python bench/bench_realtime.py [--seconds 60] [--rates 5000,10000]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from figures import Figure, print_table

ROOT = Path(__file__).resolve().parent.parent
#: The goal of each rate (issue 12: under 1 % late at 5 kHz; how far 10 kHz gets is reported).
GOALS = {5000.0: "late < 1 %"}


def bare_timer(rate_hz: float, seconds: float) -> dict[str, float]:
    """Run a bare timer at ``rate_hz`` for ``seconds`` in this process: on-time slots and ticks."""
    import rclpy
    from rclpy.context import Context
    from rclpy.task import Future

    from maglev_plant.ros_spin import make_executor

    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "0")))
    node = rclpy.create_node("bench_bare_timer", context=context)
    executor = make_executor(context)
    executor.add_node(node)
    served: set[int] = set()
    ticks = [0]
    t0 = [math.nan]
    last, worst_gap = [math.nan], [0.0]

    def tick() -> None:
        now = time.monotonic()
        if math.isnan(t0[0]):
            t0[0] = last[0] = now
            return
        ticks[0] += 1
        served.add(math.floor((now - t0[0]) * rate_hz))
        worst_gap[0] = max(worst_gap[0], now - last[0])
        last[0] = now

    node.create_timer(1.0 / rate_hz, tick)
    never = Future()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_until_future_complete(never, timeout_sec=0.05)  # the plant's C++ spin loop
    slots = max(1, math.floor((time.monotonic() - t0[0]) * rate_hz))
    executor.shutdown()
    node.destroy_node()
    context.try_shutdown()
    return {"slots": slots, "on_time": len(served - {0}), "ticks": ticks[0], "worst_gap_s": worst_gap[0]}


def run(command: list[str], timeout_s: float) -> dict[str, Any]:
    """The last JSON object a command printed on stdout (it may exit 1: a rate it cannot hold)."""
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=timeout_s)
    out = done.stdout
    return json.loads(out[out.index("{"):])


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="wall seconds per run")
    parser.add_argument("--rates", default="5000,10000", help="comma-separated sample rates, Hz")
    parser.add_argument("--bare-timer", type=float, default=None, help=argparse.SUPPRESS)  # (the baseline's process)
    args = parser.parse_args(argv)
    if args.bare_timer is not None:
        print(json.dumps(bare_timer(args.bare_timer, args.seconds)))
        return []
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.Random(os.getpid()).randint(150, 199)))
    figures = []
    for rate in (float(r) for r in args.rates.split(",")):
        bare = run([sys.executable, __file__, "--bare-timer", f"{rate:g}", "--seconds", f"{args.seconds:g}"],
                   args.seconds + 60)
        rig = run([sys.executable, "-m", "maglev_experiments.cli.main", "up", "--mode", "realtime", "--rate",
                   f"{rate:g}", "--duration", f"{args.seconds:g}", "--json"], args.seconds + 120)
        rt = rig["realtime"]
        late = rt["overruns"] / max(rt["samples"], 1)
        figures.append(Figure(
            "bench_realtime", f"realtime ball rig at {rate / 1e3:g} kHz, samples on time ({args.seconds:g} s)",
            100.0 * (1.0 - late), "%", f"bare rclpy timer at {rate / 1e3:g} kHz, slots on time",
            100.0 * bare["on_time"] / bare["slots"], goal=GOALS.get(rate, ""),
            note=(f"late {100.0 * late:.2f} % ({rt['overruns']:,} of {rt['samples']:,}), worst "
                  f"{rt['max_lateness_s'] * 1e3:.1f} ms, {rt['achieved_rate_hz']:,.0f} samples/s in the last "
                  f"second, holds_rate {rt['holds_rate']}; faulted {rig['faulted']}; the bare timer's longest "
                  f"gap between ticks {bare['worst_gap_s'] * 1e3:.1f} ms"),
        ))
    return figures


if __name__ == "__main__":
    shown = main()
    if shown:
        print_table(shown)
