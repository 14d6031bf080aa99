"""A blocking client for a remote node's parameter services (what ``ros2 param`` does).

Uses rcl_interfaces' ``SetParameters``/``GetParameters``/``ListParameters`` services of
``/<node>``, from a private context, so it works from any process on the same domain.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import rclpy
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.context import Context
from rclpy.parameter import Parameter, parameter_value_to_python

from maglev_experiments.errors import GraphError
from maglev_plant.ros_spin import make_executor

if TYPE_CHECKING:
    from rclpy.client import Client


class ParamClientError(GraphError):
    """The node's parameter service did not answer in time (or ROS could not start here)."""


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
        self._executor = make_executor(self._context)
        self._executor.add_node(self._node)

    def __enter__(self) -> ParamClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self._executor.shutdown()
        self._node.destroy_node()
        self._context.try_shutdown()

    def _call(self, srv_type: type, suffix: str, request: Any) -> Any:
        client: Client[Any, Any] = self._node.create_client(srv_type, f"{self.target}/{suffix}")
        try:
            if not client.wait_for_service(timeout_sec=self.timeout_s):
                raise ParamClientError(f"no node {self.target} answers on {self.target}/{suffix} "
                                       f"within {self.timeout_s:g} s (is it running, on this ROS_DOMAIN_ID?)")
            future = client.call_async(request)
            self._executor.spin_until_future_complete(future, timeout_sec=self.timeout_s)
            if not future.done():
                raise ParamClientError(f"{self.target}/{suffix} did not answer within {self.timeout_s:g} s")
            return future.result()
        finally:
            self._node.destroy_client(client)

    def set(self, values: dict[str, Any]) -> list[tuple[str, bool, str]]:
        """Set each parameter (one atomic request per parameter, like ``ros2 param set``)."""
        out = []
        for name, value in values.items():
            request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
            result = self._call(SetParameters, "set_parameters", request).results[0]
            out.append((name, bool(result.successful), result.reason))
        return out

    def get(self, names: list[str]) -> dict[str, Any]:
        response = self._call(GetParameters, "get_parameters", GetParameters.Request(names=names))
        values = {}
        for name, value in zip(names, response.values, strict=True):
            if value.type == ParameterType.PARAMETER_NOT_SET:
                raise ParamClientError(f"{self.target} has no parameter {name!r}")
            values[name] = parameter_value_to_python(value)
        return values

    def list(self) -> list[str]:
        response = self._call(ListParameters, "list_parameters", ListParameters.Request(depth=0))
        return sorted(response.result.names)
