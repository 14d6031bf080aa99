"""A recorder in the rig's process takes the rig's per-sample topics from their publishers
(maglev_plant.local_delivery): the same bag as through DDS, and another process's publisher of such
a topic is recorded too, without the local messages twice."""

from __future__ import annotations

from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rosbags.rosbag2 import Reader

from maglev_experiments.nodes.experiment import ExperimentNode
from maglev_experiments.nodes.recorder import LocalSource, RecorderNode
from maglev_experiments.protocols import HarmonicProtocol
from maglev_experiments.rig.graph import GraphOptions, build_rig
from maglev_plant.graph_contract import CONTROLLER_STATUS, Unpublished, publisher
from maglev_plant.ros_spin import close_graph, make_executor, spin_until
from maglev_plant.wire_index import sample_index_of

PER_SAMPLE = ("/gap", "/coil_current", "/plant_state", "/clock", "/coil_command", "/controller_status", "/force")


def _messages(bag: Path) -> dict[str, list[bytes]]:
    """Each topic's messages in bag order, a lock-step re-send (the same bytes again) counted once."""
    out: dict[str, list[bytes]] = {}
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            seen = out.setdefault(conn.topic, [])
            if not seen or seen[-1] != raw:
                seen.append(bytes(raw))
    return out


def test_the_local_recorder_writes_what_a_dds_recorder_beside_it_writes(ros_context, tmp_path: Path) -> None:
    # The local recorder first (as a session builds it): each topic moves from DDS to its publisher as
    # that is created. The DDS one last: the first publications (plant_state 0, /clock 0) it cannot have.
    local = RecorderNode(bag_dir=tmp_path / "local", context=ros_context)
    assert not any(isinstance(s, LocalSource) for s in local.subscriptions_by_topic.values())  # nothing local yet
    plant, controller = build_rig(GraphOptions(), ros_context, wait_for_force=True, duration_s=0.0)
    experiment = ExperimentNode(context=ros_context, parameter_overrides=[Parameter("hold_when_idle", value=True)])
    dds = RecorderNode(bag_dir=tmp_path / "dds", node_name="dds_recorder", context=ros_context,
                       parameter_overrides=[Parameter("local_delivery", value=False)])
    nodes = [plant, controller, experiment, local, dds]
    executor = make_executor(ros_context)
    for node in nodes:
        executor.add_node(node)
    try:
        assert all(isinstance(local.subscriptions_by_topic[t], LocalSource) for t in PER_SAMPLE)
        assert not any(isinstance(s, LocalSource) for s in dds.subscriptions_by_topic.values())
        assert spin_until(executor, lambda: local.matched() and dds.matched(), timeout_s=30)
        done = experiment.start(HarmonicProtocol(freq_hz=12.0, duration_s=0.3), rate_hz=1000.0)
        assert spin_until(executor, done.done, timeout_s=60)
        last = {t: local.recorder.accounts()[t].last_sequence for t in PER_SAMPLE if t != "/clock"}
        assert last["/gap"] >= 300
        # Through DDS the last samples come a little later: wait until the DDS recorder has them too.
        assert spin_until(executor, lambda: all(dds.recorder.accounts()[t].last_sequence == n
                                                for t, n in last.items()), timeout_s=30)
    finally:
        close_graph(executor, nodes)
    in_local, in_dds = _messages(tmp_path / "local"), _messages(tmp_path / "dds")
    def from_goal(topic: str, messages: list[bytes]) -> list[bytes]:
        """From the goal's first sample on (the held plant re-sends sample 0 before both matched)."""
        if topic == "/clock":  # (no sample index: the goal's 300 samples)
            return messages[-300:]
        return [m for m in messages if sample_index_of(m) >= 1]

    for topic in PER_SAMPLE:
        assert from_goal(topic, in_local[topic]) == from_goal(topic, in_dds[topic]), topic
        assert len(from_goal(topic, in_local[topic])) >= 299, topic  # (the force of the last sample is not sent)
    assert local.report.check.complete and local.report.check.lost == 0


def test_another_process_publishing_a_local_topic_is_recorded_without_echoes(ros_context, tmp_path: Path) -> None:
    here = rclpy.create_node("status_here", context=ros_context)
    send_here = Unpublished(here)
    pub_here = publisher(here, CONTROLLER_STATUS)
    recorder = RecorderNode(bag_dir=tmp_path / "bag", context=ros_context,
                            parameter_overrides=[Parameter("discover", value=False)])
    other_context = Context()  # another DDS participant: what another process is to this one
    rclpy.init(context=other_context, domain_id=ros_context.get_domain_id())
    there = rclpy.create_node("status_there", context=other_context)
    send_there = Unpublished(there)
    pub_there = publisher(there, CONTROLLER_STATUS)
    ex_here, ex_there = make_executor(ros_context), make_executor(other_context)
    ex_here.add_node(here)
    ex_here.add_node(recorder)
    ex_there.add_node(there)

    def status(index: int, text: str) -> bytes:
        return CONTROLLER_STATUS.wire.encode_values(((index, ""), index, "pd", [False], [0.0], [0.0], text))

    def spin_both(condition, timeout_s: float = 30.0) -> bool:  # type: ignore[no-untyped-def]
        return spin_until(ex_here, lambda: spin_until(ex_there, condition, timeout_s=0.01), timeout_s=timeout_s)

    source = recorder.subscriptions_by_topic["/controller_status"]
    try:
        assert isinstance(source, LocalSource) and source.dds is None
        send_here.publish(pub_here, status(0, "here 0"))
        assert spin_both(lambda: source.dds is not None)  # the recorder's discovery period saw the other node
        assert spin_both(lambda: source.dds.get_publisher_count() == 2 and pub_there.get_subscription_count() == 1)
        send_here.publish(pub_here, status(1, "here 1"))
        send_there.publish(pub_there, status(100, "there 100"))
        send_here.publish(pub_here, status(2, "here 2"))
        send_there.publish(pub_there, status(101, "there 101"))
        account = recorder.recorder.accounts
        assert spin_both(lambda: source.echoes.dropped == 2 and account()["/controller_status"].received == 5)
    finally:
        close_graph(ex_here, [here, recorder])
        close_graph(ex_there, [there])
        other_context.try_shutdown()
    with Reader(tmp_path / "bag") as reader:
        indices = sorted(sample_index_of(raw) for c, _, raw in reader.messages() if c.topic == "/controller_status")
    assert indices == [0, 1, 2, 100, 101]  # each local message once, both of the other process's
