"""The plant node's edges: bad parameter files, non-finite commands, lock-step pairing."""

from __future__ import annotations

import math
import subprocess
import sys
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


def test_a_realtime_plant_computes_its_samples_on_its_metronome_thread_which_ends_with_the_node(ros_context) -> None:
    """The samples run on the plant's own thread, under the process's sample lock, and that thread
    ends with the node."""
    import threading

    from maglev_plant.local_delivery import local_delivery

    plant = PlantNode(context=ros_context, parameter_overrides=[
        Parameter("mode", value="realtime"), Parameter("rate_hz", value=1000.0), Parameter("duration_s", value=0.2)])
    ex = make_executor(ros_context)
    ex.add_node(plant)
    lock = local_delivery(ros_context).sample_lock
    computed_on: set[tuple[int, bool]] = set()
    plant.on_sample = lambda _index: computed_on.add((threading.get_ident(), lock._is_owned()))
    try:
        assert spin_until(ex, lambda: plant.finished, timeout_s=60.0, wake=plant.finished_future)
        metronome = plant.metronome
        assert metronome is not None and plant.sim.index == 200
        assert computed_on == {(metronome._thread.ident, True)} and metronome._thread.ident != threading.get_ident()
        report = plant.realtime_report()
        assert report is not None and report["samples"] == 200
    finally:
        ex.shutdown()
        plant.destroy_node()
    assert plant.metronome is not None and not plant.metronome.running
    assert not [t for t in threading.enumerate() if t.name.startswith("metronome")]


def test_a_realtime_sample_that_raises_ends_the_run_as_a_fault_not_a_silent_stall(ros_context) -> None:
    plant = PlantNode(context=ros_context, parameter_overrides=[
        Parameter("mode", value="realtime"), Parameter("rate_hz", value=1000.0)])  # (no duration: runs until stopped)
    ex = make_executor(ros_context)
    ex.add_node(plant)

    def broken(index: int) -> None:
        if index == 50:
            raise RuntimeError("a listener failed")

    plant.on_sample = broken
    try:
        assert spin_until(ex, lambda: plant.finished, timeout_s=60.0, wake=plant.finished_future)
        assert plant.faulted and plant.exit_status != 0 and plant.sim.index == 50
        assert "failed at sample 50: RuntimeError: a listener failed" in plant.fault_detail
    finally:
        ex.shutdown()
        plant.destroy_node()
    assert plant.metronome is not None and not plant.metronome.running


def test_a_realtime_plant_takes_its_commands_in_process_and_a_lockstep_plant_refuses(ros_context) -> None:
    from maglev_plant.graph_contract import COIL_COMMAND, Unpublished, publisher

    lockstep = PlantNode(context=ros_context, node_name="lockstep_plant")
    try:
        with pytest.raises(MaglevPlantError, match="lock-step"):
            lockstep.take_commands_in_process()
    finally:
        lockstep.destroy_node()
    plant = PlantNode(context=ros_context, parameter_overrides=[Parameter("mode", value="realtime")])
    sender = rclpy.create_node("local_controller", context=ros_context)
    try:
        topic = plant.resolve_topic_name(COIL_COMMAND.name)
        assert len(plant.get_subscriptions_info_by_topic(topic)) == 1
        plant.take_commands_in_process()
        assert plant.get_subscriptions_info_by_topic(topic) == []
        out, pub = Unpublished(sender), publisher(sender, COIL_COMMAND)
        header = (0, "")
        value = plant.sim.command_eq[0] + 0.125
        # held inside the publishing call: no executor, no DDS delivery
        out.publish(pub, COIL_COMMAND.wire.encode_values((header, 0, plant.command_mode, [value])))
        assert plant._held_command.tolist() == [value]
        out.publish(pub, COIL_COMMAND.wire.encode_values((header, 1, plant.command_mode, [math.nan])))
        assert plant._held_command.tolist() == [value]  # a non-finite command is refused as ever
    finally:
        sender.destroy_node()
        plant.destroy_node()
