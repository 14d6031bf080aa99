"""What the experiment node learns about the running rig from its nodes' parameters.

The plant node's ``model``, ``params``, ``rate_hz``, ``mode`` and ``wait_for_force`` and the
controller node's ``controller``, ``setpoint_gap_m`` and ``<law>.<setting>`` values are read
through their parameter services (``rclpy.parameter_client.AsyncParameterClient``), so the same
code serves an in-process graph and a rig running in other processes. All calls are awaited from
the action's execute coroutine: nothing blocks the executor.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.task import Future

from maglev_experiments import __version__
from maglev_experiments.bags.metadata import ExperimentMetadata
from maglev_experiments.errors import GraphError
from maglev_plant.models import load_model

PLANT_PARAMETERS = ("model", "params", "rate_hz", "mode", "wait_for_force")
POLL_S = 0.05
#: A parameter service call gets this long to answer (s): a live node answers in ms; a slow,
#: loaded machine in well under a second.
CALL_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class RigInfo:
    """The rig an experiment runs on. Units: Hz, m."""

    plant_node: str
    controller_node: str
    model: str
    params: str
    param_set: str
    rate_hz: float
    mode: str
    wait_for_force: bool
    law: str
    setpoint_gap_m: float
    n_actuators: int
    gains: dict[str, Any] = field(default_factory=dict)
    plant_parameters: dict[str, Any] = field(default_factory=dict)

    def node_of(self, role: str) -> str:
        """The fully qualified name of the rig's ``"plant"`` or ``"controller"`` node."""
        if role not in ("plant", "controller"):
            raise ValueError(f"role: must be 'plant' or 'controller', not {role!r}")
        return self.plant_node if role == "plant" else self.controller_node

    def metadata(self, protocol: str, protocol_params: dict[str, Any], **extra: Any) -> ExperimentMetadata:
        """The bag's ``maglev.experiment`` record for a run of ``protocol`` on this rig."""
        return ExperimentMetadata(
            protocol=protocol,
            sample_rate_hz=self.rate_hz,
            software_version=__version__,
            protocol_params=protocol_params,
            model=self.model,
            param_set=self.param_set,
            controller=self.law,
            gains=self.gains,
            extra={
                "mode": self.mode,
                "plant_node": self.plant_node,
                "controller_node": self.controller_node,
                "plant_parameters": self.plant_parameters,
                **extra,
            },
        )


def node_path(node: Node, name: str) -> str:
    """Fully qualified name of node ``name`` (relative names resolve in ``node``'s namespace)."""
    if name.startswith("/"):
        return name
    ns = node.get_namespace().rstrip("/")
    return f"{ns}/{name}"


def sleep(node: Node, seconds: float) -> Future[None]:
    """A future completed after ``seconds`` of wall time (a one-shot timer; await it in a coroutine)."""
    future: Future[None] = Future()

    def fire() -> None:
        node.destroy_timer(timer)
        if not future.done():
            future.set_result(None)

    timer = node.create_timer(seconds, fire)
    return future


async def wait_ready(node: Node, client: AsyncParameterClient, target: str, timeout_s: float) -> None:
    """Wait (without blocking the executor) until ``target``'s parameter services answer."""
    deadline = time.monotonic() + timeout_s
    while not client.services_are_ready():
        if time.monotonic() > deadline:
            raise GraphError(
                f"no node {target} answers its parameter services within {timeout_s:g} s "
                "(is the rig up, on this ROS_DOMAIN_ID?)"
            )
        await sleep(node, POLL_S)


async def answer(node: Node, future: Any, target: str, what: str, timeout_s: float = CALL_TIMEOUT_S) -> Any:
    """The result of a service call ``future`` to ``target``, or GraphError after ``timeout_s``:
    a peer that dies during the call never answers, and nothing here may wait forever."""
    deadline = time.monotonic() + timeout_s
    while not future.done():
        if time.monotonic() > deadline:
            raise GraphError(f"{target} did not answer {what} within {timeout_s:g} s (did it stop?)")
        await sleep(node, POLL_S)
    return future.result()


async def get_values(client: AsyncParameterClient, target: str, names: list[str], *,
                     node: Node | None = None) -> dict[str, Any]:
    """``{name: value}`` of ``target``'s parameters; a missing one is a GraphError naming it (with
    ``node``, a peer that does not answer within CALL_TIMEOUT_S is one too)."""
    future = client.get_parameters(names)
    response = await (answer(node, future, target, "get_parameters") if node is not None else future)
    assert response is not None  # a completed call has its response (rclpy types results as Optional)
    values = [parameter_value_to_python(v) for v in response.values]
    out = dict(zip(names, values, strict=True))
    missing = [n for n, v in out.items() if v is None]
    if missing:
        raise GraphError(f"{target} has no parameter {missing[0]!r}: is it a maglev node?")
    return out


async def set_value(client: AsyncParameterClient, name: str, value: Any, *, node: Node | None = None,
                    timeout_s: float = 2.0) -> tuple[bool, str]:
    """Set one parameter; ``(successful, reason)``. With ``node`` the wait is bounded by
    ``timeout_s`` (a peer that died never answers): ``(False, "no answer ...")`` then."""
    future = client.set_parameters([Parameter(name, value=value)])
    if node is not None:
        try:
            response = await answer(node, future, "the node", "set_parameters", timeout_s)
        except GraphError:
            return False, f"no answer within {timeout_s:g} s"
    else:
        response = await future
    result = response.results[0]
    return bool(result.successful), str(result.reason)


def _param_set_name(model: Any, params: str) -> str:
    source = getattr(model, "source", "") or params
    if params.endswith((".yaml", ".yml")) or "/" in params:
        import yaml

        try:
            with open(params, encoding="utf-8") as f:
                return str(yaml.safe_load(f).get("name", source))
        except OSError:
            return source
    return source


async def read_rig(
    node: Node,
    plant_node: str,
    controller_node: str,
    timeout_s: float,
    clients: dict[str, AsyncParameterClient],
) -> RigInfo:
    """Read the rig's parameters (``clients`` caches one client per target node).

    Raises
    ------
    GraphError
        A node does not answer within ``timeout_s`` or lacks a parameter.
    """
    plant_path, ctrl_path = node_path(node, plant_node), node_path(node, controller_node)
    for target in (plant_path, ctrl_path):
        if target not in clients:
            clients[target] = AsyncParameterClient(node, target)
        await wait_ready(node, clients[target], target, timeout_s)
    plant = await get_values(clients[plant_path], plant_path, list(PLANT_PARAMETERS), node=node)
    ctrl = await get_values(clients[ctrl_path], ctrl_path, ["controller", "setpoint_gap_m"], node=node)
    law = str(ctrl["controller"])
    listed = await answer(node, clients[ctrl_path].list_parameters(prefixes=[law], depth=0), ctrl_path,
                          "list_parameters")
    gain_names = sorted(n for n in listed.result.names if n.startswith(f"{law}."))
    gains = await get_values(clients[ctrl_path], ctrl_path, gain_names, node=node) if gain_names else {}
    model = load_model(str(plant["model"]), str(plant["params"]) or None)
    return RigInfo(
        plant_node=plant_path,
        controller_node=ctrl_path,
        model=str(plant["model"]),
        params=str(plant["params"]),
        param_set=_param_set_name(model, str(plant["params"])),
        rate_hz=float(plant["rate_hz"]),
        mode=str(plant["mode"]),
        wait_for_force=bool(plant["wait_for_force"]),
        law=law,
        setpoint_gap_m=float(ctrl["setpoint_gap_m"]),
        n_actuators=int(model.n_inputs),
        gains=gains,
        plant_parameters=dataclasses.asdict(model.params),
    )
