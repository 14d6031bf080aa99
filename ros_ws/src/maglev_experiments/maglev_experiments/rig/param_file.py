"""The ROS 2 parameters file (what ``--ros-args --params-file`` reads and ``ros2 param dump`` writes).

ROS-free. ``/node_fqn: {ros__parameters: {...}}``, a dotted name ``pd.kp`` as the nested map
``pd: {kp: ...}``. :func:`dump_params_file` writes one node's values so that the file both starts a
fresh node (``--params-file``) and loads into a running one; :func:`read_params_file` reads what
applies to one node, matching the node keys as rcl does (``/**`` any namespaces, ``*`` one name;
a later key overrides an earlier one) and refuses a malformed file naming the field at fault.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import yaml

__all__ = ["PARAMETERS_KEY", "ParamFileError", "dump_params_file", "node_key_matches", "read_params_file"]

PARAMETERS_KEY = "ros__parameters"

#: A parameter value a params file can hold: a scalar or a list of one scalar type.
_SCALARS = (bool, int, float, str)


class ParamFileError(ValueError):
    """A parameters file that is not valid YAML, has no entry for the node, or holds no parameter map."""


def _nested(values: Mapping[str, Any]) -> dict[str, Any]:
    """``{"pd.kp": 1.0}`` -> ``{"pd": {"kp": 1.0}}`` (what ``ros2 param dump`` writes)."""
    out: dict[str, Any] = {}
    for name in sorted(values):
        *path, leaf = name.split(".")
        level = out
        for i, part in enumerate(path):
            level = level.setdefault(part, {})
            if not isinstance(level, dict):
                raise ParamFileError(f"parameters {'.'.join(path[:i + 1])!r} and {name!r}: a params file "
                                     "cannot hold both a value and a group of that name")
        if isinstance(level.get(leaf), dict):
            raise ParamFileError(f"parameter {name!r} is also a group of parameters: a params file cannot hold both")
        value = values[name]
        level[leaf] = value if isinstance(value, (*_SCALARS, bytes)) else list(value)  # (arrays come as array.array)
    return out


def dump_params_file(node: str, values: Mapping[str, Any]) -> str:
    """The YAML text of a params file setting ``values`` on ``node`` (its fully qualified name)."""
    if not node.startswith("/"):
        raise ValueError(f"node: a fully qualified name starting with '/', not {node!r}")
    return yaml.safe_dump({node: {PARAMETERS_KEY: _nested(values)}}, default_flow_style=False)


def node_key_matches(key: str, node: str) -> bool:
    """Whether a params file's node key applies to ``node`` (fully qualified), as rcl matches them."""
    # (ROS 2's command-line design: '*' one token, '**' zero or more; no partial match such as 'foo*')
    regex = "".join("(/[^/]+)*" if part == "**" else "/[^/]+" if part == "*" else "/" + re.escape(part)
                    for part in key.strip("/").split("/"))
    return re.fullmatch(regex, node) is not None


def _check_value(field: str, value: Any) -> Any:
    if isinstance(value, _SCALARS):
        return value
    if isinstance(value, list):
        kinds = {bool if isinstance(v, bool) else type(v) for v in value}
        if not kinds <= set(_SCALARS) or len(kinds) > 1:
            raise ParamFileError(f"{field}: a list must hold values of one type (booleans, integers, numbers or "
                                 f"text), got {value!r}")
        return value
    raise ParamFileError(f"{field}: not a parameter value (a number, text, boolean or list of one of them), "
                         f"got {value!r}")


def _flatten(field: str, tree: Mapping[Any, Any], prefix: str, out: dict[str, Any]) -> None:
    for key, value in tree.items():
        name = f"{prefix}{key}"
        where = f"{field}.{key}"
        if not isinstance(key, str) or not key:
            raise ParamFileError(f"{field}: parameter name {key!r} is not text")
        if isinstance(value, dict):
            _flatten(where, value, name + ".", out)
        else:
            out[name] = _check_value(where, value)


def read_params_file(text: str, node: str, *, source: str = "params file") -> dict[str, Any]:
    """``{name: value}`` the file ``text`` sets on ``node`` (fully qualified), in file order.

    Raises
    ------
    ParamFileError
        Not YAML, not a map of node keys, no key for ``node``, or a key without a ``ros__parameters``
        map; each message names ``source`` and the field.
    """
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParamFileError(f"{source}: not valid YAML: {' '.join(str(exc).split())}") from None
    if not isinstance(doc, dict):
        raise ParamFileError(f"{source}: must be a map of node names to {{{PARAMETERS_KEY}: ...}}, "
                             f"got {type(doc).__name__}")
    values: dict[str, Any] = {}
    matched = [key for key in doc if isinstance(key, str) and node_key_matches(key, node)]
    for key in matched:
        entry = doc[key]
        if not isinstance(entry, dict) or not isinstance(entry.get(PARAMETERS_KEY), dict):
            raise ParamFileError(f"{source}: {key}: must hold a map {PARAMETERS_KEY}: {{name: value, ...}}, "
                                 f"got {entry!r}")
        _flatten(f"{source}: {key}.{PARAMETERS_KEY}", entry[PARAMETERS_KEY], "", values)
    if not matched:
        raise ParamFileError(f"{source}: no entry for node {node} (its node keys: "
                             f"{', '.join(map(str, doc)) or 'none'})")
    return values
