"""Plant-time log times and recorded QoS in the recorder core; the playback core (order, /clock, schedule)."""

from __future__ import annotations

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import parse_qos

from maglev_experiments.bags import BagRecorder, maglev_typestore, parse_custom_data, read_topic_arrays
from maglev_experiments.bags.errors import TopicSelectionError
from maglev_experiments.bags.manifest import read_manifest
from maglev_experiments.bags.metadata import KEY_LOG_TIME
from maglev_experiments.bags.playback import (
    CLOCK_TOPIC,
    PLAYER_DEPTH,
    BagPlayback,
    PlaybackSchedule,
    clock_cdr,
    playback_qos,
)
from maglev_experiments.bags.recorder import leading_stamp_ns
from maglev_experiments.bags.typestore import GAP_MEASUREMENT

STORE = maglev_typestore()
STRING = "std_msgs/msg/String"
CLOCK = "rosgraph_msgs/msg/Clock"
WALL0_NS = 1_700_000_000_000_000_000  # a wall-clock receive time, far from any plant time
INF = QosTime(9223372036, 854775807)  # rmw's infinite duration, as discovery reports it
RELIABLE_VOLATILE = Qos(QosHistory.UNKNOWN, 0, QosReliability.RELIABLE, QosDurability.VOLATILE, INF, INF,
                        QosLiveliness.AUTOMATIC, INF, False)


def gap_cdr(k: int, stamp_ns: int) -> bytes:
    t = STORE.types["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
    header = STORE.types["std_msgs/msg/Header"](stamp=t, frame_id="")
    msg = STORE.types[GAP_MEASUREMENT](header=header, sample_index=k, gap_m=np.array([5e-3]), in_range=np.array([True]))
    return bytes(STORE.serialize_cdr(msg, GAP_MEASUREMENT))


def text_cdr(text: str) -> bytes:
    return bytes(STORE.serialize_cdr(STORE.types[STRING](data=text), STRING))


def log_and_publish_times(bag) -> list[tuple[str, int, int]]:
    (mcap,) = bag.glob("*.mcap")
    with mcap.open("rb") as f:
        return [(c.topic, m.log_time, m.publish_time) for _, c, m in make_reader(f).iter_messages(log_time_order=False)]


def record_plant_time(bag, *, n: int = 50, dt_ns: int = 2_000_000, wall_dt_ns: int = 4_000_000) -> None:
    """A plant at 500 Hz recorded at half real time (wall receive times twice the plant's spacing)."""
    with BagRecorder(bag, log_time="plant") as rec:
        rec.add_topic("/gap", GAP_MEASUREMENT, plant_stamp_of=leading_stamp_ns,
                      offered_qos_of=lambda: [RELIABLE_VOLATILE])
        rec.add_topic("/force", "maglev_interfaces/msg/ExternalForce", offered_qos_of=lambda: [RELIABLE_VOLATILE])
        rec.add_topic("/info", STRING)
        rec.receive("/info", STRING, text_cdr("before the first sample"), WALL0_NS - 1)
        gap = rec.inbox("/gap", GAP_MEASUREMENT)
        for k in range(n):
            gap(gap_cdr(k, k * dt_ns))
        rec.receive("/info", STRING, text_cdr("after the last"), WALL0_NS + n * wall_dt_ns)


def test_plant_time_log_times_equal_the_stamps_and_receive_time_is_kept(tmp_path) -> None:
    bag = tmp_path / "plant"
    record_plant_time(bag)
    times = log_and_publish_times(bag)
    gap_log = [t for topic, t, _ in times if topic == "/gap"]
    assert gap_log == [k * 2_000_000 for k in range(50)]
    info = [(t, p) for topic, t, p in times if topic == "/info"]
    assert info[0] == (0, WALL0_NS - 1), "before the first plant time: logged at it, receive time kept"
    assert info[1][0] == 49 * 2_000_000, "unstamped: the latest plant time"
    assert all(p > WALL0_NS // 2 for _, _, p in times), "publish_time is the wall receive time"
    manifest = read_manifest(bag)
    assert manifest["duration"]["nanoseconds"] == 49 * 2_000_000  # the plant's span, not the wall's
    assert manifest["starting_time"]["nanoseconds_since_epoch"] == 0
    assert parse_custom_data(manifest["custom_data"]).custom_data[KEY_LOG_TIME] == "plant"
    with AnyReader([bag]) as reader:  # rosbags reads it, in plant-time order
        stamps = [t for c, t, _ in reader.messages() if c.topic == "/gap"]
    assert stamps == gap_log
    arrays = read_topic_arrays(bag, "/gap")
    np.testing.assert_array_equal(arrays.log_time_ns, arrays.stamp_ns)


def test_recorded_qos_is_in_channel_metadata_and_manifest_and_unheard_topics_are_listed(tmp_path) -> None:
    bag = tmp_path / "qos"
    record_plant_time(bag)
    (mcap,) = bag.glob("*.mcap")
    with mcap.open("rb") as f:
        channels = {c.topic: c for c in make_reader(f).get_summary().channels.values()}
    assert parse_qos(channels["/gap"].metadata["offered_qos_profiles"]) == [RELIABLE_VOLATILE]
    topics = {t["topic_metadata"]["name"]: t for t in read_manifest(bag)["topics_with_message_count"]}
    assert parse_qos(topics["/gap"]["topic_metadata"]["offered_qos_profiles"]) == [RELIABLE_VOLATILE]
    assert topics["/force"]["message_count"] == 0, "subscribed, never heard: still listed, with its QoS"
    assert parse_qos(topics["/force"]["topic_metadata"]["offered_qos_profiles"]) == [RELIABLE_VOLATILE]
    with AnyReader([bag]) as reader:
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert qos["/gap"] == [RELIABLE_VOLATILE]


def test_a_recording_without_plant_time_logs_receive_time(tmp_path) -> None:
    bag = tmp_path / "wall"
    with BagRecorder(bag, log_time="plant") as rec:
        for k in range(3):
            rec.receive("/info", STRING, text_cdr(str(k)), WALL0_NS + k)
    assert [t for _, t, _ in log_and_publish_times(bag)] == [WALL0_NS, WALL0_NS + 1, WALL0_NS + 2]
    assert read_manifest(bag)["custom_data"][KEY_LOG_TIME] == "receive"


def test_playback_is_in_log_time_order_with_clock_generated(tmp_path) -> None:
    bag = tmp_path / "plant"
    record_plant_time(bag, n=5)
    pb = BagPlayback(bag)
    assert pb.generates_clock and pb.log_time == "plant"
    played = list(pb.messages())
    assert [m.log_time_ns for m in played] == sorted(m.log_time_ns for m in played)
    clocks = [m for m in played if m.topic == CLOCK_TOPIC]
    assert [m.log_time_ns for m in clocks] == [k * 2_000_000 for k in range(5)]
    assert all(STORE.deserialize_cdr(m.data, CLOCK).clock.nanosec == m.log_time_ns for m in clocks)
    assert played[0].topic == CLOCK_TOPIC and played[1].topic == "/info", "the clock leads its time's messages"
    gaps = [m.data for m in played if m.topic == "/gap"]
    assert gaps == [gap_cdr(k, k * 2_000_000) for k in range(5)], "the recorded bytes"
    assert {m.topic for m in BagPlayback(bag, topics=["/gap"], clock=False).messages()} == {"/gap"}
    with pytest.raises(TopicSelectionError, match="/nope not in"):
        BagPlayback(bag, topics=["/nope"])


def test_a_bag_with_its_own_clock_plays_that_clock(tmp_path) -> None:
    bag = tmp_path / "clocked"
    with BagRecorder(bag, log_time="plant") as rec:
        rec.add_topic(CLOCK_TOPIC, CLOCK, plant_stamp_of=leading_stamp_ns)
        for k in range(3):
            rec.receive(CLOCK_TOPIC, CLOCK, clock_cdr(k * 1000), WALL0_NS + k)
    pb = BagPlayback(bag)
    assert not pb.generates_clock
    assert [(m.topic, m.log_time_ns, m.data) for m in pb.messages()] == [
        (CLOCK_TOPIC, k * 1000, clock_cdr(k * 1000)) for k in range(3)]


def test_schedule_at_rate_2_takes_half_the_wall_time() -> None:
    span_ns = 74_000_000_000
    s1, s2 = PlaybackSchedule(10, 500, 1.0), PlaybackSchedule(10, 500, 2.0)
    assert s1.due_wall_ns(10 + span_ns) - 500 == span_ns
    assert s2.due_wall_ns(10 + span_ns) - 500 == span_ns // 2 == s2.wall_span_ns(span_ns)
    assert s2.due_wall_ns(10) == 500
    with pytest.raises(ValueError, match="rate"):
        PlaybackSchedule(0, 0, 0.0)


def test_playback_qos_adapts_to_every_recorded_publisher() -> None:
    transient = RELIABLE_VOLATILE._replace(durability=QosDurability.TRANSIENT_LOCAL)
    best_effort = RELIABLE_VOLATILE._replace(reliability=QosReliability.BEST_EFFORT)
    q = playback_qos([RELIABLE_VOLATILE])
    assert (q.reliability, q.durability, q.history, q.depth) == (
        QosReliability.RELIABLE, QosDurability.VOLATILE, QosHistory.KEEP_LAST, PLAYER_DEPTH)
    assert playback_qos([transient]).durability == QosDurability.TRANSIENT_LOCAL
    assert playback_qos([transient, RELIABLE_VOLATILE]).durability == QosDurability.VOLATILE
    assert playback_qos([best_effort, RELIABLE_VOLATILE]).reliability == QosReliability.BEST_EFFORT
    assert playback_qos([]).reliability == QosReliability.RELIABLE  # a bag from before QoS was recorded
    assert playback_qos([RELIABLE_VOLATILE._replace(history=QosHistory.KEEP_LAST, depth=7)]).depth == 7
