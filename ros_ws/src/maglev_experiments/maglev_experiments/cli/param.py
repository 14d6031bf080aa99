"""``maglev param set|get|list|describe|dump|load``: parameters of any running node, like ``ros2 param``.

These call the node's parameter services from this process through
:class:`~maglev_experiments.rig.param_client.ParamClient` (``rclpy.parameter_client``; ros2cli is
not available from PyPI). ``dump`` writes the params-file format that ``--ros-args --params-file``
reads and ``load`` sets (all or nothing, :mod:`maglev_experiments.rig.param_load`).
"""

from __future__ import annotations

import argparse
from typing import Any

import yaml

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import check_ros_domain_id, emit, input_file, node_name, output_file, real

__all__ = ["add_common_options", "add_parser", "get_params", "parse_value", "set_exit_code", "set_params",
           "text_of_set"]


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


def _fqn(node: str) -> str:
    return node if node.startswith("/") else "/" + node


def set_params(node: str, values: dict[str, Any], timeout_s: float) -> dict[str, Any]:
    with _client(node, timeout_s) as client:
        results = client.set(values)
    return {"node": node, "results": [{"name": n, "successful": ok, "reason": why} for n, ok, why in results]}


def get_params(node: str, names: list[str], timeout_s: float) -> dict[str, Any]:
    with _client(node, timeout_s) as client:
        return {"node": node, "values": client.get(names)}


def text_of_set(r: dict[str, Any]) -> str:
    return "\n".join(f"{x['name']}: " + ("set" if x["successful"] else f"REJECTED: {x['reason']}")
                     for x in r["results"])


def set_exit_code(result: dict[str, Any]) -> int:
    return 0 if all(x["successful"] for x in result["results"]) else 1


def _parameter_name(text: str) -> str:
    """An argparse type: a ROS parameter name (``pd.kp``)."""
    if not text or any(c.isspace() for c in text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a parameter name (no spaces, not empty)")
    return text


def _handle_set(args: argparse.Namespace) -> int:
    result = set_params(args.node, {args.name: parse_value(args.value)}, args.timeout)
    emit(result, args.json, text_of_set)
    return set_exit_code(result)


def _handle_get(args: argparse.Namespace) -> int:
    result = get_params(args.node, [args.name], args.timeout)
    emit(result, args.json, lambda r: "\n".join(f"{k}: {v}" for k, v in r["values"].items()))
    return 0


def _handle_list(args: argparse.Namespace) -> int:
    with _client(args.node, args.timeout) as client:
        result = {"node": args.node, "names": client.list()}
    emit(result, args.json, lambda r: "\n".join(r["names"]))
    return 0


def _text_of_description(d: dict[str, Any]) -> str:
    """One parameter as ``ros2 param describe`` prints it."""
    lines = [f"Parameter name: {d['name']}", f"  Type: {d['type']}"]
    if d["description"]:
        lines.append(f"  Description: {d['description']}")
    constraints = [("Read only: true", d["read_only"]), ("Dynamic typing: true", d["dynamic_typing"]),
                   (f"Additional constraints: {d['additional_constraints']}", d["additional_constraints"])]
    for span in (d["integer_range"], d["floating_point_range"]):
        if span is not None:
            constraints += [(f"Min value: {span[0]}", True), (f"Max value: {span[1]}", True),
                            (f"Step: {span[2]}", bool(span[2]))]
    shown = [text for text, present in constraints if present]
    if shown:
        lines += ["  Constraints:", *(f"    {text}" for text in shown)]
    return "\n".join(lines)


def _handle_describe(args: argparse.Namespace) -> int:
    import dataclasses

    with _client(args.node, args.timeout) as client:
        described = client.describe(args.names or client.list())
    result = {"node": args.node, "parameters": [dataclasses.asdict(d) for d in described]}
    emit(result, args.json, lambda r: "\n".join(map(_text_of_description, r["parameters"])))
    return 0


def _handle_dump(args: argparse.Namespace) -> int:
    from maglev_experiments.rig.param_file import dump_params_file

    with _client(args.node, args.timeout) as client:
        values = client.values()
    text = dump_params_file(_fqn(args.node), values)
    if args.output is not None:
        args.output.write_text(text, encoding="utf-8")
    result = {"node": args.node, "parameters": values, "output": None if args.output is None else str(args.output)}
    emit(result, args.json, lambda r: text if args.output is None
         else f"{len(values)} parameters of {_fqn(args.node)} written to {args.output}")
    return 0


def _text_of_load(r: dict[str, Any]) -> str:
    return "\n".join(f"{x['name']}: {x['status'] if x['status'] != 'failed' else 'FAILED'}"
                     + (f": {x['reason']}" if x["reason"] else "") for x in r["results"])


def _handle_load(args: argparse.Namespace) -> int:
    import dataclasses

    from maglev_experiments.rig.param_file import read_params_file
    from maglev_experiments.rig.param_load import load_params

    values = read_params_file(args.file.read_text(encoding="utf-8"), _fqn(args.node), source=str(args.file))
    with _client(args.node, args.timeout) as client:
        results = load_params(client, values, atomic=not args.non_atomic)
    result = {"node": args.node, "file": str(args.file), "atomic": not args.non_atomic,
              "results": [dataclasses.asdict(r) for r in results]}
    emit(result, args.json, _text_of_load)
    return 1 if any(r.status in ("failed", "not set") for r in results) else 0


def add_common_options(p: argparse.ArgumentParser, node_default: str | None) -> None:
    """The node (positional, or ``--node`` with a default), ``--timeout`` and ``--json``."""
    if node_default is None:
        p.add_argument("node", type=node_name, help="fully qualified node name, e.g. /maglev_controller")
    else:
        p.add_argument("--node", type=node_name, default=node_default,
                       help=f"controller node (default {node_default})")
    p.add_argument("--timeout", type=real("s", gt=0), default=5.0,
                   help="seconds to wait for the node's service (default 5)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("param", help=help_of("param"))
    psub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    ps = psub.add_parser("set", help="set one parameter (value parsed as YAML, like ros2 param set)")
    add_common_options(ps, None)
    ps.add_argument("name", type=_parameter_name, help="parameter name, e.g. pd.kp")
    ps.add_argument("value", help="new value, read as YAML (1 -> int, 1.0 -> float, lqr -> text)")
    ps.set_defaults(handler=_handle_set)
    pg = psub.add_parser("get", help="print one parameter")
    add_common_options(pg, None)
    pg.add_argument("name", type=_parameter_name, help="parameter name, e.g. controller")
    pg.set_defaults(handler=_handle_get)
    pl = psub.add_parser("list", help="list a node's parameter names")
    add_common_options(pl, None)
    pl.set_defaults(handler=_handle_list)
    pd = psub.add_parser("describe", help="type, description, read-only and ranges of parameters "
                         "(all of them without NAME), like ros2 param describe")
    add_common_options(pd, None)
    pd.add_argument("names", nargs="*", type=_parameter_name, metavar="NAME", help="parameter names, e.g. controller")
    pd.set_defaults(handler=_handle_describe)
    pu = psub.add_parser("dump", help="every parameter as a params file (/node: {ros__parameters: ...}), "
                         "which --ros-args --params-file and 'maglev param load' read")
    add_common_options(pu, None)
    pu.add_argument("--output", type=output_file, default=None, metavar="FILE",
                    help="write the YAML to FILE (default: print it)")
    pu.set_defaults(handler=_handle_dump)
    po = psub.add_parser("load", help="set the parameters a params file holds for the node: all or nothing, "
                         "read-only ones skipped (exit 1 naming each that failed)")
    add_common_options(po, None)
    po.add_argument("file", type=input_file, metavar="FILE", help="params file, e.g. from 'maglev param dump'")
    po.add_argument("--non-atomic", action="store_true",
                    help="set each parameter on its own, as ros2 param load does (a bad one leaves the others set)")
    po.set_defaults(handler=_handle_load)
