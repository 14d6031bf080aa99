"""The plant node's edges: bad parameter files, non-finite commands, lock-step pairing."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from maglev_interfaces.msg import CoilCommand, GapMeasurement, PlantEvent
from rclpy.parameter import Parameter

from maglev_experiments.nodes.forcing import ForcingNode
from maglev_experiments.protocols import ImpulseProtocol
from maglev_experiments.rig.graph import GraphOptions, run_graph
from maglev_plant.errors import MaglevPlantError, ParameterError
from maglev_plant.graph_contract import CLOCK, DATA_QOS, PLANT_EVENTS, PLANT_STATE, subscription
from maglev_plant.plant_node import PlantNode
from maglev_plant.ros_spin import make_executor, spin_until

PARAMS_DIR = Path(__file__).resolve().parents[2] / "ros_ws/src/maglev_plant/maglev_plant/params"


def _bad_params(tmp_path: Path) -> Path:
    data = yaml.safe_load((PARAMS_DIR / "inoue2004_theory.yaml").read_text())
    data["parameters"]["mass_kg"] = -0.615
    path = tmp_path / "negative_mass.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_negative_mass_file_refused_naming_the_field(ros_context, tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="mass_kg"):
        PlantNode(context=ros_context, parameter_overrides=[Parameter("params", value=str(_bad_params(tmp_path)))])


def test_cli_reports_the_bad_field(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "maglev_experiments.cli.main", "linearize", "ball_inoue",
                           "--params", str(_bad_params(tmp_path))], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "mass_kg" in proc.stderr and "Traceback" not in proc.stderr


def test_nan_command_is_ignored_and_reported(ros_context) -> None:
    plant = PlantNode(context=ros_context)
    probe = rclpy.create_node("probe", context=ros_context)
    gaps: list[GapMeasurement] = []
    events: list[PlantEvent] = []
    probe.create_subscription(GapMeasurement, "gap", gaps.append, DATA_QOS)
    probe.create_subscription(PlantEvent, "plant_events", events.append, DATA_QOS)
    pub = probe.create_publisher(CoilCommand, "coil_command", DATA_QOS)
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(probe)
    assert spin_until(ex, lambda: pub.get_subscription_count() > 0, timeout_s=5)
    pub.publish(CoilCommand(sample_index=0, mode=CoilCommand.MODE_CURRENT, value=[math.nan]))
    assert spin_until(ex, lambda: bool(events), timeout_s=5)
    assert events[0].kind == PlantEvent.REJECTED_INPUT and "non-finite" in events[0].detail
    assert plant.sim.index == 0  # nothing advanced
    # A valid command for the pending sample advances exactly one sample; a stale one is ignored.
    i0 = plant.sim.command_eq[0]
    pub.publish(CoilCommand(sample_index=0, mode=CoilCommand.MODE_CURRENT, value=[i0]))
    assert spin_until(ex, lambda: plant.sim.index == 1, timeout_s=5)
    pub.publish(CoilCommand(sample_index=0, mode=CoilCommand.MODE_CURRENT, value=[i0]))
    spin_until(ex, lambda: False, timeout_s=0.3)
    assert plant.sim.index == 1
    assert all(math.isfinite(g.gap_m[0]) for g in gaps)
    ex.shutdown()
    probe.destroy_node()
    plant.destroy_node()


def test_wrong_mode_command_rejected(ros_context) -> None:
    plant = PlantNode(context=ros_context)  # ball_inoue takes currents
    probe = rclpy.create_node("probe", context=ros_context)
    events: list[PlantEvent] = []
    probe.create_subscription(PlantEvent, "plant_events", events.append, DATA_QOS)
    pub = probe.create_publisher(CoilCommand, "coil_command", DATA_QOS)
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(probe)
    assert spin_until(ex, lambda: pub.get_subscription_count() > 0, timeout_s=5)
    pub.publish(CoilCommand(sample_index=0, mode=CoilCommand.MODE_VOLTAGE, value=[10.0]))
    assert spin_until(ex, lambda: bool(events), timeout_s=5)
    assert events[0].kind == PlantEvent.REJECTED_INPUT and "mode" in events[0].detail
    assert plant.sim.index == 0
    ex.shutdown()
    probe.destroy_node()
    plant.destroy_node()


def test_state_decimation_thins_plant_state_and_clock_only(ros_context) -> None:
    """plant_state and /clock on every 10th sample; gap on every one (what a controller needs)."""
    seen: dict[str, list[int]] = {"state": [], "clock_ms": []}

    def nodes(ctx: object) -> list[rclpy.node.Node]:
        # (a forcing node, with no force: with extra nodes the graph's plant waits for a force each sample)
        listener = rclpy.create_node("decimation_probe", context=ctx)
        subscription(listener, PLANT_STATE, lambda m: seen["state"].append(m.sample_index))
        subscription(listener, CLOCK, lambda m: seen["clock_ms"].append(m.clock.sec * 1000 + m.clock.nanosec // 10**6))
        no_force = ImpulseProtocol(impulse=0.0, pulse_s=0.002, at_s=0.1, duration_s=0.2)
        return [ForcingNode(no_force, 1000.0, context=ctx), listener]

    run = run_graph(GraphOptions(duration_s=0.2, state_decimation=10), extra_nodes=nodes,
                    domain_id=ros_context.get_domain_id())
    assert run.samples == 200 and list(run.sample_index) == list(range(201))
    # (a listener may hear the first samples late; from the first it heard, every 10th and no other)
    assert seen["state"] and seen["state"] == list(range(seen["state"][0], 201, 10)) and seen["state"][0] % 10 == 0
    assert seen["clock_ms"] and all(ms % 10 == 0 for ms in seen["clock_ms"]) and seen["clock_ms"][-1] == 200


def test_a_stalled_plant_resends_the_controllers_inputs_only(ros_context) -> None:
    """Alone in lock-step the plant re-sends sample 0 every 0.25 s: gap and coil_current again, but
    plant_state and /clock once (a repeat would reach a recorder twice; the soak caught one)."""
    plant = PlantNode(context=ros_context)
    probe = rclpy.create_node("resend_probe", context=ros_context)
    heard: dict[str, list[int]] = {"gap": [], "state": [], "clock": []}
    probe.create_subscription(GapMeasurement, "gap", lambda m: heard["gap"].append(m.sample_index), DATA_QOS)
    subscription(probe, PLANT_STATE, lambda m: heard["state"].append(m.sample_index))
    subscription(probe, CLOCK, lambda m: heard["clock"].append(m.clock.nanosec))
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(probe)
    try:
        # Matched first (the first publication may go out before the probe matched), then two re-sends.
        assert spin_until(ex, lambda: len(heard["gap"]) >= 1, timeout_s=10)
        n_gap = len(heard["gap"])
        assert spin_until(ex, lambda: len(heard["gap"]) >= n_gap + 2, timeout_s=10)
        assert set(heard["gap"]) == {0}
        assert len(heard["state"]) <= 1 and len(heard["clock"]) <= 1
    finally:
        ex.shutdown()
        probe.destroy_node()
        plant.destroy_node()


def test_saturation_is_an_event_when_a_channel_begins_to_clip(ros_context) -> None:
    """Twenty samples in lock-step, commands far above the coil's limit on samples 0-9 and 15-19: two
    SATURATION events (one a clipping episode), not fifteen (a ball held at the magnet clips every
    sample: an event per sample flooded plant_events and made a realtime plant late)."""
    plant = PlantNode(context=ros_context, parameter_overrides=[Parameter("duration_s", value=0.02)])
    probe = rclpy.create_node("saturation_probe", context=ros_context)
    events: list[PlantEvent] = []
    subscription(probe, PLANT_EVENTS, events.append)
    pub = probe.create_publisher(CoilCommand, "coil_command", DATA_QOS)
    i0 = float(plant.sim.command_eq[0])

    def answer(msg: GapMeasurement) -> None:
        clipped = msg.sample_index < 10 or msg.sample_index >= 15
        pub.publish(CoilCommand(sample_index=msg.sample_index, mode=CoilCommand.MODE_CURRENT,
                                value=[1e4 if clipped else i0]))

    probe.create_subscription(GapMeasurement, "gap", answer, DATA_QOS)
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(probe)
    try:
        assert spin_until(ex, lambda: plant.finished, timeout_s=20)
        assert spin_until(ex, lambda: len([e for e in events if e.kind == PlantEvent.SATURATION]) >= 2, timeout_s=5)
        spin_until(ex, lambda: False, timeout_s=0.3)  # nothing more comes
        saturation = [e for e in events if e.kind == PlantEvent.SATURATION]
        assert [(e.sample_index, e.channel) for e in saturation] == [(1, 0), (16, 0)]
    finally:
        ex.shutdown()
        probe.destroy_node()
        plant.destroy_node()


def test_state_decimation_below_one_is_refused(ros_context) -> None:
    with pytest.raises(MaglevPlantError, match="state_decimation"):
        PlantNode(context=ros_context, parameter_overrides=[Parameter("state_decimation", value=0)])


def test_forcing_peer_is_counted_silent_only_once_it_has_sent_a_force(ros_context) -> None:
    """wait_for_force set while the experiment node is still arming is no PEER_TIMEOUT; once forces
    came and stop, the plant says it waits for the force (and, with a duration, stops)."""
    from maglev_interfaces.msg import ExternalForce

    from maglev_control.controller_node import ControllerNode

    timeout_s = 0.3
    plant = PlantNode(context=ros_context, parameter_overrides=[
        Parameter("peer_timeout_s", value=timeout_s), Parameter("duration_s", value=10.0)])
    controller = ControllerNode(context=ros_context)
    probe = rclpy.create_node("probe", context=ros_context)
    events: list[PlantEvent] = []
    subscription(probe, PLANT_EVENTS, events.append)
    force = probe.create_publisher(ExternalForce, "force", DATA_QOS)
    ex = make_executor(ros_context)
    for node in (plant, controller, probe):
        ex.add_node(node)
    assert spin_until(ex, lambda: plant.sim.index >= 20, timeout_s=10)
    plant.set_parameters([Parameter("wait_for_force", value=True)])
    stalled_at = plant.sim.index
    # Five peer timeouts with no force yet: an arming peer, not a silent one. (The one wall-clock
    # window of this file: the behaviour under test is that nothing happens in it.)
    spin_until(ex, lambda: bool(events), timeout_s=5 * timeout_s + 0.5)
    assert not [e for e in events if e.kind == PlantEvent.PEER_TIMEOUT] and not plant.finished
    assert plant.sim.index == stalled_at  # its command came; its force did not
    # One force: the plant goes on; then silence, counted now.
    assert spin_until(ex, lambda: force.get_subscription_count() > 0, timeout_s=5)
    force.publish(ExternalForce(sample_index=plant.sim.index, force_n=0.0))
    assert spin_until(ex, lambda: any(e.kind == PlantEvent.PEER_TIMEOUT for e in events), timeout_s=10)
    event = next(e for e in events if e.kind == PlantEvent.PEER_TIMEOUT)
    assert "waiting for the force (experiment node)" in event.detail and plant.finished
    assert plant.sim.index == stalled_at + 1
    ex.shutdown()
    for node in (probe, controller, plant):
        node.destroy_node()


def test_realtime_timer_runs_on_the_steady_clock_and_the_schedule_on_its_ticks(ros_context) -> None:
    """On the ROS (system) clock the timer drifted against the monotonic schedule until every sample
    of a 1 kHz rig started a period late; the schedule also follows the timer's own phase."""
    from rclpy.clock import ClockType
    from rclpy.timer import TimerInfo

    lead_s = 120e-6
    plant = PlantNode(context=ros_context, parameter_overrides=[
        Parameter("mode", value="realtime"), Parameter("rate_hz", value=2000.0),
        Parameter("realtime_timer_lead_s", value=lead_s)])
    try:
        sample_timers = [t for t in plant.timers if t.timer_period_ns == 500_000]
        assert len(sample_timers) == 1 and sample_timers[0].clock.clock_type == ClockType.STEADY_TIME
        # a first callback 10.3 periods after the timer's nominal tick (the node spun late)
        before_s = time.monotonic()
        tick_ns = time.monotonic_ns() - 5_150_000
        plant._on_timer(TimerInfo(expected_call_time=tick_ns, actual_call_time=tick_ns,
                                  clock_type=ClockType.STEADY_TIME))
        after_s = time.monotonic()
        assert plant.schedule is not None
        first_tick_s = plant.schedule.start_s - lead_s  # the timer's first tick after the callback began
        periods = (first_tick_s - tick_ns * 1e-9) / 5e-4
        assert periods == pytest.approx(round(periods), abs=1e-5) and round(periods) >= 11
        assert before_s < first_tick_s <= after_s + 5e-4
    finally:
        plant.destroy_node()


def test_a_negative_timer_lead_is_refused(ros_context) -> None:
    with pytest.raises(MaglevPlantError, match="realtime_timer_lead_s"):
        PlantNode(context=ros_context, parameter_overrides=[Parameter("realtime_timer_lead_s", value=-1e-4)])
