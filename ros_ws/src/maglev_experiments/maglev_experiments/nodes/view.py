"""``maglev view``'s node: every topic of the domain offered to Foxglove, each message's CDR
forwarded as it came, in plant time.

A thin adapter over :class:`~maglev_experiments.live.bridge.FoxgloveBridge`. Every topic found on
the domain (hidden ones aside) is advertised with its ros2msg schema; a topic is read only while
some client watches it (the bridge counts them on its server's thread and flags a change; a 20 Hz
timer of the node follows the flag on the executor's thread -- the EventsExecutor takes no guard
conditions), through a raw subscription: the bytes a publisher sent go to the clients as they are,
nothing is deserialized. Per-sample messages, plant events and ``/clock`` log at their own plant
stamp, as the recorder logs them; any other message at the latest plant time heard (wall time
before there is one). While anything is watched ``/clock`` is read too (the clients' time); with
nothing watched the node reads nothing, so an idle view costs the graph nothing. Subscriptions
are best-effort: a best-effort reader matches every publisher and never makes a reliable one wait
or resend; a view that falls behind loses messages, the rig never waits for it.

In the rig's own process (``maglev up --view``) a per-sample topic published there is taken from
its publisher (:mod:`maglev_plant.local_delivery`, as a composed recorder does) instead of through
DDS: the same bytes, inside the publishing call, for a fraction of a DDS delivery's cost. There the
server runs in a process of its own (``server_process``, :mod:`maglev_experiments.live.relay`): the
listener of such a topic is then a list's ``append``, and the per-message work of the server
takes its own process's GIL, not the rig's.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from maglev_experiments.bags.errors import UnknownTypeError
from maglev_experiments.bags.recorder import leading_stamp_ns
from maglev_experiments.bags.typestore import maglev_typestore, message_definition
from maglev_experiments.live import DEFAULT_HOST, DEFAULT_PORT, FLUSH_PERIOD_S, min_interval_ns
from maglev_experiments.live.bridge import FoxgloveBridge
from maglev_experiments.live.relay import RelayedBridge
from maglev_experiments.nodes.recorder import PLANT_STAMPED_TYPES, is_hidden, message_class
from maglev_plant.local_delivery import local_delivery
from maglev_plant.steady_timer import steady_timer

CLOCK_TOPIC = "/clock"
CLOCK_MSGTYPE = "rosgraph_msgs/msg/Clock"
#: How often the node looks for new topics on the domain, s.
DISCOVERY_PERIOD_S = 0.5
#: How often the node looks whether the clients' subscriptions changed, s.
DEMAND_PERIOD_S = 0.05
#: A per-sample topic's subscription with matched publishers that heard nothing this long is made again, s.
SILENT_SUBSCRIPTION_S = 2.0
#: Messages a subscription queues while the node is busy (best effort: older ones are dropped).
VIEW_DEPTH = 1000


def view_qos() -> QoSProfile:
    """Best-effort, volatile, keep-last :data:`VIEW_DEPTH`: compatible with every publisher."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=VIEW_DEPTH,
                      reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)


class ViewNode(Node):
    """The node of ``maglev view``: a Foxglove server on ``host:port`` fed from this domain."""

    def __init__(self, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, context: Context | None = None,
                 node_name: str = "maglev_view", discovery_period_s: float = DISCOVERY_PERIOD_S,
                 max_rate_hz: float = 0.0, server_process: bool = False) -> None:
        """``max_rate_hz``: forward at most this many messages a second of plant time per topic (the
        first of each interval); 0: every message (the default: nothing is thinned unless asked).
        ``server_process``: serve from a process of its own (:mod:`maglev_experiments.live.relay`):
        what a view in the rig's process does, so that the server's work takes no GIL from the rig."""
        min_interval_ns(max_rate_hz)
        super().__init__(node_name, context=context)
        self._store = maglev_typestore()
        self._subscriptions_by_topic: dict[str, Any] = {}  # topic -> DDS subscription or local listener
        self._send_clock: Callable[[bytes], None] | None = None
        self._clock_ns: int | None = None
        #: DDS-read per-sample topics: (subscription, [messages heard], count at the last check)
        self._dds_heard: dict[str, tuple[Any, list[int], int]] = {}
        self._next_health_check = 0.0
        self._renewed: set[str] = set()
        self._local = local_delivery(self.context)
        #: Topics found but not offered, with the reason (a type without a definition here).
        self.skipped: dict[str, str] = {}
        self._demand_changed = threading.Event()
        self.bridge: FoxgloveBridge | RelayedBridge
        if server_process:
            # The batches are made and written on this node's executor, between the rig's callbacks:
            # a thread of the bridge took the GIL from the rig's thread from the other CPU, and could
            # be preempted there holding it (live/relay.py says what that cost).
            self.bridge = RelayedBridge(host=host, port=port, on_demand=self._demand_changed.set,
                                        max_rate_hz=max_rate_hz, flush_period_s=None)
            self._flush = steady_timer(self, FLUSH_PERIOD_S, self._on_flush_timer)
        else:
            self.bridge = FoxgloveBridge(host=host, port=port, on_demand=self._demand_changed.set,
                                         max_rate_hz=max_rate_hz)
        self._discovery = steady_timer(self, discovery_period_s, self._on_discovery_timer)
        self._demand = steady_timer(self, DEMAND_PERIOD_S, self._on_demand_timer)
        self.discover()

    def discover(self) -> list[str]:
        """Advertise the topics that appeared since the last look; returns their names."""
        new = []
        for topic, types in self.get_topic_names_and_types():
            if topic in self.bridge.advertised or topic in self.skipped or is_hidden(topic) or not types:
                continue
            msgtype = types[0]
            try:
                definition, _ = message_definition(self._store, msgtype)
                message_class(msgtype)
            except (UnknownTypeError, ImportError, AttributeError, ValueError) as exc:
                self.skipped[topic] = f"{msgtype}: {exc}"
                continue
            self.bridge.advertise(topic, msgtype, definition)
            new.append(topic)
        return new

    def _on_flush_timer(self) -> None:
        self.bridge.flush()

    def _on_discovery_timer(self) -> None:
        self.discover()

    def _on_demand_timer(self) -> None:
        if self._demand_changed.is_set():
            self._demand_changed.clear()
            self._follow_demand()
        now = time.monotonic()
        if now >= self._next_health_check:
            self._next_health_check = now + SILENT_SUBSCRIPTION_S
            self._renew_silent_subscriptions()

    def _renew_silent_subscriptions(self) -> None:
        """Make again a per-sample topic's DDS subscription that has matched publishers and has heard
        nothing for :data:`SILENT_SUBSCRIPTION_S`: twice in about seventy test runs here (loaded
        machine) such a subscription, made while the executor spun, never delivered, while ``/clock``'s,
        made in the same callback, did. A rig whose samples stop just gets its subscriptions renewed."""
        for topic, (sub, heard, last) in list(self._dds_heard.items()):
            if heard[0] == last and sub.get_publisher_count() > 0:
                if topic not in self._renewed:  # (once: a held lock-step rig is silent for good reason)
                    self.get_logger().info(f"{topic}: matched publishers but nothing heard for "
                                           f"{SILENT_SUBSCRIPTION_S:g} s; subscribing again")
                self._renewed.add(topic)
                self._stop_reading(topic)
                self._follow_demand()
            elif topic in self._dds_heard:
                self._dds_heard[topic] = (sub, heard, heard[0])

    def now_ns(self) -> int:
        """The log time of a message received now: the latest plant time, wall time before any."""
        return self._clock_ns if self._clock_ns is not None else time.time_ns()

    @property
    def watched(self) -> list[str]:
        """Topics read now (for some client; ``/clock`` whenever any is)."""
        return sorted(self._subscriptions_by_topic)

    def _follow_demand(self) -> None:
        wanted = self.bridge.wanted()
        self._send_clock = self.bridge.stamped_sender(CLOCK_TOPIC) if CLOCK_TOPIC in wanted else None
        reading = (wanted | {CLOCK_TOPIC}) if wanted else set()
        for topic in sorted(reading - self._subscriptions_by_topic.keys()):
            callback = self._on_clock if topic == CLOCK_TOPIC else self._forwarder(topic)
            if self._local.publishes_here(topic):
                with self._local.sample_lock:  # (a realtime plant's thread reads the listeners)
                    self._local.listen(topic, callback)
                self._subscriptions_by_topic[topic] = callback
            else:
                known = self.bridge.advertised.get(topic)
                msgtype = known.msgtype if known is not None else CLOCK_MSGTYPE  # (/clock, not found yet)
                heard = [0]

                def counted(data: bytes, callback: Any = callback, heard: list[int] = heard) -> None:
                    heard[0] += 1
                    callback(data)

                per_sample = msgtype in PLANT_STAMPED_TYPES
                sub = self.create_subscription(message_class(msgtype), topic, counted if per_sample else callback,
                                               view_qos(), raw=True)
                self._subscriptions_by_topic[topic] = sub
                if per_sample:
                    self._dds_heard[topic] = (sub, heard, -1)
        for topic in sorted(self._subscriptions_by_topic.keys() - reading):
            self._stop_reading(topic)

    def _stop_reading(self, topic: str) -> None:
        self._dds_heard.pop(topic, None)
        reader = self._subscriptions_by_topic.pop(topic)
        if callable(reader):
            with self._local.sample_lock:
                self._local.unlisten(topic, reader)
        else:
            self.destroy_subscription(reader)

    def _forwarder(self, topic: str) -> Any:
        """The callback of one topic: a plant stamp (per-sample data, events) is its exact log time,
        /clock or not; anything else logs at :meth:`now_ns`. Lean: in a rig's process it runs inside
        the publishing call of every sample (a relayed bridge's stamped sender is a list's append)."""
        if self.bridge.advertised[topic].msgtype in PLANT_STAMPED_TYPES:
            return self.bridge.stamped_sender(topic)
        send, now_ns = self.bridge.sender(topic), self.now_ns

        def unstamped(data: bytes) -> None:
            send(data, now_ns())

        return unstamped

    def _on_clock(self, data: bytes) -> None:
        self._clock_ns = t = leading_stamp_ns(data)
        self.bridge.set_time(t)
        if self._send_clock is not None:
            self._send_clock(data)

    def on_exit(self) -> None:
        """Stop reading and stop the server (idempotent): what ``ros_spin.close_graph`` calls on every
        node of a graph before it destroys them, so a view in a rig's process goes with the rig."""
        for topic in sorted(self._subscriptions_by_topic):
            self._stop_reading(topic)
        self.bridge.close()

    def close(self) -> None:
        """:meth:`on_exit`, then the node."""
        self.on_exit()
        self.destroy_node()
