"""Load a params file's values into a running node (``ros2 param load``, made all-or-nothing).

``ros2 param load`` sends every value of the file in one non-atomic request: each is set on its
own, a read-only one fails with the node's reason, and a bad value leaves the others applied. Here,
by default, the values that differ from the node's are set in one ``set_parameters_atomically``
request, so the node's on-set callback judges them together (the controller designs the law from
all of them at once) and a rejected value changes nothing. Before that the file is checked against
the node: a read-only parameter is skipped with a note (a dump holds them, and ``--params-file``
needs them), a name the node does not declare or a value of the wrong type fails naming the
parameter, and then nothing is set. ``atomic=False`` sets each on its own, as ``ros2 param load``.
``use_sim_time`` is a parameter like any other, as in ``ros2 param dump|load``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from rclpy.parameter import Parameter

from maglev_experiments.rig.param_client import TYPE_NAMES, ParamClient, ParamDescription

__all__ = ["LoadResult", "LoadStatus", "load_params"]

#: set: the node took it; unchanged: the node had it already; skipped: read-only, not sent;
#: failed: the node or the check refused it (the reason says why); not set: another one failed.
LoadStatus = Literal["set", "unchanged", "skipped", "failed", "not set"]


@dataclass(frozen=True)
class LoadResult:
    """What became of one parameter of the file."""

    name: str
    status: LoadStatus
    reason: str = ""


def _type_name(value: Any) -> str:
    try:
        return TYPE_NAMES[Parameter.Type.from_parameter_value(value).value]
    except TypeError:
        return type(value).__name__


def _same(a: Any, b: Any) -> bool:
    """Equal values of one type (NaN equals NaN; arrays compare by elements)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, (str, bool, int, float)) or isinstance(b, (str, bool, int, float)):
        return type(a) is type(b) and a == b
    return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))


def _check(d: ParamDescription, now: Any, value: Any) -> LoadResult | None:
    """The outcome decided without asking the node to set it, or None: send it."""
    if d.read_only:
        differs = "" if _same(now, value) else f"; the node keeps {now!r}, not the file's {value!r}"
        return LoadResult(d.name, "skipped", f"read-only, fixed at the node's start{differs}")
    if not d.dynamic_typing and _type_name(value) != d.type:
        return LoadResult(d.name, "failed", f"is a {d.type} parameter, the file gives {_type_name(value)} {value!r}")
    if _same(now, value):
        return LoadResult(d.name, "unchanged")
    return None


def _set_atomically(client: ParamClient, values: dict[str, Any]) -> dict[str, LoadResult]:
    ok, reason = client.set_atomically(values)
    if ok:
        return {n: LoadResult(n, "set") for n in values}
    named = [n for n in values if n in reason]
    if len(named) == 1:  # the node's reason names the one at fault
        return {n: LoadResult(n, "failed", reason) if n == named[0]
                else LoadResult(n, "not set", f"rejected with {named[0]} (atomic load)") for n in values}
    if len(values) > 1:
        reason = f"rejected together (atomic load of {', '.join(values)}): {reason}"
    return {n: LoadResult(n, "failed", reason) for n in values}


def load_params(client: ParamClient, values: Mapping[str, Any], *, atomic: bool = True) -> list[LoadResult]:
    """Set ``values`` (a params file's) on ``client``'s node; one :class:`LoadResult` each, in order."""
    declared = set(client.list())
    known = [n for n in values if n in declared]
    outcome = {n: LoadResult(n, "failed", f"{client.target} declares no such parameter")
               for n in values if n not in declared}
    descriptions = {d.name: d for d in client.describe(known)} if known else {}
    now = client.get(known) if known else {}
    to_set: dict[str, Any] = {}
    for name in known:
        decided = _check(descriptions[name], now[name], values[name])
        if decided is None:
            to_set[name] = values[name]
        else:
            outcome[name] = decided
    failed = [r.name for r in outcome.values() if r.status == "failed"]
    if to_set and atomic and failed:
        outcome.update({n: LoadResult(n, "not set", f"{failed[0]} failed (atomic load: all or nothing)")
                        for n in to_set})
    elif to_set and atomic:
        outcome.update(_set_atomically(client, to_set))
    elif to_set:
        outcome.update({n: LoadResult(n, "set" if ok else "failed", why) for n, ok, why in client.set(to_set)})
    return [outcome[n] for n in values]
