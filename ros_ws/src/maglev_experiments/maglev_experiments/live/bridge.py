"""The Foxglove side of ``maglev view``: a WebSocket server (``foxglove-sdk``) that advertises ROS
topics as channels with their ros2msg schemas and forwards each message's CDR bytes untouched,
stamped in plant time. ROS-free: the view node (:mod:`maglev_experiments.nodes.view`) feeds it
from the graph, :mod:`.bag_source` from a bag.

Messages are sent in batches: :meth:`FoxgloveBridge.forward` only queues (a deque append, well
under a microsecond, in the publisher's call when the view shares the rig's process), and a thread
of the bridge hands the queue to the server every :data:`~maglev_experiments.live.FLUSH_PERIOD_S`
(and sleeps while nobody watches). Sent one by one as they came, each message woke the server's
writer thread: a lock-step graph watched from its own process ran at 0.67 of its unwatched rate
(bench_view). Batched, the ``Channel.log`` calls still hold the GIL for about 2 us a message, which
held such a graph to 0.84-0.90: a view in a rig's process serves from a process of its own (:mod:`.relay`), with this
bridge there.

Subscriptions follow the clients: :meth:`FoxgloveBridge.wanted` is the set of topics some client
subscribes to now, and ``on_demand`` is called (from the server's thread) whenever it changes, so
a source reads only what someone watches.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import foxglove
from foxglove import Channel, Context, Schema
from foxglove.websocket import Capability, ChannelView, Client, ServerListener

from maglev_experiments.bags.recorder import LEADING_STAMP
from maglev_experiments.live import DEFAULT_HOST, DEFAULT_PORT, FLUSH_PERIOD_S, check_port, min_interval_ns

__all__ = [
    "DEFAULT_HOST", "DEFAULT_PORT", "FLUSH_PERIOD_S", "MESSAGE_ENCODING", "SCHEMA_ENCODING", "TIME_INTERVAL_NS",
    "AdvertisedTopic", "FoxgloveBridge",
]

SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
#: Messages the server queues per client before it drops the oldest: a batch at full rate (5 topics
#: of a 9 kHz lock-step graph: 1,800 in 40 ms) must fit, with room for a client a little behind.
CLIENT_BACKLOG = 16384
#: Plant time goes to the clients at most once per this much wall time (ns): the app's clock and
#: playhead need no more than its frame rate, and a 10 kHz /clock sent on would double the traffic.
TIME_INTERVAL_NS = 10_000_000


@dataclass(frozen=True)
class AdvertisedTopic:
    """A topic offered to clients: name, ``pkg/msg/Name`` type, its channel's id (unique per bridge)."""

    topic: str
    msgtype: str
    channel_id: int


class _Listener(ServerListener):
    """The server's callbacks (its own thread): count each topic's subscribed clients."""

    def __init__(self, bridge: FoxgloveBridge) -> None:
        self.bridge = bridge

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        self.bridge._count(channel.topic, +1)

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        self.bridge._count(channel.topic, -1)


class FoxgloveBridge:
    """A Foxglove WebSocket server for ROS messages in CDR.

    Parameters
    ----------
    host, port : str, int
        Where to listen (port 0: any free port; :attr:`port` says which).
    name : str
        The server's name, shown by the app.
    on_demand : callable, optional
        ``on_demand()`` when the set of :meth:`wanted` topics changed (called on the server's thread:
        hand the work to your own, e.g. by triggering a guard condition).
    playback_time_range : (int, int), optional
        ``(start_ns, end_ns)`` of a recording being played (the app then shows a playback bar).
    max_rate_hz : float
        Forward at most this many messages a second of log time per topic (the first of each
        interval); 0: every message (the default: nothing is thinned unless asked).
    flush_period_s : float or None
        How often a thread of the bridge sends what is queued, s; None: no thread, the owner calls
        :meth:`flush` (:mod:`.relay`'s server process, which gets its messages in batches).
    """

    def __init__(self, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, name: str = "maglev",
                 on_demand: Callable[[], None] | None = None,
                 playback_time_range: tuple[int, int] | None = None, max_rate_hz: float = 0.0,
                 flush_period_s: float | None = FLUSH_PERIOD_S) -> None:
        check_port(port)
        self._min_interval_ns = min_interval_ns(max_rate_hz)
        self.host = host
        self._context = Context()  # this bridge's channels and server only (not the SDK's global context)
        self._channels: dict[str, Channel] = {}
        self._senders: dict[str, Callable[[bytes, int], None]] = {}
        self._advertised: dict[str, AdvertisedTopic] = {}
        self._subscribers: dict[str, int] = {}
        self._lock = threading.Lock()
        self._on_demand = on_demand
        self._time_sent_wall_ns = 0
        self.forwarded = 0
        self._queue: deque[tuple[Callable[[bytes, int, None], None], bytes, int]] = deque()
        self._closing = threading.Event()
        self._watched = threading.Event()  # set while some client subscribes to something
        self.server = foxglove.start_server(
            name=name, host=host, port=int(port), capabilities=[Capability.Time],
            supported_encodings=[MESSAGE_ENCODING], server_listener=_Listener(self), context=self._context,
            playback_time_range=playback_time_range, message_backlog_size=CLIENT_BACKLOG)
        self._flusher: threading.Thread | None = None
        if flush_period_s is not None:
            self._flusher = threading.Thread(target=self._flush_until_closed, args=(float(flush_period_s),),
                                             name="foxglove-flush", daemon=True)
            self._flusher.start()

    @property
    def port(self) -> int:
        """The port the server listens on."""
        return int(self.server.port)

    @property
    def advertised(self) -> Mapping[str, AdvertisedTopic]:
        """The topics offered so far, by name (a read-only view: the node asks for every topic it
        finds, twice a second, and copying the table each time was work for nothing)."""
        return MappingProxyType(self._advertised)

    def advertise(self, topic: str, msgtype: str, definition: str) -> AdvertisedTopic:
        """Offer ``topic`` of ``msgtype`` (``pkg/msg/Name``) with its ros2msg ``definition`` (the
        message's text followed by its dependencies, as rosbag2 embeds it); again: no-op."""
        known = self._advertised.get(topic)
        if known is not None:
            return known
        channel = Channel(topic, schema=Schema(name=msgtype, encoding=SCHEMA_ENCODING, data=definition.encode()),
                          message_encoding=MESSAGE_ENCODING, context=self._context)
        self._channels[topic] = channel
        self._advertised[topic] = AdvertisedTopic(topic, msgtype, channel.id())
        return self._advertised[topic]

    def wanted(self) -> set[str]:
        """Topics at least one client subscribes to now."""
        with self._lock:
            return {topic for topic, n in self._subscribers.items() if n > 0}

    def forward(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Queue one message's CDR bytes on ``topic`` (advertised) for its subscribed clients; sent
        within :data:`FLUSH_PERIOD_S`, in the order queued (thread-safe). While no client subscribes
        to anything the message is dropped: nobody would get it, and a queue nobody drains grows."""
        self.sender(topic)(data, log_time_ns)

    def sender(self, topic: str) -> Callable[[bytes, int], None]:
        """:meth:`forward` for one topic, as a function of ``(data, log_time_ns)``: what a source calls
        per message (in a rig's process, inside the publishing call), so it does no more than it must."""
        known = self._senders.get(topic)
        if known is not None:
            return known
        log = self._channels[topic].base.log  # (the SDK channel's own sender: Channel.log type-checks first)
        watched, append, interval = self._watched.is_set, self._queue.append, self._min_interval_ns
        if not interval:
            def send(data: bytes, log_time_ns: int) -> None:
                if watched():
                    append((log, data, log_time_ns))
        else:
            due = [0]

            def send(data: bytes, log_time_ns: int) -> None:  # the first message of each interval
                if log_time_ns >= due[0] or log_time_ns < due[0] - interval:  # (time went back: a new run)
                    due[0] = log_time_ns + interval
                    if watched():
                        append((log, data, log_time_ns))

        self._senders[topic] = send
        return send

    def stamped_sender(self, topic: str) -> Callable[[bytes], None]:
        """:meth:`sender` for a topic whose messages start with their plant stamp (``header.stamp``,
        ``/clock``'s ``clock``): a function of ``data`` alone, logged at that stamp."""
        send, unpack = self.sender(topic), LEADING_STAMP.unpack_from

        def send_stamped(data: bytes) -> None:
            sec, nanosec = unpack(data, 4)
            send(data, sec * 1_000_000_000 + nanosec)

        return send_stamped

    def flush(self) -> int:
        """Send what is queued now (messages, and the times between them); how many messages that was."""
        queue, sent, tick = self._queue, 0, self._broadcast_time
        while queue:
            log, data, log_time_ns = queue.popleft()
            log(data, log_time_ns, None)
            sent += log != tick  # (bound methods: equal, never identical)
        self.forwarded += sent
        return sent

    def _flush_until_closed(self, period_s: float) -> None:
        # Asleep while nobody watches (a thread that wakes takes the GIL from a rig in this process)
        while not self._closing.is_set():
            self._watched.wait()
            if not self._closing.wait(period_s):
                self.flush()

    def set_time(self, time_ns: int, *, wall_ns: int | None = None, force: bool = False) -> bool:
        """Tell the clients the plant time ``time_ns``, at most once per :data:`TIME_INTERVAL_NS` of wall
        time (``wall_ns``: now, monotonic) unless ``force``; True if it was sent."""
        now = time.monotonic_ns() if wall_ns is None else wall_ns
        if not force and now - self._time_sent_wall_ns < TIME_INTERVAL_NS:
            return False
        self._time_sent_wall_ns = now
        if self._watched.is_set():  # in the queue: the clients' clock never runs ahead of their data
            self._queue.append((self._broadcast_time, b"", int(time_ns)))
        else:
            self.server.broadcast_time(int(time_ns))
        return True

    def _broadcast_time(self, _data: bytes, time_ns: int, _sink: None) -> None:
        self.server.broadcast_time(time_ns)

    def close(self) -> None:
        """Send what is queued, then stop the server (clients are disconnected); again: no-op."""
        if self._closing.is_set():
            return
        self._closing.set()
        self._watched.set()  # (wakes a flusher asleep on it)
        if self._flusher is not None:
            self._flusher.join()
        self.flush()
        for channel in self._channels.values():
            channel.close()
        self.server.stop()

    def __enter__(self) -> FoxgloveBridge:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _count(self, topic: str, step: int) -> None:
        with self._lock:
            before = self._subscribers.get(topic, 0) > 0
            self._subscribers[topic] = max(0, self._subscribers.get(topic, 0) + step)
            changed = before != (self._subscribers[topic] > 0)
            if any(n > 0 for n in self._subscribers.values()):
                self._watched.set()
            else:
                self._watched.clear()
        if changed and self._on_demand is not None:
            self._on_demand()
