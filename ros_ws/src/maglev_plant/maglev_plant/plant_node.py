"""The plant node: a thin ROS 2 adapter over :class:`~maglev_plant.simulator.PlantSimulator`.

Topics (relative names, so a namespace or a remap places them):
  publishes ``gap`` (GapMeasurement), ``coil_current`` (CoilCurrent), ``plant_state``
  (PlantState), ``plant_events`` (PlantEvent) and ``/clock``;
  subscribes ``coil_command`` (CoilCommand) and ``force`` (ExternalForce).

The hot topics travel as pre-serialized CDR (``maglev_plant.wire``: raw subscriptions,
``publish(bytes)``): the same messages on the same DDS topics for every other subscriber,
without building rosidl Python objects each sample, which would cost more than the
simulation itself.

Modes: ``lockstep`` advances one sample when the command for the last published
sample has arrived (and, with ``wait_for_force``, the force for it): deterministic and
as fast as the graph allows. ``realtime`` advances on a wall-clock timer with the
latest command held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from maglev_interfaces.msg import CoilCommand, CoilCurrent, ExternalForce, GapMeasurement, PlantEvent, PlantState
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from maglev_plant.errors import MaglevPlantError
from maglev_plant.models import load_model
from maglev_plant.models.base import PlantEvent as PlantEventKind
from maglev_plant.ros_spin import run_nodes
from maglev_plant.simulator import PlantSimulator, Sample
from maglev_plant.wire import WireCodec, WireFormatError

# Reliable with a deep history: a subscriber that stalls (a recorder process starting cold) gets
# every sample re-sent as long as it is less than 1000 samples behind.
DATA_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
MODE_OF = {"current": CoilCommand.MODE_CURRENT, "voltage": CoilCommand.MODE_VOLTAGE}
EVENT_MSG_KIND = {
    PlantEventKind.CONTACT: PlantEvent.CONTACT,
    PlantEventKind.DROP: PlantEvent.DROP,
    PlantEventKind.RECOVERED: PlantEvent.RECOVERED,
}
# Lock-step re-sends the pending sample when no command came for this long (a first
# message can be lost while discovery completes on one side only).
RESEND_PERIOD_S = 0.25


def time_of_ns(stamp_ns: int) -> Time:
    """builtin_interfaces/Time of an integer time in ns."""
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


GAP_WIRE = WireCodec(GapMeasurement)
CURRENT_WIRE = WireCodec(CoilCurrent)
COMMAND_WIRE = WireCodec(CoilCommand)
FORCE_WIRE = WireCodec(ExternalForce)
STATE_WIRE = WireCodec(PlantState)
CLOCK_WIRE = WireCodec(Clock)


def stamp_ns_of(index: int, rate_hz: float) -> int:
    """Simulation time of sample ``index`` in integer ns (exact for rates dividing 1e9)."""
    return round(index * 1e9 / rate_hz)


@dataclass
class _HeldForce:
    sample_index: int = -1
    force_n: float = 0.0
    actuator_offset: tuple[float, ...] = ()


class PlantNode(Node):
    """ROS adapter: translates topics and parameters to ``PlantSimulator`` calls."""

    def __init__(self, *, node_name: str = "maglev_plant", **kwargs: object) -> None:
        super().__init__(node_name, **kwargs)
        d = self._declare
        model_name = d("model", "ball_inoue", "Plant model: ball_inoue | ball_hata", read_only=True)
        params = d("params", "", "Parameter set name or YAML path ('' = the model's default set)", read_only=True)
        rate_hz = d("rate_hz", 1000.0, "Sample rate in Hz (held-input period 1/rate_hz)", read_only=True)
        self.mode = d("mode", "lockstep", "lockstep | realtime", read_only=True)
        offset_m = d("initial_gap_offset_m", 0.0, "Initial gap minus the equilibrium gap, m", read_only=True)
        self.wait_for_force = d("wait_for_force", False, "Lock-step also waits for the force of each sample")
        self.duration_s = d("duration_s", 0.0, "Stop advancing after this simulated time, s (0 = never)")
        self.publish_state = d("publish_state", True, "Publish the truth state on plant_state every sample")
        self.publish_clock = d("publish_clock", True, "Publish /clock every sample")
        if self.mode not in ("lockstep", "realtime"):
            raise MaglevPlantError(f"mode must be 'lockstep' or 'realtime', not {self.mode!r}")
        self.add_on_set_parameters_callback(self._validate_parameters)

        model = load_model(model_name, params or None)
        self.sim = PlantSimulator(model, rate_hz, offset_m)
        self.command_mode = MODE_OF[model.command_mode]
        self._state_names = list(model.state_names)
        self._held_command = self.sim.command_eq.copy()
        self._force = _HeldForce()
        self._pending_command: tuple[float, ...] | None = None
        self.finished = False
        self.faulted = False
        self.events_published = 0
        self.samples_published = 0

        self.pub_gap = self.create_publisher(GapMeasurement, "gap", DATA_QOS)
        self.pub_current = self.create_publisher(CoilCurrent, "coil_current", DATA_QOS)
        self.pub_state = self.create_publisher(PlantState, "plant_state", DATA_QOS)
        self.pub_event = self.create_publisher(PlantEvent, "plant_events", QoSProfile(depth=1000))
        self.pub_clock = self.create_publisher(Clock, "/clock", 10)
        self.create_subscription(CoilCommand, "coil_command", self._on_command, DATA_QOS, raw=True)
        self.create_subscription(ExternalForce, "force", self._on_force, DATA_QOS, raw=True)
        if self.mode == "realtime":
            self.create_timer(self.sim.dt_s, self._on_timer)
            self._publish(self.sim.sample())
        else:
            self._last_progress_index = -1
            self.create_timer(RESEND_PERIOD_S, self._resend_if_stalled)
            self._publish(self.sim.sample())
        self.get_logger().info(
            f"{model_name} ({model.source}) at {rate_hz:g} Hz, {self.mode}; gap setpoint "
            f"{model.gaps_m(model.equilibrium()[0])[0] * 1e3:.3f} mm"
        )

    # -- parameters ----------------------------------------------------------------
    def _declare(self, name: str, default: object, description: str, read_only: bool = False) -> object:
        descriptor = ParameterDescriptor(description=description, read_only=read_only)
        return self.declare_parameter(name, default, descriptor).value

    def _validate_parameters(self, params: list) -> SetParametersResult:
        for p in params:
            if p.name == "duration_s" and not (math.isfinite(p.value) and p.value >= 0.0):
                return SetParametersResult(successful=False, reason="duration_s must be finite and >= 0")
        for p in params:  # all valid: apply
            if p.name in ("wait_for_force", "duration_s", "publish_state", "publish_clock"):
                setattr(self, p.name, p.value)
        return SetParametersResult(successful=True)

    # -- inputs --------------------------------------------------------------------
    def _on_command(self, data: bytes) -> None:
        try:
            msg = COMMAND_WIRE.decode(data)
        except WireFormatError as exc:
            self._event(PlantEvent.REJECTED_INPUT, -1, f"undecodable coil_command: {exc}")
            return
        if msg.mode != self.command_mode or len(msg.value) != self.sim.n_commands:
            self._event(PlantEvent.REJECTED_INPUT, -1, f"coil_command with mode {msg.mode} and {len(msg.value)} "
                        f"values; this plant takes mode {self.command_mode} with {self.sim.n_commands}")
            return
        if not all(math.isfinite(v) for v in msg.value):
            self._event(PlantEvent.REJECTED_INPUT, -1, "coil_command with a non-finite value ignored")
            return
        if self.mode == "realtime":
            self._held_command = np.asarray(msg.value, dtype=float)
            return
        if msg.sample_index == self.sim.index:
            self._pending_command = msg.value
            self._try_advance()

    def _on_force(self, data: bytes) -> None:
        try:
            msg = FORCE_WIRE.decode(data)
        except WireFormatError as exc:
            self._event(PlantEvent.REJECTED_INPUT, -1, f"undecodable force: {exc}")
            return
        if not (math.isfinite(msg.force_n) and all(math.isfinite(v) for v in msg.actuator_offset)):
            self._event(PlantEvent.REJECTED_INPUT, -1, "force message with a non-finite value ignored")
            return
        self._force = _HeldForce(msg.sample_index, msg.force_n, msg.actuator_offset)
        if self.mode == "lockstep":
            self._try_advance()

    # -- stepping ------------------------------------------------------------------
    def _try_advance(self) -> None:
        cmd = self._pending_command
        if cmd is None or self.finished:
            return
        if self.wait_for_force and self._force.sample_index < self.sim.index:
            return
        self._pending_command = None
        self._held_command = np.asarray(cmd, dtype=float)
        self._advance()

    def _on_timer(self) -> None:
        if not self.finished:
            self._advance()

    def _resend_if_stalled(self) -> None:
        if self.finished:
            return
        if self._last_progress_index == self.sim.index:
            self._publish(self.sim.sample())
        self._last_progress_index = self.sim.index

    def _advance(self) -> None:
        offset = self._force.actuator_offset or None
        result = self.sim.advance(self._held_command, self._force.force_n, offset)
        if result.event != PlantEventKind.NONE:
            kind = EVENT_MSG_KIND[result.event]
            self.faulted = self.faulted or kind in (PlantEvent.CONTACT, PlantEvent.DROP)
            self._event(kind, -1, result.detail)
        if result.saturated.any():
            channel = int(np.argmax(result.saturated))
            self._event(PlantEvent.SATURATION, channel, "command clipped to the actuator limits")
        if self.duration_s > 0.0 and self.sim.index * self.sim.dt_s >= self.duration_s - 0.5 * self.sim.dt_s:
            self.finished = True
        self._publish(self.sim.sample())

    # -- outputs -------------------------------------------------------------------
    def _publish(self, s: Sample) -> None:
        header = (stamp_ns_of(s.index, self.sim.rate_hz), "")
        if self.publish_clock:
            self.pub_clock.publish(CLOCK_WIRE.encode_values((header[0],)))
        if self.publish_state:
            self.pub_state.publish(STATE_WIRE.encode_values(
                (header, s.index, self.sim.model.name, self._state_names, s.state.tolist())))
        # (.tolist(): packing Python floats is twice as fast as packing numpy scalars)
        self.pub_current.publish(CURRENT_WIRE.encode_values((header, s.index, s.current_a.tolist())))
        # Last: a lock-step controller answers on the gap.
        self.pub_gap.publish(GAP_WIRE.encode_values(
            (header, s.index, s.gap_measured_m.tolist(), s.in_range.tolist())))
        self.samples_published += 1

    def _event(self, kind: int, channel: int, detail: str) -> None:
        ev = PlantEvent()
        ev.header.stamp = time_of_ns(stamp_ns_of(self.sim.index, self.sim.rate_hz))
        ev.sample_index = self.sim.index
        ev.kind = kind
        ev.channel = channel
        ev.detail = detail
        self.pub_event.publish(ev)
        self.events_published += 1
        if kind != PlantEvent.SATURATION:
            self.get_logger().warning(f"sample {self.sim.index}: {detail}")


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run maglev_plant plant``."""
    rclpy.init(args=args)
    try:
        node = PlantNode()
    except (MaglevPlantError, ValueError) as exc:
        rclpy.try_shutdown()
        raise SystemExit(f"maglev_plant: {exc}") from None
    # A run with duration_s > 0 ends the process once the last sample is out.
    run_nodes([node], done=lambda: node.finished and node.duration_s > 0.0)


if __name__ == "__main__":
    main()
