"""``maglev repro PAPER [--out DIR]``: recompute a paper's figures and write a report (Markdown + PNG)."""

from __future__ import annotations

import argparse
import importlib
import inspect
from pathlib import Path
from typing import Any

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import CliError, count, emit, output_directory, progress_option
from maglev_experiments.cli.trials import scheduler_name
from maglev_experiments.repro import PAPERS

#: Options given as ``--no-NAME`` flags (``NAME=False`` to the paper's ``run``).
NEGATED = ("flights", "identification")


def repro(paper: str, out_dir: Path, **options: Any) -> dict[str, Any]:
    """Run the reproduction of ``paper``; its ``run(out_dir, **options)`` returns the report's summary."""
    try:
        module = importlib.import_module(PAPERS[paper])
    except ModuleNotFoundError as exc:
        if exc.name != PAPERS[paper]:
            raise
        raise CliError(f"the {paper} reproduction is not part of this version yet") from None
    params = inspect.signature(module.run).parameters
    if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        unknown = [name for name in options if name not in params]
        if unknown:
            flags = ", ".join("--" + (f"no-{n}" if n in NEGATED else n.replace("_", "-")) for n in unknown)
            raise CliError(f"{paper}: option(s) {flags} do not apply to this paper")
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        return dict(module.run(out_dir, **options))
    except TypeError as exc:
        if options and "unexpected keyword" in str(exc):
            raise CliError(f"{paper}: option(s) {', '.join(options)} do not apply to this paper") from None
        raise


def _handle(args: argparse.Namespace) -> int:
    options: dict[str, Any] = {name: False for name in NEGATED if getattr(args, f"no_{name}")}
    if args.trials is not None:
        options["trials"] = args.trials
    if args.effect_trials is not None:
        options["effect_trials"] = args.effect_trials
    if args.workers is not None:
        options["workers"] = args.workers
    if args.scheduler is not None:
        options["scheduler"] = args.scheduler
    if args.start is not None:
        options["start"] = args.start
    result = repro(args.paper, Path(args.out), **options)
    emit(result, args.json, lambda r: "\n".join(f"{k}: {v}" for k, v in r.items()))
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("repro", help=help_of("repro"),
                              description="Recomputes the figures and numbers of one of the three source papers "
                              "with this toolkit and writes a Markdown report with PNG figures that puts the "
                              "paper's numbers next to ours.")
    p.add_argument("paper", choices=sorted(PAPERS), help="which paper")
    p.add_argument("--out", type=output_directory, default="out/repro", help="output directory (default out/repro)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    progress_option(p)
    p.add_argument("--no-flights", action="store_true",
                   help="hata1998: design and analysis only, without the plant-node flights (which take about 4 min)")
    p.add_argument("--no-identification", action="store_true",
                   help="hata1998: without chapter 5 (the force-law and coil tests recorded through the graph and "
                   "identified, about 2 min)")
    p.add_argument("--trials", type=count(1, what="trials"), metavar="N",
                   help="hasegawa2006: randomised impulse trials per case (count; default 20)")
    p.add_argument("--effect-trials", type=count(1, what="trials"), metavar="N",
                   help="hasegawa2006: trials per case on each row of the effects table (count; default 4)")
    p.add_argument("--scheduler", type=scheduler_name, metavar="ADDRESS",
                   help="hasegawa2006: where the trials run: 'local' (process pool, default), 'serial', "
                   "or a Dask scheduler address such as tcp://host:8786")
    p.add_argument("--workers", type=count(1, what="processes"), metavar="N",
                   help="hasegawa2006: processes of the local pool (count; default: CPUs)")
    p.add_argument("--start", choices=("rest", "setpoint"),
                   help="hasegawa2006: a trial lifts the plate off its supports ('rest', default: sec. 6.3's "
                   "levitations) or starts levitated ('setpoint')")
    p.set_defaults(handler=_handle)
