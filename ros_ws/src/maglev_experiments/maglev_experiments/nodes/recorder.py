"""The recorder node: every topic of the graph, serialized, into a crash-safe rosbag2 MCAP bag.

A thin adapter over :class:`~maglev_experiments.bags.recorder.BagRecorder`: each raw (``raw=True``)
subscription callback is one ``BagRecorder.receive`` call with the wall-clock receive time and,
for the per-sample maglev types, the message's ``sample_index`` as the publisher sequence (read
from the bytes, :mod:`maglev_plant.wire_index`), so the bag's accounting counts skipped samples as lost and
re-sent ones as duplicates. Nothing is deserialized except the two low-rate experiment topics,
which also become the bag's metadata: ``experiment/info`` sets ``maglev.experiment`` (protocol and
parameters, model and parameter set, controller and gains, rate, software version) and each
``experiment/sweep_step`` appends a ``maglev.sweep_steps`` entry.

Topics: the graph's (``GRAPH_TOPICS``, subscribed at start so nothing published after matching is
missed) plus whatever discovery finds every ``discovery_period_s`` (hidden ``_``-topics and types
the typestore does not know are skipped). QoS: reliable, ``depth`` deep. Each topic's channel
is written with its first message, with the QoS its publishers offer then
(``get_publishers_info_by_topic``, as rosbag2 records them: DDS discovery carries reliability,
durability, deadline, lifespan and liveliness, not history and depth, which read ``unknown``/0).

Time (parameter ``log_time``, default ``plant``): MCAP ``log_time`` is plant time, read from the
bytes (the stamp of a message the plant stamps: per-sample data, plant events, ``/clock``; else the
latest such stamp; :mod:`maglev_experiments.bags.recorder`), ``publish_time`` the wall-clock receive
time. Not the node clock with ``use_sim_time``: that needs a DDS ``/clock`` subscription into Python
(a callback per sample, on the graph's hot path) and lags the samples taken in-process. ``wall``:
log time = receive time (a graph without a plant). The node's own timer (discovery) runs on the
steady clock whatever ``use_sim_time`` says (:mod:`maglev_plant.steady_timer`).

In the rig's own process (``local_delivery``, default on) a per-sample topic that a node of this
process publishes is taken from its publisher, inside the publishing call
(:mod:`maglev_plant.local_delivery`), not through DDS: rclpy has no intra-process path, and DDS
delivery to a recorder beside the graph cost more than the graph itself. A topic is switched from its
DDS subscription to its local publisher when that publisher is created (before it publishes), unless
a node of another process publishes the topic already. When discovery finds a node of another process
publishing a locally taken topic too, the recorder subscribes it through DDS as well and drops the
echoes of the local messages: that publisher's messages sent before discovery saw it (at most
``discovery_period_s``) are not in the bag.

Serialized buffers from raw subscriptions are the exact CDR payload (measured: no trailing
slack, unlike ``rclpy.serialization.serialize_message``), so they are written as they come.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from maglev_experiments.bags import BagRecorder, ExperimentMetadata, RecordingReport, SweepStep, WriterOptions
from maglev_experiments.bags.recorder import LogTime, leading_stamp_ns
from maglev_experiments.bags.typestore import maglev_typestore
from maglev_plant.graph_contract import (
    CLOCK,
    EXPERIMENT_INFO,
    EXPERIMENT_SWEEP_STEP,
    PER_SAMPLE_TYPES,
    PLANT_EVENTS,
    RECORDED_TOPICS,
)
from maglev_plant.local_delivery import Echoes, LocalDelivery, local_delivery
from maglev_plant.ros_spin import run_node_process
from maglev_plant.steady_timer import steady_timer
from maglev_plant.wire import msgtype_of
from maglev_plant.wire_index import sample_index_of

#: The graph's topics a recorder subscribes at start (relative names resolve in its namespace).
GRAPH_TOPICS: dict[str, type] = {t.name: t.msg_type for t in RECORDED_TOPICS}
#: Types whose leading stamp is plant time (the plant stamps them: per-sample data, events, /clock).
PLANT_STAMPED_TYPES: frozenset[str] = PER_SAMPLE_TYPES | {PLANT_EVENTS.msgtype, CLOCK.msgtype}
#: What the recorder's ``log_time`` parameter takes -> :class:`BagRecorder`'s ``log_time``.
LOG_TIME_CLOCKS: dict[str, LogTime] = {"plant": "plant", "wall": "receive"}


def _qos_time(duration: Any) -> QosTime:
    ns = int(duration.nanoseconds)
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def bag_qos(profile: Any) -> Qos:
    """An rclpy ``QoSProfile`` (as discovery reports it) in rosbag2's form (rmw's enum values)."""
    return Qos(
        QosHistory(int(profile.history.value)),
        int(profile.depth),
        QosReliability(int(profile.reliability.value)),
        QosDurability(int(profile.durability.value)),
        _qos_time(profile.deadline),
        _qos_time(profile.lifespan),
        QosLiveliness(int(profile.liveliness.value)),
        _qos_time(profile.liveliness_lease_duration),
        bool(profile.avoid_ros_namespace_conventions),
    )


def message_class(msgtype: str) -> type:
    """The rosidl class of ``pkg/msg/Name``."""
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def is_hidden(topic: str) -> bool:
    """ROS hidden topics and services' internals: a name component starting with ``_``."""
    return any(part.startswith("_") for part in topic.split("/"))


class LocalSource:
    """A topic the recorder takes from publishers in its own process (it stands where the topic's
    subscription would: ``get_publisher_count`` counts those publishers); ``dds``: the subscription
    added once another process publishes the topic too, whose callback drops the local messages' echoes."""

    def __init__(self, delivery: LocalDelivery, topic: str, msg_class: type,
                 listener: Callable[[bytes], None]) -> None:
        self.delivery, self.topic, self.msg_class, self.listener = delivery, topic, msg_class, listener
        self.dds: Any = None
        self.echoes: Echoes | None = None
        delivery.listen(topic, listener)

    def get_publisher_count(self) -> int:
        return len(self.delivery.publishers.get(self.topic, ()))

    def close(self) -> None:
        self.delivery.unlisten(self.topic, self.listener)


class RecorderNode(Node):
    """Record the graph into ``bag_dir`` (parameter, or the keyword for in-process use).

    Parameters (ROS): ``bag_dir``, ``graph_topics`` (subscribe ``GRAPH_TOPICS`` at start),
    ``discover``, ``discovery_period_s`` (also how often it logs "recording <topic>" for each topic
    heard for the first time), ``exclude`` (topic names), ``depth``,
    ``chunk_size_bytes``, ``flush_period_s``, ``local_delivery``, ``log_time`` (``plant``/``wall``).
    """

    def __init__(
        self, *, bag_dir: str | Path | None = None, node_name: str = "maglev_recorder", **kwargs: Any
    ) -> None:
        super().__init__(node_name, **kwargs)
        d = self._declare
        path = d(
            "bag_dir", "" if bag_dir is None else str(bag_dir), "Bag directory to create (must not exist)"
        )
        graph = d("graph_topics", True, "Subscribe the graph's topics at start (gap, coil_current, ...)")
        self.discover = d("discover", True, "Also record topics found by discovery")
        period = d("discovery_period_s", 0.5, "Discovery period, s")
        self.exclude = set(d("exclude", [""], "Topic names never recorded"))
        self.depth = d("depth", 10000, "Subscription queue depth (reliable)")
        chunk = d("chunk_size_bytes", 256 * 1024, "Close and flush a chunk at this size, bytes")
        flush = d("flush_period_s", 0.5, "Also flush after this much receive time, s")
        self.local_delivery = d("local_delivery", True, "Take per-sample topics published in this process "
                                "from their publishers, not through DDS (a recorder in the rig's process)")
        self._local = local_delivery(self.context)
        self._topic_class: dict[str, tuple[type, Callable[[bytes], None]]] = {}  # topic -> (class, callback)
        log_time = d("log_time", "plant", "Clock of the bag's log times: plant (plant time; receive time "
                     "kept as publish time) or wall (receive time)")
        if not path:
            raise ValueError("bag_dir: the recorder needs a bag directory (parameter bag_dir)")
        if log_time not in LOG_TIME_CLOCKS:
            raise ValueError(f"log_time: must be 'plant' or 'wall', not {log_time!r}")
        options = WriterOptions(chunk_size_bytes=int(chunk), flush_period_ns=round(flush * 1e9))
        self.store = maglev_typestore()
        self.recorder: BagRecorder | None = None  # None until the bag is open (a failed open leaves it so)
        self.report: RecordingReport | None = None
        self.subscriptions_by_topic: dict[str, Any] = {}
        self.recorder = BagRecorder(path, typestore=self.store, options=options,
                                    log_time=LOG_TIME_CLOCKS[log_time]).open()
        self.skipped: dict[str, str] = {}
        self._goals: list[dict[str, Any]] = []  # every experiment recorded into this bag, in order
        self._info_topic = self.resolve_topic_name(EXPERIMENT_INFO.name)
        self._step_topic = self.resolve_topic_name(EXPERIMENT_SWEEP_STEP.name)
        if self.local_delivery:  # (once the bag is open: a failed constructor leaves nothing behind)
            self._local.watchers.append(self._on_local_publisher)
        if graph:
            for topic, cls in GRAPH_TOPICS.items():
                self.subscribe(self.resolve_topic_name(topic), msgtype_of(cls), cls)
        self._heard: set[str] = set()  # topics whose first message was logged
        steady_timer(self, period, self._on_period)

    def _declare(self, name: str, default: Any, description: str) -> Any:
        return self.declare_parameter(name, default, ParameterDescriptor(description=description)).value

    @property
    def _bag(self) -> BagRecorder:
        """The open bag: everything but ``on_exit`` runs after the constructor opened it."""
        assert self.recorder is not None
        return self.recorder

    @property
    def path(self) -> Path:
        """The bag directory."""
        return self._bag.path

    # -- subscriptions ------------------------------------------------------------------------------
    def subscribe(self, topic: str, msgtype: str, msg_class: type | None = None) -> bool:
        """Record ``topic`` from now on; False (and noted in ``skipped``) for an unknown type."""
        if topic in self.subscriptions_by_topic or topic in self.exclude:
            return False
        if msgtype not in self.store.fielddefs:
            self.skipped[topic] = f"type {msgtype} is not in the typestore"
            return False
        cls = msg_class or message_class(msgtype)
        self._bag.add_topic(topic, msgtype, offered_qos_of=lambda: self.offered_qos(topic),
                            plant_stamp_of=leading_stamp_ns if msgtype in PLANT_STAMPED_TYPES else None)
        record = self._callback(topic, msgtype)
        self._topic_class[topic] = (cls, record)
        if self.local_delivery and self._local.publishes_here(topic):
            self.subscriptions_by_topic[topic] = LocalSource(self._local, topic, cls, record)
        else:
            self.subscriptions_by_topic[topic] = self._dds_subscription(cls, topic, record)
        return True

    def offered_qos(self, topic: str) -> list[Qos]:
        """The QoS each publisher of ``topic`` offers, as discovery reports it (one entry each)."""
        return [bag_qos(info.qos_profile) for info in self.get_publishers_info_by_topic(topic)]

    def _published_elsewhere(self, topic: str) -> bool:
        """Whether discovery sees a node outside this process's local delivery publishing ``topic``."""
        here = self._local.publishers.get(topic, set())
        return any((i.node_namespace, i.node_name) not in here for i in self.get_publishers_info_by_topic(topic))

    def _dds_subscription(self, cls: type, topic: str, record: Callable[[bytes], None]) -> Any:
        qos = QoSProfile(depth=self.depth, reliability=ReliabilityPolicy.RELIABLE)
        return self.create_subscription(cls, topic, record, qos, raw=True)

    def _on_local_publisher(self, topic: str) -> None:
        """A node of this process is about to publish ``topic``: take it from there, not through DDS,
        unless a node of another process publishes it already (or already sent something)."""
        sub = self.subscriptions_by_topic.get(topic)
        if sub is None or isinstance(sub, LocalSource) or self.recorder is None or self.report is not None:
            return
        if self._published_elsewhere(topic) or self._bag.accounts()[topic].received:
            return
        self.destroy_subscription(sub)
        cls, record = self._topic_class[topic]
        self.subscriptions_by_topic[topic] = LocalSource(self._local, topic, cls, record)

    def watch_local_topics(self) -> list[str]:
        """A locally taken topic that a node of another process publishes as well: subscribe it through
        DDS too, dropping what arrives of the local messages. Returns the topics it did this for."""
        added = []
        for topic, source in self.subscriptions_by_topic.items():
            if not isinstance(source, LocalSource) or source.dds is not None:
                continue
            if not self._published_elsewhere(topic):
                continue
            echoes, record = Echoes(), source.listener

            def noted(data: bytes, record: Callable[[bytes], None] = record, echoes: Echoes = echoes) -> None:
                echoes.sent(data)
                record(data)

            def from_dds(data: bytes, record: Callable[[bytes], None] = record, echoes: Echoes = echoes) -> None:
                if not echoes.is_echo(data):
                    record(data)

            source.close()
            source.listener, source.echoes = noted, echoes
            self._local.listen(topic, noted)
            source.dds = self._dds_subscription(source.msg_class, topic, from_dds)
            self.get_logger().warning(f"{topic}: a node of another process publishes it too; recording it "
                                      "through DDS as well")
            added.append(topic)
        return added

    def _callback(self, topic: str, msgtype: str) -> Callable[[bytes], None]:
        if topic not in (self._info_topic, self._step_topic):
            sequence_of = sample_index_of if msgtype in PER_SAMPLE_TYPES else None
            return self._bag.inbox(topic, msgtype, sequence_of=sequence_of)
        receive, now = self._bag.receive, time.time_ns
        on_record = self._on_info if topic == self._info_topic else self._on_step

        def record_then_read(data: bytes) -> None:  # the node reads these itself: written at once
            receive(topic, msgtype, data, now())
            on_record(data)

        return record_then_read

    def _on_period(self) -> None:
        if self.discover:
            self.discover_topics()
        self.watch_local_topics()
        self.log_heard_topics()

    def log_heard_topics(self) -> list[str]:
        """Log (info, once per topic) each topic that has begun to be recorded; returns those new.
        Looked at from the discovery timer, never from the per-message path: a user (and a test)
        learns that the recording has begun without a cost per sample."""
        new = sorted(t for t, a in self._bag.accounts().items() if a.received > 0 and t not in self._heard)
        for topic in new:
            self._heard.add(topic)
            self.get_logger().info(f"recording {topic}")
        return new

    def discover_topics(self) -> list[str]:
        """Subscribe every new, visible topic of a known type; returns the names added."""
        added = []
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or topic in self.skipped or is_hidden(topic):
                continue
            if len(types) != 1:
                self.skipped[topic] = f"published with several types {types}"
                continue
            if self.subscribe(topic, types[0]):
                added.append(topic)
        return added

    def matched(self, topics: Mapping[str, Any] | list[str] | None = None) -> bool:
        """Whether every subscription of ``topics`` (default: the graph's) has matched a publisher."""
        names = [self.resolve_topic_name(t) for t in (topics if topics is not None else GRAPH_TOPICS)]
        subs = self.subscriptions_by_topic
        return all(n in subs and subs[n].get_publisher_count() > 0 for n in names)

    # -- experiment metadata ----------------------------------------------------------------------
    def _decode_string(self, data: bytes) -> dict[str, Any] | None:
        try:
            # (rosbags types a deserialized message as object: its class is made at run time)
            record = json.loads(self.store.deserialize_cdr(bytes(data), "std_msgs/msg/String").data)  # type: ignore[attr-defined]
        except (ValueError, TypeError) as exc:
            self.get_logger().warning(f"undecodable experiment record ignored: {exc}")
            return None
        return record if isinstance(record, dict) else None

    def _on_info(self, data: bytes) -> None:
        record = self._decode_string(data)
        if record is None or "metadata" not in record:
            return
        meta = dict(record["metadata"])
        goal = {
            "goal_id": meta.get("extra", {}).get("goal_id", ""),
            "protocol": meta.get("protocol"),
            "protocol_params": meta.get("protocol_params", {}),
        }
        if not self._goals or self._goals[-1]["goal_id"] != goal["goal_id"]:
            self._goals.append(goal)
        meta["extra"] = {**meta.get("extra", {}), "goals": self._goals}
        if record.get("event") == "end":
            meta["extra"] = {
                **meta.get("extra", {}),
                "result": {k: record.get(k) for k in ("success", "outcome", "message", "samples")},
            }
        self._bag.set_experiment(ExperimentMetadata.from_json(json.dumps(meta)))

    def _on_step(self, data: bytes) -> None:
        record = self._decode_string(data)
        if record is not None:
            self._bag.add_sweep_step(SweepStep.from_dict(record))

    # -- closing ----------------------------------------------------------------------------------
    def close(self) -> RecordingReport:
        """Close the bag (idempotent) and return its accounting."""
        if self.report is None:
            if self._on_local_publisher in self._local.watchers:
                self._local.watchers.remove(self._on_local_publisher)
            for sub in list(self.subscriptions_by_topic.values()):
                if isinstance(sub, LocalSource):
                    sub.close()
                    if sub.dds is not None:
                        self.destroy_subscription(sub.dds)
                else:
                    self.destroy_subscription(sub)
            self.subscriptions_by_topic.clear()
            self.report = self._bag.close()
        return self.report

    def on_exit(self) -> None:
        """Close the bag (what :func:`maglev_plant.ros_spin.close_graph` calls before teardown)."""
        if getattr(self, "recorder", None) is not None:  # the constructor may have failed before the bag opened
            self.close()

    def destroy_node(self) -> None:
        self.on_exit()
        super().destroy_node()


def report_dict(report: RecordingReport) -> dict[str, Any]:
    """JSON-able form of a recording report."""
    return {
        "path": str(report.path),
        "complete": report.check.complete,
        "lost": report.check.lost,
        "mismatched": {t: list(v) for t, v in report.check.mismatched.items()},
        "flushes": report.flushes,
        "topics": {
            t: {
                "received": a.received,
                "written": a.written,
                "missing": a.missing,
                "duplicates": a.out_of_order,
            }
            for t, a in report.accounts.items()
        },
    }


def main(args: list[str] | None = None) -> None:
    """Entry point: ``python -m maglev_experiments.nodes.recorder --ros-args -p bag_dir:=DIR``.

    Runs until SIGINT / SIGTERM, closes the bag (in ``destroy_node``) and prints its accounting as
    one JSON line on stdout; bad input (a bag that exists, an unwritable directory) is one line
    on stderr and exit status 2.
    """
    nodes: list[RecorderNode] = []

    def build() -> list[RecorderNode]:
        nodes.append(RecorderNode())
        return nodes

    def report() -> None:
        if nodes:
            json.dump(report_dict(nodes[0].close()), sys.stdout)
            sys.stdout.write("\n")

    run_node_process("maglev_recorder", build, args=args, after=report)


if __name__ == "__main__":
    main()
