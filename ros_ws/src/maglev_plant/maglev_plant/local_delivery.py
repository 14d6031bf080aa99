"""In-process delivery of per-sample messages: a listener in the publishing process (a recorder
composed into the rig's process) gets each serialized message inside the publishing call.

Why: rclpy has no intra-process path of its own. A subscriber in the publisher's process receives
through DDS and the executor like any other, about 9 us a message here against well under 1 us for a
call, and a recorder takes every per-sample topic (7 messages a sample): through DDS it cost the
in-process graph more than the graph itself (bench_recording). rclcpp's intra-process
communication hands a composed rosbag2 recorder its messages the same way.

What is delivered: what a node sent through :class:`~maglev_plant.graph_contract.Unpublished` (every
per-sample topic of the graph) once DDS accepted it, the same bytes every DDS subscriber gets. Other
topics (events, diagnostics, experiment records) travel by DDS only. One :class:`LocalDelivery` per
rclpy context, made on first use; this module imports no rclpy.
"""

from __future__ import annotations

import threading
import weakref
from collections import deque
from collections.abc import Callable

#: A listener: called with the serialized CDR bytes of each message, in the publishing call.
Listener = Callable[[bytes], None]
#: Local messages a :class:`Echoes` keeps at most (an echo never comes back for a message published
#: before its DDS subscription matched: those age out).
ECHOES_KEPT = 4096


class LocalDelivery:
    """Who publishes what in this process, and who listens.

    ``publishers``: resolved topic name -> ``(namespace, node name)`` of every node of this context
    that publishes it through :class:`~maglev_plant.graph_contract.Unpublished`.
    ``listeners``: resolved topic name -> callbacks (read on every publish: an empty dict costs nothing).
    ``watchers``: called with the topic each time a publisher is added (before it publishes anything).
    ``sample_lock``: held while a realtime plant of this process computes a sample, on its
    metronome's thread (:mod:`maglev_plant.metronome`), with every listener called inside that
    sample; an executor callback that hands a sample something in more than one step (a
    controller's law switch) takes it too. Reentrant: a sample's listener may change a parameter.
    """

    def __init__(self) -> None:
        self.publishers: dict[str, set[tuple[str, str]]] = {}
        self.listeners: dict[str, list[Listener]] = {}
        self.watchers: list[Callable[[str], None]] = []
        self.sample_lock = threading.RLock()

    def add_publisher(self, topic: str, node: tuple[str, str]) -> None:
        """``node`` (namespace, name) publishes ``topic`` through here from now on."""
        self.publishers.setdefault(topic, set()).add(node)
        for watcher in list(self.watchers):
            watcher(topic)

    def publishes_here(self, topic: str) -> bool:
        """Whether a node of this process publishes ``topic`` through here."""
        return bool(self.publishers.get(topic))

    def listen(self, topic: str, listener: Listener) -> None:
        """Call ``listener`` with every message a node of this process publishes on ``topic``."""
        self.listeners.setdefault(topic, []).append(listener)

    def unlisten(self, topic: str, listener: Listener) -> None:
        """Stop calling ``listener`` (no error if it was not listening)."""
        fns = self.listeners.get(topic, [])
        if listener in fns:
            fns.remove(listener)
        if not fns:
            self.listeners.pop(topic, None)


_BY_CONTEXT: weakref.WeakKeyDictionary[object, LocalDelivery] = weakref.WeakKeyDictionary()


def local_delivery(context: object) -> LocalDelivery:
    """The :class:`LocalDelivery` of an rclpy ``context`` (made on first use, dropped with the context)."""
    found = _BY_CONTEXT.get(context)
    if found is None:
        found = _BY_CONTEXT[context] = LocalDelivery()
    return found


class Echoes:
    """Messages delivered locally that a DDS subscription of the same listener will receive again.

    A listener that also subscribes a topic through DDS (another process publishes it too) notes
    each local message with :meth:`sent`; its DDS callback asks :meth:`is_echo` and drops the echoes.
    Echoes come back in publishing order; a local message published before the subscription matched
    never comes back, so a match also drops every older entry.
    """

    def __init__(self, kept: int = ECHOES_KEPT) -> None:
        self._pending: deque[bytes] = deque(maxlen=kept)
        self.dropped = 0  # echoes recognised so far

    def sent(self, data: bytes) -> None:
        """A local message was delivered."""
        self._pending.append(bytes(data))

    def is_echo(self, data: bytes) -> bool:
        """Whether ``data`` (from DDS) is a local message delivered already (then forgotten)."""
        try:
            position = self._pending.index(bytes(data))
        except ValueError:
            return False
        for _ in range(position + 1):
            self._pending.popleft()
        self.dropped += 1
        return True
