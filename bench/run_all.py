"""``make bench``: run every benchmark in bench/ and print one table of figures and ratios.

    python bench/run_all.py [BENCH ...] [--markdown FILE] [--readme [--readme-file FILE]]

Each ``bench_*.py`` ``main(argv)`` returns its figures (:class:`figures.Figure`), each against a
baseline measured in the same run; they are printed as one table at the end. BENCH names a subset
(``bench_commands bench_orbits``); without, every bench runs except those in :data:`LONG`.
``--markdown FILE`` writes the table as GitHub markdown; ``--readme`` replaces the block between
:data:`BEGIN` and :data:`END` in README.md (``--readme-file``: another file) with a line saying when,
where (``nproc``, load average at the start) and which benches, then the table. A bench that fails is reported and
the others still run; the exit status is then 1 and the README is left as it was.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.util
import os
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path

from figures import Figure, markdown_table, print_table

HERE = Path(__file__).resolve().parent
README = HERE.parent / "README.md"
#: Run only when named (``python bench/run_all.py bench_soak``): they take minutes.
LONG = {"bench_soak"}
BEGIN = "<!-- bench-table:begin -->"
END = "<!-- bench-table:end -->"


def available() -> list[str]:
    """Module names of every bench in bench/, sorted."""
    return sorted(p.stem for p in HERE.glob("bench_*.py"))


def run_bench(name: str) -> list[Figure]:
    """Import ``bench/<name>.py`` and return what its ``main([])`` returns (its default options)."""
    path = HERE / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # (as an import would: dataclasses look their module up there)
    spec.loader.exec_module(module)
    figures = module.main([])
    if not (isinstance(figures, list) and all(isinstance(f, Figure) for f in figures)):
        raise TypeError(f"{name}.main() returned {type(figures).__name__}, not a list of Figure")
    return figures


def nproc() -> int:
    """What ``nproc`` prints: the CPUs this process may run on."""
    return len(os.sched_getaffinity(0))


def header_line(command: str, names: Sequence[str], everything: bool, load: tuple[float, float, float],
                started: datetime.datetime) -> str:
    """The README block's first line: date, machine, load at the start, and which benches."""
    which = (f"every bench except {', '.join(sorted(LONG))}" if everything
             else f"ONLY {', '.join(names)} (a subset of the benches)")
    return (f"`{command}` on {started:%Y-%m-%d %H:%M %Z}: `nproc` {nproc()}, load average "
            f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (1 / 5 / 15 min) at the start; {which}. "
            "Each ratio is value / baseline value, both measured in the same run.")


def replace_block(text: str, block: str) -> str:
    """``text`` with the lines between :data:`BEGIN` and :data:`END` replaced by ``block``."""
    lines = text.splitlines(keepends=True)
    try:
        begin = next(i for i, ln in enumerate(lines) if ln.strip() == BEGIN)
        end = next(i for i in range(begin + 1, len(lines)) if lines[i].strip() == END)
    except StopIteration:
        raise SystemExit(f"run_all: no {BEGIN} ... {END} block in the README") from None
    return "".join([*lines[: begin + 1], block if block.endswith("\n") else block + "\n", *lines[end:]])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("benches", nargs="*", metavar="BENCH", help="run only these (default: all but "
                        + ", ".join(sorted(LONG)) + ")")
    parser.add_argument("--markdown", type=Path, metavar="FILE", help="write the table as GitHub markdown to FILE")
    parser.add_argument("--readme", action="store_true",
                        help=f"replace the table between {BEGIN} and {END} in README.md")
    parser.add_argument("--readme-file", type=Path, default=README, metavar="FILE",
                        help="--readme: this file instead of README.md (to try it on a copy)")
    args = parser.parse_args(argv)
    known = available()
    unknown = [b for b in args.benches if b not in known]
    if unknown:
        parser.error(f"no such bench: {', '.join(unknown)} (there are: {', '.join(known)})")
    readme: Path | None = args.readme_file if args.readme else None
    if readme is not None:  # the markers are there before minutes of benchmarks, not after
        if not readme.is_file():
            parser.error(f"--readme-file: {readme} is not a file")
        replace_block(readme.read_text(), "")
    names = [b for b in known if b in args.benches] if args.benches else [b for b in known if b not in LONG]
    everything = not args.benches or set(names) == set(known) - LONG
    load = os.getloadavg()
    started = datetime.datetime.now(datetime.UTC).astimezone()
    figures: list[Figure] = []
    failed: list[str] = []
    for name in names:
        print(f"== {name}", flush=True)
        t0 = time.perf_counter()
        try:
            mine = run_bench(name)
        except Exception:
            traceback.print_exc()
            failed.append(name)
            print(f"== {name} FAILED after {time.perf_counter() - t0:.0f} s", flush=True)
            continue
        print(f"== {name}: {len(mine)} figures in {time.perf_counter() - t0:.0f} s", flush=True)
        figures += mine
    print(f"\n== {len(figures)} figures; nproc {nproc()}, load average at the start "
          f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f}" + (f"; FAILED: {', '.join(failed)}" if failed else ""))
    print_table(figures)
    table = markdown_table(figures)
    if args.markdown is not None:
        args.markdown.write_text(table)
        print(f"wrote {args.markdown}")
    if readme is not None:
        if failed:
            print(f"--readme: {readme} left as it was ({', '.join(failed)} failed)", file=sys.stderr)
        else:
            command = " ".join(["python bench/run_all.py", *args.benches, "--readme"])
            block = header_line(command, names, everything, load, started) + "\n\n" + table
            readme.write_text(replace_block(readme.read_text(), block))
            print(f"wrote the benchmark table of {readme}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
