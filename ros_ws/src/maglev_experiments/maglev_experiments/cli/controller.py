"""``maglev controller set|get`` and ``maglev param set|get|list``: parameters of a running node.

These go through the node's ``/<node>/set_parameters`` service from this process,
exactly as ``ros2 param set`` does (ros2cli is not available from PyPI).
"""

from __future__ import annotations

import argparse
from typing import Any

import yaml

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import CliError, check_ros_domain_id, emit, node_name, real


def parse_value(text: str) -> Any:
    """A parameter value the way ``ros2 param set`` reads it (YAML: 1 -> int, 1.0 -> float, lqr -> str)."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def _client(node: str, timeout_s: float) -> Any:
    """A :class:`~maglev_experiments.rig.param_client.ParamClient` (rclpy is imported only here)."""
    from maglev_experiments.rig.param_client import ParamClient

    check_ros_domain_id()
    return ParamClient(node, timeout_s=timeout_s)


def set_params(node: str, values: dict[str, Any], timeout_s: float) -> dict[str, Any]:
    with _client(node, timeout_s) as client:
        results = client.set(values)
    return {"node": node, "results": [{"name": n, "successful": ok, "reason": why} for n, ok, why in results]}


def get_params(node: str, names: list[str], timeout_s: float) -> dict[str, Any]:
    with _client(node, timeout_s) as client:
        return {"node": node, "values": client.get(names)}


def list_params(node: str, timeout_s: float) -> dict[str, Any]:
    with _client(node, timeout_s) as client:
        return {"node": node, "names": client.list()}


def _parameter_name(text: str) -> str:
    """An argparse type: a ROS parameter name (``pd.kp``)."""
    if not text or any(c.isspace() for c in text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a parameter name (no spaces, not empty)")
    return text


def _text_set(r: dict[str, Any]) -> str:
    return "\n".join(f"{x['name']}: " + ("set" if x["successful"] else f"REJECTED: {x['reason']}")
                     for x in r["results"])


def _set_exit(result: dict[str, Any]) -> int:
    return 0 if all(x["successful"] for x in result["results"]) else 1


def _handle_controller_set(args: argparse.Namespace) -> int:
    result = set_params(args.node, {"controller": args.name}, args.timeout)
    emit(result, args.json, _text_set)
    return _set_exit(result)


def _handle_controller_get(args: argparse.Namespace) -> int:
    result = get_params(args.node, ["controller"], args.timeout)
    emit(result, args.json, lambda r: str(r["values"]["controller"]))
    return 0


def _handle_param_set(args: argparse.Namespace) -> int:
    result = set_params(args.node, {args.name: parse_value(args.value)}, args.timeout)
    emit(result, args.json, _text_set)
    return _set_exit(result)


def _handle_param_get(args: argparse.Namespace) -> int:
    result = get_params(args.node, [args.name], args.timeout)
    emit(result, args.json, lambda r: "\n".join(f"{k}: {v}" for k, v in r["values"].items()))
    return 0


def _handle_param_list(args: argparse.Namespace) -> int:
    result = list_params(args.node, args.timeout)
    emit(result, args.json, lambda r: "\n".join(r["names"]))
    return 0


def _common(p: argparse.ArgumentParser, node_default: str | None) -> None:
    if node_default is None:
        p.add_argument("node", type=node_name, help="fully qualified node name, e.g. /maglev_controller")
    else:
        p.add_argument("--node", type=node_name, default=node_default,
                       help=f"controller node (default {node_default})")
    p.add_argument("--timeout", type=real("s", gt=0), default=5.0,
                   help="seconds to wait for the node's service (default 5)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    c = subparsers.add_parser("controller", help=help_of("controller"),
                              description="Switch the running controller's law through its 'controller' "
                              "parameter (what 'ros2 param set /maglev_controller controller NAME' does).")
    csub = c.add_subparsers(dest="action", metavar="ACTION", required=True)
    s = csub.add_parser("set", help="switch the law (exit 1 with the reason if the node rejects it)")
    s.add_argument("name", help="law name: pd, lqr, hinf, mu, ...")
    _common(s, "/maglev_controller")
    s.set_defaults(handler=_handle_controller_set)
    g = csub.add_parser("get", help="print the active law")
    _common(g, "/maglev_controller")
    g.set_defaults(handler=_handle_controller_get)

    p = subparsers.add_parser("param", help=help_of("param"))
    psub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    ps = psub.add_parser("set", help="set one parameter (value parsed as YAML, like ros2 param set)")
    _common(ps, None)
    ps.add_argument("name", type=_parameter_name, help="parameter name, e.g. pd.kp")
    ps.add_argument("value", help="new value, read as YAML (1 -> int, 1.0 -> float, lqr -> text)")
    ps.set_defaults(handler=_handle_param_set)
    pg = psub.add_parser("get", help="print one parameter")
    _common(pg, None)
    pg.add_argument("name", type=_parameter_name, help="parameter name, e.g. controller")
    pg.set_defaults(handler=_handle_param_get)
    pl = psub.add_parser("list", help="list a node's parameter names")
    _common(pl, None)
    pl.set_defaults(handler=_handle_param_list)


__all__ = ["CliError", "add_parser", "get_params", "parse_value", "set_params"]
