"""A blocking client for a remote node's parameter services (what ``ros2 param`` does).

Built on :class:`rclpy.parameter_client.AsyncParameterClient` (the client ``ros2 param`` itself
uses), from a private context and node, so it works from any process on the same domain. Each
call waits for its answer by spinning the project's executor (:func:`maglev_plant.ros_spin.make_executor`,
always with a timeout) and raises :class:`ParamClientError` naming the node when it does not come.

Three things are ours, not AsyncParameterClient's: the wait for the services polls every
:data:`READY_POLL_S` (its ``wait_for_services`` sleeps 0.25 s between looks, a quarter second
added to every command); a read is sent again after :data:`RESEND_S` without an answer, and a set
is sent only once a read was answered (services look ready here once this side has matched the
node's endpoints, but the node's reply is dropped by the rmw if it has not yet matched this
client's reply reader -- discovery here sometimes takes 3 s); and a name the node does not have
is an error naming it (the services then answer with an empty list, which says only that one of
the names was unknown).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.context import Context
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.task import Future

from maglev_experiments.errors import GraphError
from maglev_plant.ros_spin import SPIN_SLICE_S, make_executor

__all__ = ["READY_POLL_S", "RESEND_S", "TYPE_NAMES", "ParamClient", "ParamClientError", "ParamDescription", "SetResult"]

#: How often the wait for a node's parameter services looks at the graph again, s.
READY_POLL_S = 0.02
#: A read not answered this long is sent again (a lost reply; a live node answers in ms), s.
RESEND_S = 1.0

#: ``ros2 param describe``'s names of the parameter types.
TYPE_NAMES = {
    ParameterType.PARAMETER_NOT_SET: "not set", ParameterType.PARAMETER_BOOL: "boolean",
    ParameterType.PARAMETER_INTEGER: "integer", ParameterType.PARAMETER_DOUBLE: "double",
    ParameterType.PARAMETER_STRING: "string", ParameterType.PARAMETER_BYTE_ARRAY: "byte array",
    ParameterType.PARAMETER_BOOL_ARRAY: "boolean array", ParameterType.PARAMETER_INTEGER_ARRAY: "integer array",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double array", ParameterType.PARAMETER_STRING_ARRAY: "string array",
}


class ParamClientError(GraphError):
    """The node's parameter service did not answer in time, lacks a parameter, or ROS could not start here."""


#: One parameter's outcome of a set: (name, successful, reason).
SetResult = tuple[str, bool, str]


@dataclass(frozen=True)
class ParamDescription:
    """A parameter's descriptor, as ``ros2 param describe`` shows it (ranges as (from, to, step))."""

    name: str
    type: str
    description: str
    read_only: bool
    dynamic_typing: bool
    additional_constraints: str
    integer_range: tuple[int, int, int] | None
    floating_point_range: tuple[float, float, float] | None

    @classmethod
    def from_msg(cls, d: ParameterDescriptor) -> ParamDescription:
        ints = d.integer_range[0] if d.integer_range else None
        floats = d.floating_point_range[0] if d.floating_point_range else None
        return cls(
            name=d.name, type=TYPE_NAMES.get(d.type, f"type {d.type}"), description=d.description,
            read_only=bool(d.read_only), dynamic_typing=bool(d.dynamic_typing),
            additional_constraints=d.additional_constraints,
            integer_range=None if ints is None else (int(ints.from_value), int(ints.to_value), int(ints.step)),
            floating_point_range=None if floats is None else (
                float(floats.from_value), float(floats.to_value), float(floats.step)))


class ParamClient:
    """``with ParamClient("/maglev_controller") as c: c.set({"controller": "lqr"})``."""

    def __init__(self, node: str, *, timeout_s: float = 5.0) -> None:
        if not (math.isfinite(timeout_s) and timeout_s > 0):
            raise ValueError(f"timeout_s: must be a finite number of seconds > 0, not {timeout_s!r}")
        self.target = node if node.startswith("/") else "/" + node
        self.timeout_s = timeout_s
        self._context = Context()
        try:
            rclpy.init(context=self._context)
        except RuntimeError as exc:  # rclpy's RCLError: e.g. a ROS_DOMAIN_ID that is no domain
            raise ParamClientError(f"cannot start ROS in this process: {exc}") from None
        self._node = rclpy.create_node("maglev_param_client", context=self._context,
                                       start_parameter_services=False)
        self._client = AsyncParameterClient(self._node, self.target)  # its service clients, before spinning
        self._executor = make_executor(self._context)
        self._executor.add_node(self._node)
        self._ready = False
        self._heard = False  # the node answered a request of this client

    def __enter__(self) -> ParamClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self._executor.shutdown()
        self._node.destroy_node()
        self._context.try_shutdown()

    def _wait_ready(self, service: str) -> None:
        deadline = time.monotonic() + self.timeout_s
        while not self._ready:
            self._ready = self._client.services_are_ready()
            if not self._ready and time.monotonic() > deadline:
                raise ParamClientError(f"no node {self.target} answers on {self.target}/{service} within "
                                       f"{self.timeout_s:g} s (is it running, on this ROS_DOMAIN_ID?)")
            if not self._ready:
                time.sleep(READY_POLL_S)  # discovery runs on DDS's threads: nothing to spin meanwhile

    def _answer(self, service: str, call: Any, *args: Any, resend: bool = True) -> Any:
        """The response of ``call(*args)`` (a method of the AsyncParameterClient using ``service``);
        ``resend``: a read, sent again after RESEND_S without an answer."""
        self._wait_ready(service)
        if not resend and not self._heard:
            self.list()  # the node answers this client: it has matched its reply readers too
        deadline = time.monotonic() + self.timeout_s
        futures: list[Future[Any]] = []
        sent_at = -math.inf
        while not any(f.done() for f in futures):
            now = time.monotonic()
            if now > deadline:
                raise ParamClientError(f"{self.target}/{service} did not answer within {self.timeout_s:g} s")
            if not futures or (resend and now - sent_at > RESEND_S):
                futures.append(call(*args))
                sent_at = now
            # back in SPIN_SLICE_S to look at an earlier request's answer too
            self._executor.spin_until_future_complete(futures[-1], timeout_sec=min(deadline - now, SPIN_SLICE_S))
        self._heard = True
        return next(f for f in futures if f.done()).result()

    def _missing(self, names: list[str]) -> ParamClientError:
        known = set(self.list())
        unknown = [n for n in names if n not in known] or names
        return ParamClientError(f"{self.target} has no parameter {unknown[0]!r}")

    def set(self, values: dict[str, Any]) -> list[SetResult]:
        """Set each parameter on its own (one request, not atomic: what ``ros2 param set|load`` do)."""
        params = [Parameter(name, value=value) for name, value in values.items()]
        response = self._answer("set_parameters", self._client.set_parameters, params, resend=False)
        return [(p.name, bool(r.successful), str(r.reason)) for p, r in zip(params, response.results, strict=True)]

    def set_atomically(self, values: dict[str, Any]) -> tuple[bool, str]:
        """Set all or none: one on-set validation of them together; ``(successful, reason)``."""
        params = [Parameter(name, value=value) for name, value in values.items()]
        response = self._answer("set_parameters_atomically", self._client.set_parameters_atomically, params,
                                resend=False)
        return bool(response.result.successful), str(response.result.reason)

    def get(self, names: list[str]) -> dict[str, Any]:
        response = self._answer("get_parameters", self._client.get_parameters, names)
        if len(response.values) != len(names):  # rclpy answers an unknown name with no values at all
            raise self._missing(names)
        values = {}
        for name, value in zip(names, response.values, strict=True):
            if value.type == ParameterType.PARAMETER_NOT_SET:
                raise ParamClientError(f"{self.target} has no parameter {name!r}")
            values[name] = parameter_value_to_python(value)
        return values

    def describe(self, names: list[str]) -> list[ParamDescription]:
        response = self._answer("describe_parameters", self._client.describe_parameters, names)
        if len(response.descriptors) != len(names):
            raise self._missing(names)
        return [ParamDescription.from_msg(d) for d in response.descriptors]

    def values(self) -> dict[str, Any]:
        """Every parameter of the node, by name (sorted)."""
        names = self.list()
        return self.get(names) if names else {}

    def list(self) -> list[str]:  # (last: in the class body below it, 'list' is this method)
        response = self._answer("list_parameters", self._client.list_parameters)
        return sorted(response.result.names)
