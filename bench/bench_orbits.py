"""Benchmark: the whole Fig. 3 response curve (Inoue 2004, f0 = 0.98 N, 8-16 Hz: every T-branch with
stability, fold B and period doubling C located) by continuation, next to a brute-force stepped sweep of
the same range at 0.05 Hz steps, in one run after warm-up (compilation excluded). Also the whole command
``maglev orbits response-curve ball_inoue --freq 8:16 --json`` in a process of its own (the second of
two runs: the first fills numba's disk cache) against the compiled sweep of the same range up plus down.

    PYTHONPATH=ros_ws/src/maglev_plant:ros_ws/src/maglev_control:ros_ws/src/maglev_experiments \\
        python bench/bench_orbits.py [--repeat 3] [--transient 200] [--record 32] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from maglev_experiments.simulation.orbits import DiagramOptions, LoopSpec, build_loop, diagram, response_curve

from figures import Figure, print_table

T = TypeVar("T")


ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "maglev_experiments.cli.main", "orbits", "response-curve", "ball_inoue",
       "--freq", "8:16", "--json"]


def timed(fn: Callable[[], T], repeat: int) -> tuple[float, float, T]:
    """(median wall s, median CPU s, last result) over ``repeat`` calls."""
    walls, cpus, results = [], [], []
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        results.append(fn())
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), results[-1]


def cli_second_run() -> tuple[float, dict[str, Any]]:
    """Wall s of the second of two runs of :data:`CLI` (the first fills numba's disk cache) and its JSON."""
    wall, out = 0.0, ""
    for _ in range(2):
        t0 = time.perf_counter()
        out = subprocess.run(CLI, capture_output=True, text=True, timeout=600, check=True, cwd=ROOT).stdout
        wall = time.perf_counter() - t0
    return wall, json.loads(out)


def main(argv: list[str] | None = None) -> list[Figure]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--transient", type=int, default=200, help="brute force: periods discarded per frequency")
    ap.add_argument("--record", type=int, default=32, help="brute force: periods recorded per frequency")
    ap.add_argument("--json", action="store_true", help="also print the measurements as JSON")
    args = ap.parse_args(argv)
    system = build_loop(LoopSpec("ball_inoue", "inoue2004_theory", "pd", f0_n=0.98))
    response_curve(system, 8.0, 16.0, max_period=2)  # warm-up: compiles every kernel
    diagram(system, 15.0, 16.0, 0.5, DiagramOptions("down", 2, 2))
    diagram(system, 15.0, 16.0, 0.5, DiagramOptions("up", 2, 2))
    fig3_wall, fig3_cpu, fig3 = timed(lambda: response_curve(system, 8.0, 16.0, max_period=1), args.repeat)
    full_wall, full_cpu, full = timed(lambda: response_curve(system, 8.0, 16.0, max_period=4), 1)
    opts = DiagramOptions("down", args.transient, args.record)
    brute_wall, brute_cpu, brute = timed(lambda: diagram(system, 8.0, 16.0, 0.05, opts), 1)
    up_opts = DiagramOptions("up", args.transient, args.record)
    up_wall, up_cpu, _ = timed(lambda: diagram(system, 8.0, 16.0, 0.05, up_opts), 1)
    cli_wall, cli_out = cli_second_run()
    out = {
        "fig3_continuation": {
            "wall_s": fig3_wall,
            "cpu_s": fig3_cpu,
            "branches": len(fig3.branches),
            "points": sum(len(b.points) for b in fig3.branches),
            "bifurcations": [(b.kind, round(b.freq_hz, 6)) for b in fig3.bifurcations],
        },
        "fig3_and_fig5_continuation_T_2T_4T": {
            "wall_s": full_wall,
            "cpu_s": full_cpu,
            "branches": [b.period for b in full.branches],
            "bifurcations": [(b.kind, b.period, round(b.freq_hz, 6)) for b in full.bifurcations],
        },
        "brute_force_sweep": {
            "wall_s": brute_wall,
            "cpu_s": brute_cpu,
            "frequencies": int(brute.freqs_hz.size),
            "periods_per_frequency": args.transient + args.record,
        },
        "brute_force_sweep_up": {"wall_s": up_wall, "cpu_s": up_cpu},
        "cli_response_curve_second_run": {"wall_s": cli_wall, "command": " ".join(CLI[1:]),
                                          "bifurcations": len(cli_out["bifurcations"])},
        "brute_force_over_continuation": brute_wall / fig3_wall,
    }
    if args.json:
        print(json.dumps(out, indent=2))
    sweep = (f"brute-force sweep 8-16 Hz down, 0.05 Hz steps, {args.transient} + {args.record} periods "
             "each (wall)")
    points = sum(len(b.points) for b in fig3.branches)
    kinds = ", ".join(f"{b.kind} {b.freq_hz:.3f} Hz" for b in fig3.bifurcations)
    return [
        Figure("bench_orbits", "Fig. 3 (T-branch) by continuation, 8-16 Hz (wall)", fig3_wall, "s", sweep,
               brute_wall, note=f"median of {args.repeat}; {points} points; {kinds}"),
        Figure("bench_orbits", "Fig. 3 + Fig. 5 (T, 2T, 4T branches) by continuation (wall)", full_wall, "s",
               sweep, brute_wall, note=f"{len(full.branches)} branches, {len(full.bifurcations)} bifurcations"),
        Figure("bench_orbits", "maglev orbits response-curve ball_inoue --freq 8:16 --json, 2nd run (wall)",
               cli_wall, "s", "compiled brute-force sweep 8-16 Hz up + down, in-process (wall)",
               up_wall + brute_wall, goal="< 0.5",
               note=f"python -m maglev_experiments.cli.main in a process of its own, numba's disk cache "
                    f"filled by a first run; {len(cli_out['bifurcations'])} bifurcations"),
    ]  # fmt: skip


if __name__ == "__main__":
    figures = main()
    if "--json" not in sys.argv[1:]:
        print_table(figures)
