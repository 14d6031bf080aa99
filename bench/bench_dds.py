"""Fast DDS's own levers across processes: the bare two-process lock-step loop (bench_graph's ceiling
of every two-process row) and the rig's plant + controller in two processes, under each lever, each
against Fast DDS's defaults measured in the same run.

Levers: the builtin transports (shared memory only, UDPv4 only, LARGE_DATA), asynchronous publication,
and where the two processes run (one core for both: a lock-step loop alternates, so one core is enough,
and a wake-up on the same core skips the cross-core one; a core each). Data sharing is not among them:
Fast DDS shares only bounded (plain) types, and every per-sample message of the rig has a sequence.
Each configuration runs in fresh processes (the environment reaches both halves), ``--repeat`` times,
interleaved; the figure is the median.

    source scripts/env.sh && python bench/bench_dds.py [--seconds 3] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from figures import Figure, print_table

HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Lever:
    """One configuration: extra environment, and the CPUs of each process ("" any)."""

    name: str
    env: dict[str, str] = field(default_factory=dict)
    cpus: str = ""
    other_cpus: str = ""


DEFAULTS = Lever("Fast DDS defaults (SHM + UDPv4 transports, synchronous publication, any core)")
LEVERS = (
    DEFAULTS,
    Lever("shared-memory transport only (FASTDDS_BUILTIN_TRANSPORTS=SHM)", {"FASTDDS_BUILTIN_TRANSPORTS": "SHM"}),
    Lever("UDPv4 transport only (FASTDDS_BUILTIN_TRANSPORTS=UDPv4)", {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}),
    Lever("LARGE_DATA builtin transports", {"FASTDDS_BUILTIN_TRANSPORTS": "LARGE_DATA"}),
    Lever("asynchronous publication (RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS)",
          {"RMW_FASTRTPS_PUBLICATION_MODE": "ASYNCHRONOUS"}),
    Lever("both processes on one core (CPU 0)", cpus="0", other_cpus="0"),
    Lever("each process on a core of its own (CPUs 0 and 1)", cpus="0", other_cpus="1"),
)
#: What the rig's own two-process row is measured under (the defaults, and the lever that may matter most).
GRAPH_LEVERS = (DEFAULTS, LEVERS[5])


def measure(what: str, seconds: float, lever: Lever) -> float:
    """Steps/s of ``bench_graph.py --bare-two`` or ``--cross`` in fresh processes under ``lever``."""
    import os

    flag = {"bare": "--bare-two", "graph": "--cross"}[what]
    command = [sys.executable, str(HERE / "bench_graph.py"), flag, f"{seconds:g}"]
    if lever.cpus:
        command += ["--cpus", lever.cpus, "--echo-cpus", lever.other_cpus]
    done = subprocess.run(command, env={**os.environ, **lever.env}, capture_output=True, text=True, timeout=300,
                          check=True)
    return float(json.loads(done.stdout.strip().splitlines()[-1])["steps_per_s"])


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="wall seconds of each bare loop")
    parser.add_argument("--graph-seconds", type=float, default=10.0, help="plant seconds of each graph run (1 kHz)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each configuration (median)")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(HERE))
    from bench_graph import bare_lockstep

    runs: dict[tuple[str, str], list[float]] = {}  # (bare | graph, lever name) -> steps/s of each run
    in_one: list[float] = []  # the one-process bare loop, once a round
    for _ in range(args.repeat):  # interleaved: a drift of the machine spreads over every configuration
        in_one.append(bare_lockstep(2.0))
        for lever in LEVERS:
            runs.setdefault(("bare", lever.name), []).append(measure("bare", args.seconds, lever))
        for lever in GRAPH_LEVERS:
            runs.setdefault(("graph", lever.name), []).append(measure("graph", args.graph_seconds, lever))
    one_process = statistics.median(in_one)
    figures = []
    for (what, name), rates in runs.items():
        rate, base = statistics.median(rates), statistics.median(runs[(what, DEFAULTS.name)])
        label = "bare lock-step loop, two processes" if what == "bare" else "plant + controller in two processes"
        figures.append(Figure(
            "bench_dds", f"{label}: {name}", rate, "steps/s", f"{label}: Fast DDS defaults", base,
            note=f"{rate / one_process:.3f} of the one-process bare loop ({one_process:,.0f} steps/s); "
                 f"runs {', '.join(f'{r:,.0f}' for r in rates)}",
        ))  # fmt: skip
    return figures


if __name__ == "__main__":
    print_table(main())
