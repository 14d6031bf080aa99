"""The controller node: a thin ROS 2 adapter over the law registry and ``ControllerRuntime``.

Subscribes ``gap`` and ``coil_current``; for every sample whose gap and current have
both arrived it runs the active law's discrete form once and publishes
``coil_command`` (same ``sample_index``) and ``controller_status``.

Parameters: ``controller`` chooses the law at runtime (``ros2 param set
/maglev_controller controller lqr``); every law setting is a parameter
``<law>.<setting>`` with a descriptor (description, unit, range). A change is
validated in the on-set callback (known law, finite, in range, nominal loop stable
at the node's rate) and applied in the post-set callback, between two samples and
bumplessly; a rejected change leaves the running law exactly as it was.
Measurements and commands travel as pre-serialized CDR (see ``maglev_plant.wire``).

Faults it reports (log once, ``controller_status.error``): a plant silent for ``peer_timeout_s``
after it had been heard, and a second plant claiming the rig (``rig_claim``). It follows one sample
sequence: a lower index while that sequence is alive is another plant's and is not answered (the
later plant stops by itself); once the sequence has been silent for ``RESTART_SILENCE_S`` a lower
index is a restarted plant, and the law restarts at rest.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from maglev_interfaces.msg import CoilCommand
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from maglev_control import ControllerRejected, ControllerRuntime, design_controller, get_law, list_laws
from maglev_control.controller import LinearController, unclipped
from maglev_control.errors import MaglevControlError
from maglev_control.settings import SettingSpec
from maglev_plant.errors import MaglevPlantError
from maglev_plant.finite import all_finite
from maglev_plant.graph_contract import (
    COIL_COMMAND,
    COIL_CURRENT,
    CONTROLLER_STATUS,
    GAP,
    Unpublished,
    publisher,
    subscription,
)
from maglev_plant.linear import LinearModel
from maglev_plant.local_delivery import local_delivery
from maglev_plant.models import load_model
from maglev_plant.rig_claim import Claim
from maglev_plant.rig_claim_ros import ClaimWatcher
from maglev_plant.ros_spin import run_node_process
from maglev_plant.steady_timer import steady_timer
from maglev_plant.wire import WireFormatError

MODE_OF = {"current": CoilCommand.MODE_CURRENT, "voltage": CoilCommand.MODE_VOLTAGE}
STRUCTURAL = ("model", "params", "rate_hz", "clip_command")
#: A sample index that goes back is a restarted plant once the sequence being followed has been
#: silent this long (s); before that it is another plant's, and ignored.
RESTART_SILENCE_S = 0.5


@dataclass(frozen=True)
class _Candidate:
    """A validated law, ready to be switched in by the post-set callback."""

    law: str
    setpoint_gap_m: float
    controller: LinearController

    @cached_property
    def y_ref(self) -> tuple[float, ...]:
        """The law's measurement reference, gaps (m) first then currents (A), as Python floats."""
        return tuple(self.controller.y_ref.tolist())


def _descriptor(spec: SettingSpec) -> ParameterDescriptor:
    unit = f" [{spec.unit}]" if spec.unit else ""
    choices = f" (one of: {', '.join(spec.choices)})" if spec.choices else ""
    d = ParameterDescriptor(description=f"{spec.description}{unit}{choices}")
    if isinstance(spec.default, bool) or isinstance(spec.default, str):
        return d
    lo = -sys.float_info.max if spec.min is None else spec.min
    hi = sys.float_info.max if spec.max is None else spec.max
    if isinstance(spec.default, int):
        d.integer_range = [IntegerRange(from_value=int(max(lo, -(2**62))), to_value=int(min(hi, 2**62)), step=0)]
    else:
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    return d


class ControllerNode(Node):
    """ROS adapter: measurement topics in, the active law's command out."""

    def __init__(self, *, node_name: str = "maglev_controller", **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        ro = ParameterDescriptor
        model_name: str = self.declare_parameter(
            "model", "ball_inoue", ro(description="Plant model the laws are designed for", read_only=True)).value
        params: str = self.declare_parameter(
            "params", "", ro(description="Parameter set name or YAML path ('' = default)", read_only=True)).value
        self.rate_hz: float = self.declare_parameter(
            "rate_hz", 1000.0, ro(description="Sample rate in Hz (must equal the plant's)", read_only=True,
                                  floating_point_range=[FloatingPointRange(from_value=1.0, to_value=1e6)])).value
        self.dt_s = 1.0 / self.rate_hz
        self.model = load_model(model_name, params or None)
        self._nominal_gap_m = float(self.model.gaps_m(self.model.equilibrium()[0])[0])
        self._linear_cache: dict[float, LinearModel] = {}

        # One parameter per setting of every registered law: "<law>.<setting>".
        nominal = self._linear(self._nominal_gap_m)
        self._settings_of: dict[str, list[str]] = {}
        self._unavailable: dict[str, str] = {}  # law -> why it cannot serve this plant
        for law in list_laws():
            names = []
            try:
                specs = get_law(law).describe_settings(nominal)
            except (MaglevControlError, ValueError) as exc:
                self._unavailable[law] = f"{law} cannot control {model_name}: {exc}"
                self._settings_of[law] = []
                continue
            for spec in specs:
                pname = f"{law}.{spec.name}"
                self.declare_parameter(pname, spec.default, _descriptor(spec))
                names.append(spec.name)
            self._settings_of[law] = names
        self.declare_parameter(
            "setpoint_gap_m", self._nominal_gap_m,
            ro(description="Gap set point in m; the law is re-designed at this operating point",
               floating_point_range=[FloatingPointRange(from_value=1e-5, to_value=1.0)]))
        self.clip_command = bool(self.declare_parameter(
            "clip_command", True,
            ro(description="True: clip the command to the plant's amplifier limits. False: publish the law's "
                           "(finite) output as computed and let the plant's DAC and amplifier clip it -- for a "
                           "disturbance injected between controller and DAC (Hata 8.1.1), which the law must be "
                           "free to cancel", read_only=True)).value)
        initial: str = self.declare_parameter(
            "controller", "pd", ro(description=f"Active control law, one of: {', '.join(list_laws())}")).value
        self.command_mode = MODE_OF[self.model.command_mode]

        try:  # the initial law must be valid too: refuse to start otherwise
            cand = self._build(initial, self._values_now(), self.get_parameter("setpoint_gap_m").value)
        except ControllerRejected as exc:
            raise ControllerRejected(f"initial controller {initial!r}: {exc.reason}") from None
        self.runtime = ControllerRuntime(cand.controller)
        self.active = cand  # the law the parameters describe (runs from the next sample on)
        self.runtime_law = cand.law  # the law that computed the last command
        self._pending: _Candidate | None = None
        self._sample_lock = local_delivery(self.context).sample_lock
        self._switch_at_next_sample: _Candidate | None = None
        self.log_lines: list[str] = []
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)

        self._gap = None  # decoded GapMeasurement record of the latest sample
        self._current = None  # decoded CoilCurrent record
        self._last_index = -1
        self._last_command: np.ndarray | None = None
        self._last_out: bytes | None = None
        self.peer_timeout_s = float(self.declare_parameter(
            "peer_timeout_s", 3.0,
            ro(description="A plant silent this long after it was heard is reported (log, status error), s",
               floating_point_range=[FloatingPointRange(from_value=0.01, to_value=3600.0)])).value)
        self._last_heard_s: float | None = None
        self._last_sequence_s = 0.0  # when the sample sequence being followed last advanced
        self._plant_silent = False
        self.faults: list[str] = []
        self.unpublished = Unpublished(self)
        self.pub_command = publisher(self, COIL_COMMAND)
        self.pub_status = publisher(self, CONTROLLER_STATUS)
        self._inputs = [subscription(self, GAP, self._on_gap, raw=True),
                        subscription(self, COIL_CURRENT, self._on_current, raw=True)]
        self.claims = ClaimWatcher(self, self._on_second_plant)
        steady_timer(self, 0.25, self._check_plant_silent)  # (a liveness check: never on /clock)
        self.get_logger().info(f"law {initial!r} on {model_name} at {self.rate_hz:g} Hz")

    def take_inputs_in_process(self) -> None:
        """Take ``gap`` and ``coil_current`` from the plant's publishers in this process
        (:mod:`maglev_plant.local_delivery`), no longer through DDS: what a rig in one process does
        (``maglev_experiments.rig.graph.build_rig``); two DDS deliveries a sample were a fifth of its
        cost. The law then runs inside the plant's publishing call; ``coil_command`` still goes out
        through DDS, so the plant's next sample never nests in it. Samples of a plant in another
        process no longer reach this controller."""
        delivery = local_delivery(self.context)
        for sub in self._inputs:
            self.destroy_subscription(sub)
        self._inputs = []
        delivery.listen(self.resolve_topic_name(GAP.name), self._on_gap)
        delivery.listen(self.resolve_topic_name(COIL_CURRENT.name), self._on_current)

    # -- law construction ----------------------------------------------------------------
    def _linear(self, gap_m: float) -> LinearModel:
        if gap_m not in self._linear_cache:
            self._linear_cache[gap_m] = self.model.linearize(gap_m)
        return self._linear_cache[gap_m]

    def _values_now(self) -> dict[str, Any]:  # parameter name -> value (of its own type)
        names = self.list_parameters([], 0).names
        return {p.name: p.value for p in self.get_parameters(names)}

    def _build(self, law: str, values: dict[str, Any], setpoint_gap_m: float) -> _Candidate:
        """Design ``law`` with the settings in ``values``; ControllerRejected says why not."""
        if law in self._unavailable:
            raise ControllerRejected(self._unavailable[law])
        try:
            plant = self._linear(float(setpoint_gap_m))
            settings = {s: values[f"{law}.{s}"] for s in self._settings_of.get(law, ())}  # unknown law: said below
            controller, _ = design_controller(plant, law, self.dt_s, settings, reject=False)
            if not self.clip_command:
                controller = unclipped(controller)
        except ControllerRejected:
            raise
        except (MaglevControlError, MaglevPlantError, KeyError, ValueError) as exc:
            raise ControllerRejected(str(exc)) from None
        return _Candidate(law, float(setpoint_gap_m), controller)

    # -- parameter callbacks: validate on-set, apply post-set ---------------------------------
    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        values = self._values_now()
        changed = {p.name for p in params}
        for p in params:
            if p.name in STRUCTURAL:
                return SetParametersResult(successful=False, reason=f"{p.name} is fixed at start-up")
            if p.type_ == Parameter.Type.DOUBLE and not np.isfinite(p.value):
                return SetParametersResult(successful=False, reason=f"{p.name} must be finite, got {p.value}")
            values[p.name] = p.value
        law = values["controller"]
        if law not in list_laws():
            return SetParametersResult(
                successful=False, reason=f"unknown controller {law!r}; known: {', '.join(list_laws())}")
        touched = {n.split(".", 1)[0] for n in changed if "." in n}
        try:
            candidate = self._build(law, values, values["setpoint_gap_m"])
            for other in touched - {law}:  # settings of an inactive law must be valid when it is chosen
                self._build(other, values, values["setpoint_gap_m"])
        except ControllerRejected as exc:
            return SetParametersResult(successful=False, reason=exc.reason)
        relevant = {"controller", "setpoint_gap_m"} | {f"{law}.{s}" for s in self._settings_of[law]}
        self._pending = candidate if changed & relevant else None
        return SetParametersResult(successful=True)

    def _post_set(self, params: list[Parameter]) -> None:
        if self._pending is not None:
            # Taken over at the next sample, with that sample's measurement (exactly bumpless); under
            # the sample lock, as a realtime plant of this process computes its samples (and so runs
            # this law) on a thread of its own.
            with self._sample_lock:
                self._switch_at_next_sample, self._pending = self._pending, None
                self.active = self._switch_at_next_sample

    def _switch(self, cand: _Candidate, y: np.ndarray, k: int) -> None:
        if self._last_command is None:  # nothing commanded yet: start the law at rest
            self.runtime = ControllerRuntime(cand.controller)
        else:
            self.runtime.switch_to(cand.controller, y, self._last_command)
        line = f"sample {k}: law {self.runtime_law!r} -> {cand.law!r} at set point {cand.setpoint_gap_m * 1e3:.3f} mm"
        self.runtime_law = cand.law
        self.log_lines.append(line)
        self.get_logger().info(line)

    # -- faults ----------------------------------------------------------------------------
    def _fault(self, text: str) -> None:
        """Log once and publish a status whose error says it (the last sample's header and index)."""
        self.faults.append(text)
        self.get_logger().error(text)
        with self._sample_lock:  # (the status of a sample being computed on a realtime plant's thread)
            self._publish_fault_status(text)

    def _publish_fault_status(self, text: str) -> None:
        if self._gap is not None:
            n = len(self._gap.gap_m)
            command = [] if self._last_command is None else self._last_command.tolist()
            self.unpublished.publish(self.pub_status, CONTROLLER_STATUS.wire.encode_values(
                (self._gap.header, self._gap.sample_index, self.runtime_law, [False] * len(command), command,
                 [0.0] * n, text)))

    def _on_second_plant(self, keeper: Claim, intruder: Claim) -> None:
        self._fault(f"two plants claim this rig: {keeper.describe()} and {intruder.describe()}; samples are "
                    "not answered until one is left")

    def _check_plant_silent(self) -> None:
        if self._last_heard_s is None or self._plant_silent:
            return
        silent_s = time.monotonic() - self._last_heard_s
        if silent_s >= self.peer_timeout_s:
            self._plant_silent = True
            self._fault(f"no gap sample from the plant for {silent_s:.1f} s (peer_timeout_s = "
                        f"{self.peer_timeout_s:g} s) after sample {self._last_index}")

    # -- measurements --------------------------------------------------------------------
    def _on_gap(self, data: bytes) -> None:
        try:
            self._gap = GAP.wire.decode(data)
        except WireFormatError as exc:
            self.get_logger().error(f"undecodable gap message ignored: {exc}")
            return
        self._maybe_step()

    def _on_current(self, data: bytes) -> None:
        try:
            self._current = COIL_CURRENT.wire.decode(data)
        except WireFormatError as exc:
            self.get_logger().error(f"undecodable coil_current message ignored: {exc}")
            return
        self._maybe_step()

    def _maybe_step(self) -> None:
        gap, cur = self._gap, self._current
        if gap is None or cur is None or gap.sample_index != cur.sample_index:
            return
        k = gap.sample_index
        self._last_heard_s = time.monotonic()
        if self._plant_silent:
            self._plant_silent = False
            self.get_logger().info(f"the plant is heard again at sample {k}")
        if k == self._last_index and self._last_out is not None:
            self.unpublished.publish(self.pub_command, self._last_out)  # lock-step re-send: answer again, not step
            self._last_sequence_s = time.monotonic()
            return
        if k < self._last_index:
            # An older index: a second plant (whose samples must not be mixed in: keep following the
            # running sequence, the intruder stops on its own) or a plant that restarted, told apart
            # by the running sequence falling silent (a live lock-step plant re-sends every 0.25 s).
            if time.monotonic() - self._last_sequence_s < RESTART_SILENCE_S or self.claims.conflict:
                return
            self.get_logger().warning(f"sample index went back from {self._last_index} to {k}: a restarted "
                                      "plant; the law starts again at rest")
            self.runtime = ControllerRuntime(self.active.controller)
            self.runtime_law = self.active.law
            self._last_command, self._last_out = None, None
        self._last_sequence_s = time.monotonic()
        measured = gap.gap_m + cur.current_a
        if not all_finite(measured):
            self.get_logger().error(f"sample {k}: non-finite measurement ignored")
            return
        y = np.array(measured)
        if self._switch_at_next_sample is not None:
            cand, self._switch_at_next_sample = self._switch_at_next_sample, None
            self._switch(cand, y, k)
        command, saturated = self.runtime.step(y)
        self._last_command = command
        command_list = command.tolist()
        out = COIL_COMMAND.wire.encode_values((gap.header, k, self.command_mode, command_list))
        error = "" if all(gap.in_range) else "gap outside the sensor range"
        gap_error = [ref - v for ref, v in zip(self.active.y_ref, gap.gap_m, strict=False)]  # (stops at the gaps)
        status = CONTROLLER_STATUS.wire.encode_values(
            (gap.header, k, self.runtime_law, saturated.tolist(), command_list, gap_error, error))
        self._last_index, self._last_out = k, out
        self.unpublished.publish(self.pub_command, out)
        self.unpublished.publish(self.pub_status, status)


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run maglev_control controller`` (exit 0 on SIGINT / SIGTERM, 2 on bad input)."""
    run_node_process("maglev_controller", lambda: [ControllerNode()], args=args,
                     bad_input=(MaglevControlError, ControllerRejected))


if __name__ == "__main__":
    main()
