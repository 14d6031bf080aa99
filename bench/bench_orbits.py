"""Benchmark: the whole Fig. 3 response curve (Inoue 2004, f0 = 0.98 N, 8-16 Hz: every T-branch with
stability, fold B and period doubling C located) by continuation, next to a brute-force stepped sweep of
the same range at 0.05 Hz steps, in one run after warm-up (compilation excluded).

    PYTHONPATH=ros_ws/src/maglev_plant:ros_ws/src/maglev_control:ros_ws/src/maglev_experiments \\
        python bench/bench_orbits.py [--repeat 3] [--transient 200] [--record 32]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from maglev_experiments.simulation.orbits import DiagramOptions, LoopSpec, build_loop, diagram, response_curve


def timed(fn, repeat: int) -> tuple[float, float, object]:
    """(median wall s, median CPU s, last result) over ``repeat`` calls."""
    walls, cpus, result = [], [], None
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        result = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--transient", type=int, default=200, help="brute force: periods discarded per frequency")
    ap.add_argument("--record", type=int, default=32, help="brute force: periods recorded per frequency")
    args = ap.parse_args()
    system = build_loop(LoopSpec("ball_inoue", "inoue2004_theory", "pd", f0_n=0.98))
    response_curve(system, 8.0, 16.0, max_period=2)  # warm-up: compiles every kernel
    diagram(system, 15.0, 16.0, 0.5, DiagramOptions("down", 2, 2))
    fig3_wall, fig3_cpu, fig3 = timed(lambda: response_curve(system, 8.0, 16.0, max_period=1), args.repeat)
    full_wall, full_cpu, full = timed(lambda: response_curve(system, 8.0, 16.0, max_period=4), 1)
    opts = DiagramOptions("down", args.transient, args.record)
    brute_wall, brute_cpu, brute = timed(lambda: diagram(system, 8.0, 16.0, 0.05, opts), 1)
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
        "brute_force_over_continuation": brute_wall / fig3_wall,
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
