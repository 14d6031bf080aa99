"""``maglev``: the front of the toolkit's workflows. ``maglev --help``; every command has ``--help``."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from maglev_experiments import __version__
from maglev_experiments.cli.common import CliError

# Command-group modules; each exposes add_parser(subparsers) and sets a ``handler`` default.
COMMAND_MODULES = (
    "maglev_experiments.cli.graph",
    "maglev_experiments.cli.controller",
    "maglev_experiments.cli.linearize",
    "maglev_experiments.cli.experiment",
    "maglev_experiments.cli.bag",
    "maglev_experiments.cli.orbits",
    "maglev_experiments.cli.mu",
    "maglev_experiments.cli.repro",
    "maglev_experiments.cli.trials",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="maglev",
        description="ROS 2 toolkit for magnetic levitation rigs: bring up plant and controller, switch laws, "
        "linearise, run experiments, analyse bags, compute periodic orbits, design robust controllers, "
        "run randomised trials, reproduce the papers.",
    )
    parser.add_argument("--version", action="version", version=f"maglev {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:  # a real missing dependency, not an absent command group
                raise
            continue
        module.add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return 2
    try:
        return int(handler(args) or 0)
    except CliError as exc:
        print(f"maglev {args.command}: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # the cores' validation errors name the bad field
        print(f"maglev {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
