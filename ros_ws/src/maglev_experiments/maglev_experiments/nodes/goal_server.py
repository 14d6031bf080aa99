"""The experiment node's goal side: the ``run_experiment`` action and ``validate_experiment`` service.

:class:`GoalServer` receives the :class:`~maglev_experiments.nodes.experiment.ExperimentNode` and
forwards into it: a goal is validated (``protocol_from_goal``; a bad field rejects it, the reason
logged and published on ``experiment/info``), one goal runs at a time, and the execute coroutine
reads the rig (:mod:`maglev_experiments.rig.info`; a protocol the rig cannot run, such as a
frequency above its Nyquist rate, aborts the goal naming the field), switches a lock-step plant's
``wait_for_force`` on for the run (and back), arms the node and awaits the run's outcome. Nothing
here runs per sample.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from maglev_interfaces.action import RunExperiment
from maglev_interfaces.srv import ValidateExperiment
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from std_msgs.msg import String

from maglev_experiments.errors import GraphError
from maglev_experiments.protocols import ProtocolError
from maglev_experiments.protocols.experiment_run import protocol_from_goal
from maglev_experiments.protocols.experiment_session import ExperimentSession
from maglev_experiments.rig.info import read_rig, set_value

if TYPE_CHECKING:
    from maglev_experiments.nodes.experiment import ExperimentNode


class GoalServer:
    """The action server and validation service of an experiment node (``node``)."""

    def __init__(self, node: ExperimentNode) -> None:
        self.node = node
        self.server = ActionServer(
            node,
            RunExperiment,
            "run_experiment",
            execute_callback=self._execute,
            goal_callback=self._on_goal,
            cancel_callback=self._on_cancel,
        )
        self.service = node.create_service(ValidateExperiment, "validate_experiment", self._on_validate)

    def destroy(self) -> None:
        """Destroy the action server (``Node.destroy_node`` does not: an action server is a waitable,
        and one left to the garbage collector keeps the node's handle, its participant and the
        server's endpoints on the domain, answering nothing)."""
        self.server.destroy()

    def _on_cancel(self, goal_handle: Any) -> CancelResponse:
        self.node.request_cancel(goal_handle)
        return CancelResponse.ACCEPT

    def _on_goal(self, goal: RunExperiment.Goal) -> GoalResponse:
        if self.node.busy:
            self._reject("goal", "an experiment is already running on this node")
            return GoalResponse.REJECT
        try:
            protocol_from_goal(goal.protocol, goal.params_json)
        except ProtocolError as exc:
            self._reject(exc.field, str(exc))
            return GoalResponse.REJECT
        self.node.busy = True  # until the goal ends: one experiment at a time
        self.node.get_logger().info(f"goal accepted: {goal.protocol} {goal.params_json}")
        return GoalResponse.ACCEPT

    def _reject(self, field_name: str, message: str) -> None:
        self.node.get_logger().warning(f"goal rejected: {message}")
        self.node.pub_info.publish(
            String(data=json.dumps({"event": "rejected", "field": field_name, "message": message}))
        )

    def _on_validate(self, request: Any, response: Any) -> Any:
        try:
            protocol = protocol_from_goal(request.protocol, request.params_json)
        except ProtocolError as exc:
            response.valid, response.field, response.message = False, exc.field, str(exc)
            return response
        response.valid = True
        response.protocol_json = json.dumps(protocol.describe())
        response.duration_s = float(protocol.total_duration_s)
        return response

    async def _execute(self, goal_handle: Any) -> RunExperiment.Result:
        request = goal_handle.request
        restore_wait = False
        try:
            protocol = protocol_from_goal(request.protocol, request.params_json)
            node = self.node
            rig = await read_rig(
                node, node.plant_node, node.controller_node, node.rig_timeout_s, node.param_clients
            )
            session = ExperimentSession(protocol, rig=rig)  # what the rig cannot run (a rate) fails here
            if rig.mode == "lockstep" and not rig.wait_for_force:
                ok, reason = await set_value(self.node.param_clients[rig.plant_node], "wait_for_force", True,
                                             node=self.node, timeout_s=node.rig_timeout_s)
                if not ok:
                    raise GraphError(f"{rig.plant_node} refused wait_for_force = true: {reason}")
                restore_wait = True
        except (GraphError, ProtocolError) as exc:
            self.node.busy = False
            goal_handle.abort()
            return RunExperiment.Result(success=False, message=str(exc), summary_json="{}")
        active = self.node.arm(session, goal_handle)
        finished = await active.outcome
        assert finished is not None  # the node sets an (outcome, message) pair and never cancels it
        outcome, message = finished
        if restore_wait:  # bounded: after a fault the plant may be gone
            await set_value(self.node.param_clients[rig.plant_node], "wait_for_force", False, node=self.node)
        self.node.busy = False
        {"succeeded": goal_handle.succeed, "canceled": goal_handle.canceled}.get(outcome, goal_handle.abort)()
        return RunExperiment.Result(
            success=outcome == "succeeded",
            message=message,
            summary_json=json.dumps(self.node.last_summary or {}),
        )
