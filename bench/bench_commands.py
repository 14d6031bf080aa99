"""Start-up cost of the ``maglev`` command: second-run wall time against the interpreter's own start.

Each command runs as a subprocess (this environment, the repository as working directory) once as a
warm-up (numba's disk cache and the OS file cache filled), then three times; the figure is the median
wall time of those three, against ``python -c pass`` started the same way (median of 3 after one
warm-up): what any Python command pays before it does anything.

    source scripts/env.sh && python bench/bench_commands.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from figures import Figure, print_table

ROOT = Path(__file__).resolve().parent.parent
MAGLEV = str(ROOT / "bin" / "maglev")
#: (figure name, command line, goal)
COMMANDS: tuple[tuple[str, list[str], str], ...] = (
    ("bin/maglev --help", [MAGLEV, "--help"], "< 0.3 s"),
    ("bin/maglev linearize ball_inoue --json", [MAGLEV, "linearize", "ball_inoue", "--json"], "< 1 s"),
)


def wall_s(command: Sequence[str], repeat: int) -> float:
    """Median wall time (s) of ``repeat`` runs of ``command`` after one warm-up run (each must exit 0)."""
    walls = []
    for k in range(repeat + 1):
        t0 = time.perf_counter()
        subprocess.run(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=True, timeout=300)
        if k:
            walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timed runs after the warm-up (median)")
    args = parser.parse_args(argv)
    interpreter = wall_s([sys.executable, "-c", "pass"], args.repeat)
    note = f"median of {args.repeat} after a warm-up run"
    return [
        Figure("bench_commands", name, wall_s(command, args.repeat), "s", "python -c pass (interpreter start)",
               interpreter, goal=goal, note=note)
        for name, command, goal in COMMANDS
    ]


if __name__ == "__main__":
    print_table(main())
