"""The plant node: a thin ROS 2 adapter over :class:`~maglev_plant.simulator.PlantSimulator`.

Topics (:mod:`maglev_plant.graph_contract` gives names, types and QoS):
  publishes ``gap``, ``coil_current``, ``plant_state``, ``plant_events``, ``rig_claim``, ``/clock``
  and ``/diagnostics``; subscribes ``coil_command`` and ``force``.

The hot topics travel as pre-serialized CDR (``maglev_plant.wire``: raw subscriptions,
``publish(bytes)``): the same messages on the same DDS topics for every other subscriber,
without building rosidl Python objects each sample, which would cost more than the
simulation itself.

Modes: ``lockstep`` advances one sample when the command for the last published
sample has arrived (and, with ``wait_for_force``, the force for it): deterministic and
as fast as the graph allows; a peer silent for ``peer_timeout_s`` is a PEER_TIMEOUT event (and
the end of a run with a ``duration_s``). ``realtime`` computes every sample when it is due on the
monotonic clock with the latest command held, on a thread of its own (:mod:`maglev_plant.metronome`),
and counts the samples it computed late (:mod:`maglev_plant.realtime`, published on ``/diagnostics``).

The plant holds the rig's claim (:mod:`maglev_plant.rig_claim_ros`): a second plant on the same
domain and namespace is a SECOND_PLANT event in both, and the one that started later stops.

Its parameters are declared from one table (:mod:`maglev_plant.plant_parameters`); the fixture,
series resistor and sensor noise of an identification (Hata 1998 ch. 5) are validated and applied
between two samples (:mod:`maglev_plant.rig_options`): before the next advance in lock-step (the
executor runs one callback at a time), under the sample lock in realtime. While a fixture is
engaged the body's stop events are FIXTURE_HELD and FIXTURE_RELEASED, neither a fault.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from maglev_interfaces.msg import CoilCommand, PlantEvent
from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future

from maglev_plant import process
from maglev_plant.errors import MaglevPlantError, ParameterError
from maglev_plant.finite import all_finite
from maglev_plant.graph_contract import (
    CLOCK,
    COIL_COMMAND,
    COIL_CURRENT,
    DIAGNOSTICS,
    FORCE,
    GAP,
    PLANT_EVENTS,
    PLANT_STATE,
    Unpublished,
    matching,
    publisher,
    subscription,
)
from maglev_plant.local_delivery import local_delivery
from maglev_plant.metronome import Metronome, RealtimePacer
from maglev_plant.models import load_model
from maglev_plant.models.base import PlantEvent as PlantEventKind
from maglev_plant.plant_diagnostics import PlantHealth, diagnostic_array
from maglev_plant.plant_parameters import declare_plant_parameters
from maglev_plant.process import EXIT_FAULT
from maglev_plant.realtime import RealtimeSchedule
from maglev_plant.rig_claim import Claim
from maglev_plant.rig_claim_ros import ClaimWatcher
from maglev_plant.rig_options import RIG_PARAMETERS, apply_rig_options, noise_of
from maglev_plant.simulator import PlantSimulator, Sample
from maglev_plant.stamps import sample_stamp_ns, time_of_ns
from maglev_plant.steady_timer import steady_timer
from maglev_plant.wire import WireFormatError

MODE_OF = {"current": CoilCommand.MODE_CURRENT, "voltage": CoilCommand.MODE_VOLTAGE}
EVENT_MSG_KIND = {
    PlantEventKind.CONTACT: PlantEvent.CONTACT,
    PlantEventKind.DROP: PlantEvent.DROP,
    PlantEventKind.RECOVERED: PlantEvent.RECOVERED,
    PlantEventKind.FIXTURE_HELD: PlantEvent.FIXTURE_HELD,
    PlantEventKind.FIXTURE_RELEASED: PlantEvent.FIXTURE_RELEASED,
}
#: Events of a fixture: what an identification test is made of, logged as information, not warnings.
FIXTURE_KINDS = (PlantEvent.FIXTURE_HELD, PlantEvent.FIXTURE_RELEASED)
# Lock-step re-sends the pending sample when no command came for this long (a first
# message can be lost while discovery completes on one side only).
RESEND_PERIOD_S = 0.25
#: At teardown, wait at most this long for subscribers to acknowledge the last events and samples, s.
FLUSH_ON_EXIT_S = 0.3
#: What a stop does after the exit flush, before the watchdog is disarmed (the report), s.
EXIT_AFTER_FLUSH_S = 0.15
#: /diagnostics is published this often, s (the ROS convention is about 1 Hz).
DIAGNOSTICS_PERIOD_S = 1.0
_NO_EVENT = PlantEventKind.NONE  # (an enum member looked up on its class costs a Python call)

#: A realtime plant's metronome starts on the first call of a timer this long after the node is
#: made, i.e. once it spins (the schedule's sample 1 is due one period after that call), s.
REALTIME_START_POLL_S = 1e-3


@dataclass
class _HeldForce:
    sample_index: int = -1
    force_n: float = 0.0
    actuator_offset: tuple[float, ...] = ()


class PlantNode(Node):
    """ROS adapter: translates topics and parameters to ``PlantSimulator`` calls."""

    def __init__(self, *, node_name: str = "maglev_plant", **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        v = declare_plant_parameters(self)
        self.mode = v["mode"]
        self.wait_for_force = v["wait_for_force"]
        self.duration_s = v["duration_s"]
        self.publish_state = v["publish_state"]
        self.publish_clock = v["publish_clock"]
        self.state_decimation = v["state_decimation"]
        self.peer_timeout_s = v["peer_timeout_s"]
        model_name, rate_hz = v["model"], v["rate_hz"]
        self.add_on_set_parameters_callback(self._validate_parameters)

        model = load_model(model_name, v["params"] or None)
        self.sim = PlantSimulator(model, rate_hz, v["initial_gap_offset_m"], noise=noise_of(v))
        self._apply_rig({k: v[k] for k in RIG_PARAMETERS}, {"fixture_gap_m"} if v["fixture_gap_m"] else set())
        self.command_mode = MODE_OF[model.command_mode]
        self._state_names = list(model.state_names)
        self._held_command = self.sim.command_eq.copy()
        self._force = _HeldForce()
        # Channels whose last command was clipped: SATURATION is an event when a channel *begins* to
        # clip, not on every clipped sample (a ball held at the magnet clips every sample, and an event
        # a sample flooded plant_events and made a realtime plant late); controller_status carries
        # every sample's saturation.
        self._saturated: list[bool] = [False] * self.sim.n_commands
        self._pending_command: tuple[float, ...] | None = None
        #: Done once the plant stopped advancing (duration reached, a fault): what a spin loop waits on
        #: (``ros_spin.spin_until(wake=...)``) to stay in C++ while the run lasts.
        self.finished_future: Future[bool] = Future()
        #: Called with the sample index after each sample went out (the in-process graph applies its
        #: scheduled law switches and reports progress there); None: nothing.
        self.on_sample: Callable[[int], None] | None = None
        self.faulted = False
        self.exit_status = 0  # EXIT_FAULT once the plant stopped because of a fault
        self.fault_detail = ""  # why, then
        self.events_published = 0
        self.samples_published = 0
        self.unpublished = Unpublished(self)
        # Lock-step: when the pending sample went out; None until a peer first answered (a controller
        # that is still starting is not a silent peer).
        self._waiting_since_s: float | None = None
        self._peer_silent = False
        # The forcing peer likewise, counted from its first force since wait_for_force was set: the
        # experiment node arms once that parameter call has answered, over 3 s later on a loaded machine.
        self._force_heard = False
        self.pacer: RealtimePacer | None = None
        if self.mode == "realtime":
            self.pacer = RealtimePacer(rate_hz, advance=self._advance, finished=lambda: self.finished,
                                       behind=lambda why: self._event(PlantEvent.BEHIND_SCHEDULE, -1, why),
                                       failed=self._realtime_failed)

        self.pub_gap = publisher(self, GAP)
        self.pub_current = publisher(self, COIL_CURRENT)
        self.pub_state = publisher(self, PLANT_STATE)
        self.pub_event = publisher(self, PLANT_EVENTS)
        self.pub_clock = publisher(self, CLOCK)
        self.pub_diagnostics = publisher(self, DIAGNOSTICS)
        self._command_input = subscription(self, COIL_COMMAND, self._on_command, raw=True)
        subscription(self, FORCE, self._on_force, raw=True)
        self.claim = Claim.new(self.get_fully_qualified_name(), model_name, self.mode, rate_hz)
        self.claims = ClaimWatcher(self, self._on_second_plant, own=self.claim)
        # (steady timers: with use_sim_time a timer on /clock would stop with the samples it watches)
        steady_timer(self, DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)
        if self.mode == "realtime":
            # The samples are computed on a thread of their own when due (maglev_plant.metronome:
            # handing each to the executor cost more than the sample); this timer only starts it
            # once the node spins.
            self._start_timer = steady_timer(self, REALTIME_START_POLL_S, self._start_realtime)
            self._publish(self.sim.sample())
        else:
            self._last_progress_index = -1
            self._started_s = time.monotonic()
            self._note_unanswered_after_s = self.peer_timeout_s  # (and 4 times later each time)
            steady_timer(self, RESEND_PERIOD_S, self._resend_if_stalled)
            self._publish(self.sim.sample())
        self.get_logger().info(
            f"{model_name} ({model.source}) at {rate_hz:g} Hz, {self.mode}; gap setpoint "
            f"{model.gaps_m(model.equilibrium()[0])[0] * 1e3:.3f} mm"
        )

    def take_commands_in_process(self) -> None:
        """Realtime: take ``coil_command`` from the controller's publisher in this process
        (:mod:`maglev_plant.local_delivery`), no longer through DDS, as the controller takes its inputs
        (``ControllerNode.take_inputs_in_process``): the command is then held inside the controller's
        publishing call, itself inside this plant's, and the DDS delivery a sample (an executor
        callback on the realtime loop's thread) is gone. Commands of a controller in another process no
        longer reach this plant. Lock-step cannot: its next sample would nest in the controller's call."""
        if self.mode != "realtime":
            raise MaglevPlantError("take_commands_in_process: a lock-step plant advances on the command, and "
                                   "its next sample would run inside the controller's publishing call")
        if self._command_input is not None:
            self.destroy_subscription(self._command_input)
            self._command_input = None
            local_delivery(self.context).listen(self.resolve_topic_name(COIL_COMMAND.name), self._on_command)

    @property
    def finished(self) -> bool:
        """The plant has stopped advancing (its duration is reached, or a fault ended the run)."""
        return self.finished_future.done()

    @finished.setter
    def finished(self, value: bool) -> None:
        if not value:
            raise ValueError("a finished plant does not start again")
        if not self.finished_future.done():
            self.finished_future.set_result(True)

    # -- parameters ----------------------------------------------------------------
    def _rig_values(self) -> dict[str, float]:
        return {name: self.get_parameter(name).value for name in RIG_PARAMETERS}

    def _apply_rig(self, values: dict[str, float], changed: set[str]) -> None:
        """:func:`~maglev_plant.rig_options.apply_rig_options` on this plant's simulator, logged."""
        said = apply_rig_options(self.sim, values, changed)
        if said is not None:
            self.get_logger().info(said)

    def _validate_parameters(self, params: list) -> SetParametersResult:
        for p in params:
            if p.name == "duration_s" and not (math.isfinite(p.value) and p.value >= 0.0):
                return SetParametersResult(successful=False, reason="duration_s must be finite and >= 0")
            if p.name == "peer_timeout_s" and not (math.isfinite(p.value) and p.value > 0.0):
                return SetParametersResult(successful=False, reason="peer_timeout_s must be finite and > 0")
        rig = {p.name: p.value for p in params if p.name in RIG_PARAMETERS}
        if rig:
            try:
                # Between two samples: lock-step samples run in executor callbacks, one at a time; a
                # realtime plant's run on the metronome's thread under this lock.
                with local_delivery(self.context).sample_lock:
                    self._apply_rig({**self._rig_values(), **rig}, set(rig))
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        for p in params:  # all valid: apply
            if p.name == "wait_for_force" and p.value and not self.wait_for_force:
                self._force_heard = False  # a forcing peer that starts now is not yet a silent one
            if p.name in ("wait_for_force", "duration_s", "publish_state", "publish_clock", "peer_timeout_s"):
                setattr(self, p.name, p.value)
        return SetParametersResult(successful=True)

    # -- inputs --------------------------------------------------------------------
    def _on_command(self, data: bytes) -> None:
        try:
            msg = COIL_COMMAND.wire.decode(data)
        except WireFormatError as exc:
            self._event(PlantEvent.REJECTED_INPUT, -1, f"undecodable coil_command: {exc}")
            return
        if msg.mode != self.command_mode or len(msg.value) != self.sim.n_commands:
            self._event(PlantEvent.REJECTED_INPUT, -1, f"coil_command with mode {msg.mode} and {len(msg.value)} "
                        f"values; this plant takes mode {self.command_mode} with {self.sim.n_commands}")
            return
        if not all_finite(msg.value):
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
            msg = FORCE.wire.decode(data)
        except WireFormatError as exc:
            self._event(PlantEvent.REJECTED_INPUT, -1, f"undecodable force: {exc}")
            return
        if not (math.isfinite(msg.force_n) and all_finite(msg.actuator_offset)):
            self._event(PlantEvent.REJECTED_INPUT, -1, "force message with a non-finite value ignored")
            return
        self._force = _HeldForce(msg.sample_index, msg.force_n, msg.actuator_offset)
        self._force_heard = True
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
        if self._peer_silent:
            self._peer_silent = False
            self._event(PlantEvent.PEER_RETURNED, -1, f"lock-step: sample {self.sim.index} answered again")
        self._advance()
        self._waiting_since_s = time.monotonic()

    def _start_realtime(self) -> None:
        self.destroy_timer(self._start_timer)  # (its first call: the node spins)
        if self.pacer is None or self.pacer.metronome is not None or self.finished:
            return
        self.pacer.start(local_delivery(self.context).sample_lock, name=f"metronome {self.get_fully_qualified_name()}")

    def _realtime_failed(self, exc: BaseException) -> None:
        """A sample raised on the metronome's thread: the run ends as a fault (it would otherwise stop
        advancing unseen, and whoever waits for the plant to finish would wait for ever)."""
        self.fault_detail = (f"realtime: a sample failed at sample {self.sim.index}: {type(exc).__name__}: {exc}; "
                             "the run stops")
        self.faulted = True
        self.exit_status = EXIT_FAULT
        self.get_logger().error(self.fault_detail)
        self.finished = True

    @property
    def schedule(self) -> RealtimeSchedule | None:
        """A realtime plant's schedule once it spins (None before, and in lock-step)."""
        return None if self.pacer is None else self.pacer.schedule

    @property
    def metronome(self) -> Metronome | None:
        return None if self.pacer is None else self.pacer.metronome

    def _resend_if_stalled(self) -> None:
        if self.finished:
            return
        if self._last_progress_index == self.sim.index:
            self._publish(self.sim.sample(), resend=True)
            silent_s = 0.0 if self._waiting_since_s is None else time.monotonic() - self._waiting_since_s
            peer_starting = self._pending_command is not None and not self._force_heard
            if (not self._peer_silent and not peer_starting and self._waiting_since_s is not None
                    and silent_s >= self.peer_timeout_s):
                self._peer_silent = True
                self._peer_timeout(silent_s)
            elif self._waiting_since_s is None and self._pending_command is None:
                self._note_no_controller()
        self._last_progress_index = self.sim.index

    def _note_no_controller(self) -> None:
        """A lock-step plant no controller has answered yet says so, with what DDS matched: a plant
        started alone (or on another domain) waits for ever, quietly until now."""
        waited_s = time.monotonic() - self._started_s
        if waited_s >= self._note_unanswered_after_s:
            self._note_unanswered_after_s *= 4.0
            self.get_logger().warning(f"lock-step: no controller has answered sample {self.sim.index} in "
                                      f"{waited_s:.1f} s; {matching(self, self._command_input, self.pub_gap)}")

    def _peer_timeout(self, silent_s: float) -> None:
        waiting_for = ("the force (experiment node)" if self._pending_command is not None
                       else "the coil_command (controller)")
        detail = (f"lock-step: no answer for sample {self.sim.index} for {silent_s:.1f} s (peer_timeout_s = "
                  f"{self.peer_timeout_s:g} s): waiting for {waiting_for}")
        if self.duration_s > 0.0:
            detail += "; stopping the run"
            self.fault_detail = detail
            self.finished = True
            self.faulted = True
            self.exit_status = EXIT_FAULT
        self._event(PlantEvent.PEER_TIMEOUT, -1, detail)

    def _on_second_plant(self, keeper: Claim, intruder: Claim) -> None:
        if intruder.rig_id == self.claim.rig_id:
            self.fault_detail = (f"another plant already holds this rig: {keeper.describe()}; this plant stops "
                                 "(one rig per domain and namespace)")
            self._event(PlantEvent.SECOND_PLANT, -1, self.fault_detail)
            self.finished = True
            self.faulted = True
            self.exit_status = EXIT_FAULT
        else:
            self._event(PlantEvent.SECOND_PLANT, -1, f"a second plant started on this rig: {intruder.describe()}; "
                        "it must stop (the earlier plant keeps the rig)")

    def _advance(self) -> None:
        force = self._force  # (once: an executor callback may replace it meanwhile, never change it)
        result = self.sim.advance(self._held_command, force.force_n, force.actuator_offset or None)
        if result.event is not _NO_EVENT:
            kind = EVENT_MSG_KIND[result.event]
            self.faulted = self.faulted or kind in (PlantEvent.CONTACT, PlantEvent.DROP)
            self._event(kind, -1, result.detail)
        saturated = result.saturated.tolist()  # (comparing short lists beats numpy on a few entries)
        if saturated != self._saturated:
            pairs = enumerate(zip(saturated, self._saturated, strict=True))
            began = [c for c, (now, before) in pairs if now and not before]
            self._saturated = saturated
            for channel in began:
                self._event(PlantEvent.SATURATION, channel,
                            "command clipped to the actuator limits (until it is not; controller_status has "
                            "every sample's saturation)")
        if self.duration_s > 0.0 and self.sim.index * self.sim.dt_s >= self.duration_s - 0.5 * self.sim.dt_s:
            self.finished = True
        self._publish(self.sim.sample())
        if self.on_sample is not None:
            self.on_sample(self.sim.index)

    # -- outputs -------------------------------------------------------------------
    def _publish(self, s: Sample, *, resend: bool = False) -> None:
        """The sample's topics; a ``resend`` (lock-step, stalled) repeats only the controller's inputs:
        plant_state and /clock went out with the sample, and a repeat would reach a recorder twice."""
        header = (sample_stamp_ns(s.index, self.sim.rate_hz), "")
        send = self.unpublished.publish
        truth_due = not resend and (self.state_decimation == 1 or s.index % self.state_decimation == 0)
        if self.publish_clock and truth_due:
            send(self.pub_clock, CLOCK.wire.encode_values((header[0],)))
        if self.publish_state and truth_due:
            send(self.pub_state, PLANT_STATE.wire.encode_values(
                (header, s.index, self.sim.model.name, self._state_names, s.state.tolist())))
        # (.tolist(): packing Python floats is twice as fast as packing numpy scalars)
        send(self.pub_current, COIL_CURRENT.wire.encode_values((header, s.index, s.current_a.tolist())))
        # Last: a lock-step controller answers on the gap.
        send(self.pub_gap, GAP.wire.encode_values((header, s.index, s.gap_measured_m.tolist(), s.in_range.tolist())))
        self.samples_published += 1

    def _event(self, kind: int, channel: int, detail: str) -> None:
        ev = PlantEvent()
        ev.header.stamp = time_of_ns(sample_stamp_ns(self.sim.index, self.sim.rate_hz))
        ev.sample_index = self.sim.index
        ev.kind = kind
        ev.channel = channel
        ev.detail = detail
        self.pub_event.publish(ev)
        self.events_published += 1
        if kind in (PlantEvent.SECOND_PLANT, PlantEvent.PEER_TIMEOUT) and self.finished:
            self.get_logger().error(f"sample {self.sim.index}: {detail}")
        elif kind in FIXTURE_KINDS:
            self.get_logger().info(f"sample {self.sim.index}: {detail}")
        elif kind != PlantEvent.SATURATION:
            self.get_logger().warning(f"sample {self.sim.index}: {detail}")

    def destroy_node(self) -> None:
        self.on_exit()
        super().destroy_node()

    def stop_sampling(self) -> None:
        """Realtime: end the metronome's thread, after the sample it may be computing (what
        :func:`~maglev_plant.ros_spin.close_graph` does first: that thread publishes through the
        other nodes of the process). Lock-step: nothing."""
        pacer = getattr(self, "pacer", None)  # (a failed __init__)
        if pacer is not None:
            pacer.stop()

    def on_exit(self) -> None:
        """Let subscribers take what was just published (the event of a fault that ends the run,
        the last samples) before the writers go: bounded, a dead reader never acknowledges."""
        self.stop_sampling()
        # Within the stop's grace, with room for the rest of it: on a starved machine the stop had
        # spent 0.9 s before this flush, which then overran the watchdog (exit status 1).
        stop = process.current()
        grace_s = math.inf if stop is None else stop.grace_left_s() - EXIT_AFTER_FLUSH_S
        deadline = time.monotonic() + min(FLUSH_ON_EXIT_S, grace_s)
        for pub in (getattr(self, "pub_event", None), getattr(self, "pub_gap", None)):  # (a failed __init__)
            left = deadline - time.monotonic()
            if pub is not None and left > 0:
                pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))

    # -- diagnostics ---------------------------------------------------------------------------
    def realtime_report(self) -> dict[str, float | int | bool] | None:
        """The realtime accounting so far (None in lock-step)."""
        return None if self.pacer is None else self.pacer.report().to_dict()

    def _publish_diagnostics(self) -> None:
        pacer, schedule = self.pacer, self.schedule
        health = PlantHealth(
            name=f"{self.get_fully_qualified_name()}: {self.mode}", rig_id=self.claim.rig_id,
            sample_index=self.sim.index, rate_hz=self.sim.rate_hz, model=self.sim.model.name,
            unpublished_messages=self.unpublished.count,
            # (the pacer's report holds the sample lock: the metronome's thread updates the schedule)
            realtime=None if pacer is None or schedule is None else pacer.report(),
            behind=schedule is not None and schedule.behind,
            peer_silent=self._peer_silent, second_plant=self.claims.conflict, faulted=self.faulted)
        self.pub_diagnostics.publish(diagnostic_array(health, self.get_clock().now().to_msg()))
