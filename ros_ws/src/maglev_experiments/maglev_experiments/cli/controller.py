"""``maglev controller set|get``: the law of a running controller node, through its ``controller`` parameter.

The same service call as ``ros2 param set /maglev_controller controller NAME`` (ros2cli is not
available from PyPI); any other parameter of any node: ``maglev param`` (:mod:`.param`).
"""

from __future__ import annotations

import argparse

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import CliError, emit
from maglev_experiments.cli.param import add_common_options, get_params, set_exit_code, set_params, text_of_set


def _handle_controller_set(args: argparse.Namespace) -> int:
    result = set_params(args.node, {"controller": args.name}, args.timeout)
    emit(result, args.json, text_of_set)
    return set_exit_code(result)


def _handle_controller_get(args: argparse.Namespace) -> int:
    result = get_params(args.node, ["controller"], args.timeout)
    emit(result, args.json, lambda r: str(r["values"]["controller"]))
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    c = subparsers.add_parser("controller", help=help_of("controller"),
                              description="Switch the running controller's law through its 'controller' "
                              "parameter (what 'ros2 param set /maglev_controller controller NAME' does).")
    csub = c.add_subparsers(dest="action", metavar="ACTION", required=True)
    s = csub.add_parser("set", help="switch the law (exit 1 with the reason if the node rejects it)")
    s.add_argument("name", help="law name: pd, lqr, hinf, mu, ...")
    add_common_options(s, "/maglev_controller")
    s.set_defaults(handler=_handle_controller_set)
    g = csub.add_parser("get", help="print the active law")
    add_common_options(g, "/maglev_controller")
    g.set_defaults(handler=_handle_controller_get)


__all__ = ["CliError", "add_parser"]
