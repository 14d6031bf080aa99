"""The recorder node in the lock-step graph: nothing lost, standard readers, experiment metadata."""

from __future__ import annotations

import numpy as np
import pytest
from experiment_helpers import options, per_sample
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from maglev_experiments.bags import parse_custom_data
from maglev_experiments.bags.manifest import read_manifest
from maglev_experiments.rig.session import run_experiment

RATE_HZ = 1000.0
IMPULSE = {"impulse": 0.002, "pulse_s": 0.002, "at_s": 0.1, "duration_s": 1.0}
PER_SAMPLE = ("/gap", "/coil_current", "/plant_state", "/coil_command", "/controller_status")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    bag = tmp_path_factory.mktemp("rec") / "impulse"
    return bag, run_experiment("impulse", IMPULSE, bag, options(RATE_HZ))


def test_every_published_sample_is_in_the_bag(recorded) -> None:
    bag, result = recorded
    assert result.success, result.message
    n = result.goals[0].samples
    assert n == 1000
    for topic in PER_SAMPLE:  # plant and controller publish samples 0..n (n: the sample after the last force)
        index, _ = per_sample(bag, topic)
        np.testing.assert_array_equal(index, np.arange(n + 1), err_msg=topic)
    force_index, force = per_sample(bag, "/force")
    np.testing.assert_array_equal(force_index, np.arange(n))  # the held plant: sample n is not answered
    assert np.count_nonzero(force["force_n"]) == 2  # the 2 ms pulse at 1 kHz
    rec = result.recording
    assert rec["complete"] and rec["lost"] == 0 and not rec["mismatched"]
    for topic in PER_SAMPLE:
        # accounting (publisher sample_index) = what the bag's metadata.yaml counts
        assert rec["topics"][topic]["missing"] == 0
    counts = {
        t["topic_metadata"]["name"]: t["message_count"]
        for t in read_manifest(bag)["topics_with_message_count"]
    }
    assert all(counts[t] == rec["topics"][t]["written"] for t in counts)
    assert counts["/clock"] >= n + 1


def test_log_time_is_plant_time_and_publish_time_the_wall_clock(recorded) -> None:
    from mcap.reader import make_reader

    from maglev_experiments.bags import read_topic_arrays

    bag, _ = recorded
    gap = read_topic_arrays(bag, "/gap")
    np.testing.assert_array_equal(gap.log_time_ns, gap.stamp_ns)  # each sample logs at its own time
    manifest = read_manifest(bag)
    start, span = manifest["starting_time"]["nanoseconds_since_epoch"], manifest["duration"]["nanoseconds"]
    assert (start, span) == (int(gap.stamp_ns.min()), int(gap.stamp_ns.max() - gap.stamp_ns.min()))
    assert span == 1_000_000_000  # samples 0..1000 at 1 kHz: the plant's span, whatever the wall took
    assert manifest["custom_data"]["maglev.log_time"] == "plant"
    (mcap,) = bag.glob("*.mcap")
    with mcap.open("rb") as f:
        publish = [m.publish_time for _, _, m in make_reader(f).iter_messages(log_time_order=False)]
    assert min(publish) > 10**18, "publish_time: the wall-clock receive time"


def test_each_topic_has_its_publishers_qos_as_the_contract_offers_it(recorded) -> None:
    from rosbags.rosbag2.metadata import parse_qos

    from maglev_plant.graph_contract import RECORDED_TOPICS

    bag, _ = recorded
    topics = {t["topic_metadata"]["name"]: t for t in read_manifest(bag)["topics_with_message_count"]}
    with Reader(bag) as reader:
        by_channel = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    for contract in RECORDED_TOPICS:
        name = contract.name if contract.name.startswith("/") else "/" + contract.name
        offered = parse_qos(topics[name]["topic_metadata"]["offered_qos_profiles"])
        assert offered, f"{name}: no QoS recorded"
        assert offered == by_channel[name], f"{name}: metadata.yaml and the MCAP channel agree"
        for q in offered:  # (what DDS discovery carries; history and depth read unknown / 0, as in rosbag2)
            assert q.reliability.value == contract.qos.reliability.value, name
            assert q.durability.value == contract.qos.durability.value, name


def test_rosbags_anyreader_decodes_every_message(recorded) -> None:
    bag, result = recorded
    decoded: dict[str, int] = {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)  # raises on a buffer that is not exactly the CDR message
            decoded[conn.topic] = decoded.get(conn.topic, 0) + 1
    with Reader(bag) as raw_reader:  # the experiment metadata as rosbags parses metadata.yaml
        meta = parse_custom_data(raw_reader.storage.metadata.custom)
    assert decoded == {t: v["written"] for t, v in result.recording["topics"].items() if v["written"]}
    exp = meta.experiment
    assert exp.protocol == "impulse" and exp.model == "ball_inoue" and exp.param_set == "inoue2004_theory"
    assert exp.controller == "pd" and exp.gains["pd.kp"] == pytest.approx(1368.0)  # Inoue eq. 10: 1.368 A/mm
    assert exp.sample_rate_hz == RATE_HZ and exp.software_version
    assert exp.protocol_params["event_time_ns"] == 100_000_000 and exp.protocol_params["impulse"] == 0.002
    assert exp.extra["result"]["success"] and exp.extra["plant_parameters"]["mass_kg"] == 0.615
    assert read_manifest(bag)["version"] == 9


def test_mcap_ros2_reader_decodes_every_message(recorded) -> None:
    bag, result = recorded
    files = sorted(bag.glob("*.mcap"))
    assert len(files) == 1
    counts: dict[str, int] = {}
    last_gap = None
    for msg in read_ros2_messages(str(files[0])):
        counts[msg.channel.topic] = counts.get(msg.channel.topic, 0) + 1
        if msg.channel.topic == "/gap":
            last_gap = msg.ros_msg
    assert counts == {t: v["written"] for t, v in result.recording["topics"].items() if v["written"]}
    assert last_gap.sample_index == 1000 and abs(last_gap.gap_m[0] - 5.25e-3) < 20e-6


def test_existing_bag_is_refused_with_its_path(ros_context, tmp_path) -> None:
    from maglev_experiments.bags.errors import BagFormatError
    from maglev_experiments.nodes.recorder import RecorderNode

    (tmp_path / "taken").mkdir()
    with pytest.raises(BagFormatError, match=r"taken.*exists already"):
        RecorderNode(bag_dir=tmp_path / "taken", context=ros_context)
    ros_context.try_shutdown()  # destroys the half-built node: must not raise (it used to hide the error)


def test_recorder_logs_each_topic_once_when_its_first_message_arrives(ros_context, tmp_path) -> None:
    import rclpy
    from maglev_interfaces.msg import GapMeasurement

    from maglev_experiments.nodes.recorder import RecorderNode
    from maglev_plant.graph_contract import DATA_QOS
    from maglev_plant.ros_spin import close_graph, make_executor, spin_until

    recorder = RecorderNode(bag_dir=tmp_path / "bag", context=ros_context,
                            parameter_overrides=[rclpy.parameter.Parameter("discover", value=False)])
    talker = rclpy.create_node("talker", context=ros_context)
    pub = talker.create_publisher(GapMeasurement, "gap", DATA_QOS)
    executor = make_executor(ros_context)
    for node in (recorder, talker):
        executor.add_node(node)
    try:
        assert recorder.log_heard_topics() == [], "nothing heard yet"
        assert spin_until(executor, lambda: recorder.matched(["gap"]), timeout_s=30.0)
        pub.publish(GapMeasurement(sample_index=0, gap_m=[5e-3]))
        assert spin_until(executor, lambda: recorder.recorder.accounts()["/gap"].received == 1, timeout_s=30.0)
        assert recorder.log_heard_topics() == ["/gap"]
        pub.publish(GapMeasurement(sample_index=1, gap_m=[5e-3]))
        assert spin_until(executor, lambda: recorder.recorder.accounts()["/gap"].received == 2, timeout_s=30.0)
        assert recorder.log_heard_topics() == [], "once per topic"
    finally:
        close_graph(executor, [recorder, talker])
