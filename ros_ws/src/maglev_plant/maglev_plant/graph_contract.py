"""The graph contract: every topic of a maglev rig, its message type, its QoS and its wire codec.

One home for what the nodes agree on. A node, the recorder, a probe in a test and the bag code
import names from here and never spell a topic, a type or a QoS of their own::

    pub = node.create_publisher(GAP.msg_type, GAP.name, GAP.qos)
    msg = GAP.wire.decode(raw_bytes)

Names without a leading ``/`` are relative: a rig in a namespace (``--ros-args -r __ns:=/rig1``)
carries its own copies; ``/clock`` and ``/diagnostics`` are global, as in every ROS 2 graph.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from maglev_interfaces.msg import (
    CoilCommand,
    CoilCurrent,
    ControllerStatus,
    ExternalForce,
    GapMeasurement,
    PlantEvent,
    PlantState,
    RigClaim,
)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from maglev_plant.local_delivery import local_delivery
from maglev_plant.wire import WireCodec, fields_of, msgtype_of

#: Per-sample data. Reliable with a deep history: a subscriber that stalls (a recorder process
#: starting cold) gets every sample re-sent as long as it is less than 1000 samples behind.
DATA_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: Plant events are kept for late joiners (a recorder or an experiment node that starts after a
#: CONTACT or a SECOND_PLANT still hears it): transient-local, the last 100.
EVENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Experiment records (start/end of a goal, sweep steps): reliable, not kept for late joiners.
INFO_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
#: The rig claim (:mod:`maglev_plant.rig_claim`). Transient-local with one sample per writer: a node
#: that matches a plant later gets its claim at once; a dead plant's writer cannot deliver anything,
#: so a claim heard is a live plant.
CLAIM_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: /clock and /diagnostics, as rclpy's own defaults for them.
DEFAULT_QOS = QoSProfile(depth=10)


@dataclass(frozen=True)
class Topic:
    """One topic of the graph: ``name`` (relative unless it starts with ``/``), ``msg_type``, the
    ``qos`` its publisher offers, who publishes it, and what it carries."""

    name: str
    msg_type: type
    qos: QoSProfile
    publisher: str
    description: str

    @property
    def msgtype(self) -> str:
        """``pkg/msg/Name``, as rosbag2 and MCAP spell the type."""
        return msgtype_of(self.msg_type)


@dataclass(frozen=True)
class SampleTopic(Topic):
    """A per-sample topic (one message per sample index): it also has a codec for raw CDR in and
    out (:class:`~maglev_plant.wire.WireCodec`), which the hot paths use instead of rclpy's
    message objects."""

    wire: WireCodec = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "wire", WireCodec(self.msg_type))


GAP = SampleTopic("gap", GapMeasurement, DATA_QOS, "plant", "measured gap of each sensor, m")
COIL_CURRENT = SampleTopic("coil_current", CoilCurrent, DATA_QOS, "plant", "coil currents, A")
PLANT_STATE = SampleTopic("plant_state", PlantState, DATA_QOS, "plant", "full model state (simulation only)")
PLANT_EVENTS = Topic("plant_events", PlantEvent, EVENT_QOS, "plant",
                     "contact, drop, peer timeout, second plant, behind schedule, ...")
CLOCK = SampleTopic("/clock", Clock, DEFAULT_QOS, "plant", "simulation time")
DIAGNOSTICS = Topic("/diagnostics", DiagnosticArray, DEFAULT_QOS, "plant", "realtime schedule health, about 1 Hz")
RIG_CLAIM = Topic("rig_claim", RigClaim, CLAIM_QOS, "plant", "which plant owns the rig on this domain")
COIL_COMMAND = SampleTopic("coil_command", CoilCommand, DATA_QOS, "controller", "coil current or voltage command")
CONTROLLER_STATUS = SampleTopic("controller_status", ControllerStatus, DATA_QOS, "controller",
                          "running law, saturation and command of each sample")
FORCE = SampleTopic("force", ExternalForce, DATA_QOS, "experiment", "voice-coil forcing of each sample, N")
EXPERIMENT_INFO = Topic("experiment/info", String, INFO_QOS, "experiment", "JSON record of a goal's start and end")
EXPERIMENT_SWEEP_STEP = Topic("experiment/sweep_step", String, INFO_QOS, "experiment",
                              "JSON record of each settled step of a sweep")

#: Every topic of the graph, in the order the README lists them.
TOPICS: tuple[Topic, ...] = (GAP, COIL_CURRENT, PLANT_STATE, PLANT_EVENTS, CLOCK, DIAGNOSTICS, RIG_CLAIM,
                             COIL_COMMAND, CONTROLLER_STATUS, FORCE, EXPERIMENT_INFO, EXPERIMENT_SWEEP_STEP)
#: What a recorder subscribes at start, in this order; it may discover more.
RECORDED_TOPICS: tuple[Topic, ...] = (GAP, COIL_CURRENT, COIL_COMMAND, FORCE, PLANT_STATE, PLANT_EVENTS,
                                      CONTROLLER_STATUS, CLOCK, EXPERIMENT_INFO, EXPERIMENT_SWEEP_STEP)
#: Types whose messages carry ``header`` then ``sample_index`` and are published once per sample
#: (what :func:`maglev_plant.wire_index.sample_index_of` reads; plant events carry a sample index
#: too, but are not one per sample).
PER_SAMPLE_TYPES: frozenset[str] = frozenset(
    t.msgtype for t in TOPICS
    if isinstance(t, SampleTopic) and list(fields_of(t.msg_type))[:2] == ["header", "sample_index"]
)


class Unpublished:
    """Publishes per-sample messages and counts those DDS would not take, instead of dying on them.

    A reliable writer whose history is full of samples a slow reader has not acknowledged blocks in
    ``write`` for its ``max_blocking_time`` and then fails: rclpy raises ``RCLError`` ("cannot
    publish data"; seen from a realtime plant far behind at 20 kHz). That message is lost for the
    slow reader, as it would be from a best-effort writer; the node logs it (the first time, then
    every ``LOG_EVERY``) and reports :attr:`count` on its status. Lock-step recovers by itself:
    the plant re-sends a sample nobody answered.
    """

    LOG_EVERY = 1000

    def __init__(self, node: Node) -> None:
        self._logger = node.get_logger()
        self.count = 0
        self._listeners = local_delivery(node.context).listeners  # (live: a recorder may listen later)
        self._topic_of: dict[Any, str] = {}  # publisher -> resolved name (`topic_name` is a C call)

    def publish(self, pub: Any, data: bytes) -> bool:
        """Publish the serialized message ``data`` on ``pub``; False (counted, logged) if DDS refused it.
        Once DDS took it, listeners of this process get it too (:mod:`maglev_plant.local_delivery`).

        Straight to rclpy's C++ publisher (``pub.handle``): ``Publisher.publish`` spends about 2 us of
        Python per message on a context manager and two type checks, a third of what the write costs
        with no subscriber. The handle's guard only matters when another thread could destroy the
        publisher meanwhile: our nodes destroy theirs on the executor's thread, and a realtime plant,
        whose samples publish from its metronome's thread, stops that thread in ``on_exit``, which
        :func:`~maglev_plant.ros_spin.close_graph` calls on every node before it destroys any.
        """
        try:
            pub.handle.publish_raw(data)
        except _rclpy.RCLError as exc:
            self.count += 1
            if self.count == 1 or self.count % self.LOG_EVERY == 0:
                self._logger.warning(f"{self.count} message(s) not published on {pub.topic_name}: {exc} "
                                     "(a subscriber does not keep up)")
            return False
        if self._listeners:
            topic = self._topic_of.get(pub)
            if topic is None:
                topic = self._topic_of[pub] = pub.topic_name
            for listener in self._listeners.get(topic, ()):
                listener(data)
        return True


def publisher(node: Node, topic: Topic, qos: QoSProfile | None = None) -> Any:
    """``node``'s publisher of ``topic`` with the contract's QoS (or ``qos``). A per-sample topic's
    publisher is registered for in-process delivery (send on it through :class:`Unpublished`)."""
    pub: Any = node.create_publisher(topic.msg_type, topic.name, qos or topic.qos)
    if isinstance(topic, SampleTopic):
        local_delivery(node.context).add_publisher(pub.topic_name, (node.get_namespace(), node.get_name()))
    return pub


def subscription(node: Node, topic: Topic, callback: Callable[[Any], None], qos: QoSProfile | None = None,
                 *, raw: bool = False) -> Any:
    """``node``'s subscription to ``topic`` with the publisher's QoS (or ``qos``, e.g. a deeper queue);
    ``raw``: the callback gets the serialized CDR bytes (decode with ``topic.wire``)."""
    return node.create_subscription(topic.msg_type, topic.name, callback, qos or topic.qos, raw=raw)


def matching(node: Node, *endpoints: Any) -> str:
    """What DDS matched of ``endpoints`` (publishers and subscriptions of ``node``) against what the
    ROS graph knows of their peers, e.g. ``"gap: 1 subscriber (1 matched); coil_command: 0 publishers
    (0 matched)"``: no peer on the graph is a peer not started or on another domain; peers on the
    graph that DDS has not matched are a discovery or QoS problem, not a slow peer."""
    parts = []
    for ep in endpoints:
        name, prefix = ep.topic_name, node.get_namespace().rstrip("/") + "/"
        short = name[len(prefix):] if name.startswith(prefix) else name
        if hasattr(ep, "get_subscription_count"):
            known, matched, what = node.count_subscribers(name), ep.get_subscription_count(), "subscriber"
        else:
            known, matched, what = node.count_publishers(name), ep.get_publisher_count(), "publisher"
        parts.append(f"{short}: {known} {what}{'' if known == 1 else 's'} ({matched} matched)")
    return "; ".join(parts)


__all__ = [
    "CLAIM_QOS", "CLOCK", "COIL_COMMAND", "COIL_CURRENT", "CONTROLLER_STATUS", "DATA_QOS", "DEFAULT_QOS",
    "DIAGNOSTICS", "EVENT_QOS", "EXPERIMENT_INFO", "EXPERIMENT_SWEEP_STEP", "FORCE", "GAP", "INFO_QOS",
    "PER_SAMPLE_TYPES", "PLANT_EVENTS", "PLANT_STATE", "RECORDED_TOPICS", "RIG_CLAIM", "TOPICS", "SampleTopic",
    "Topic", "Unpublished", "matching", "publisher", "subscription",
]  # fmt: skip
