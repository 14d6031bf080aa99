"""The bag player: republish a bag's serialized messages onto the domain at recorded speed (times ``rate``).

A thin adapter over :class:`~maglev_experiments.bags.playback.BagPlayback` (messages in log-time
order, ``/clock`` included) and :func:`~maglev_experiments.bags.pacing.play_paced` (each sent when
due): one publisher per topic with the QoS its recorded publishers offered, each message
published as the raw CDR bytes it was recorded as (``Publisher.publish(bytes)``), nothing
deserialized. The player only publishes, so it never spins an executor; it waits for each due
time on a ``threading.Event``, which a stop request (Ctrl-C, SIGTERM) sets, so it stops within
one wait. Its own clock is the steady wall clock (playing a bag is what makes the sim time).
"""

from __future__ import annotations

import threading
import time
from typing import Any

from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosReliability

from maglev_experiments.bags.pacing import PlayOptions, PlayReport, play_paced
from maglev_experiments.bags.playback import BagPlayback, PlaybackMessage
from maglev_experiments.nodes.recorder import message_class

#: How long the end of a playback waits for reliable subscribers to acknowledge the last messages, s.
ACK_WAIT_S = 1.0
#: How often the wait for subscribers looks at the graph again, s.
MATCH_POLL_S = 0.01


def rclpy_qos(qos: Qos) -> QoSProfile:
    """The rclpy profile of a playback QoS (:func:`~maglev_experiments.bags.playback.playback_qos`)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliability == QosReliability.RELIABLE
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if qos.durability == QosDurability.TRANSIENT_LOCAL
        else DurabilityPolicy.VOLATILE,
    )


class BagPlayer(Node):
    """Publishers for ``playback``'s topics; :meth:`play` sends its messages when due."""

    def __init__(self, playback: BagPlayback, *, node_name: str = "maglev_player", **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.playback = playback
        self.publishers_by_topic: dict[str, Any] = {
            name: self.create_publisher(message_class(t.msgtype), name, rclpy_qos(t.qos))
            for name, t in playback.topics.items()
        }

    def wait_for_subscribers(self, count: int, timeout_s: float, stop: threading.Event) -> bool:
        """Until every publisher sees ``count`` subscribers (True), ``timeout_s`` passes or ``stop`` is set."""
        deadline = time.monotonic() + timeout_s
        while not all(p.get_subscription_count() >= count for p in self.publishers_by_topic.values()):
            if time.monotonic() >= deadline or stop.wait(MATCH_POLL_S):
                return False
        return True

    def play(self, options: PlayOptions, stop: threading.Event) -> PlayReport:
        """Publish every message at its due time (once, or until ``stop`` with ``loop``)."""
        report = PlayReport(str(self.playback.path), options.rate)
        if options.wait_for_subscribers:
            report.subscribers_matched = self.wait_for_subscribers(
                options.wait_for_subscribers, options.wait_timeout_s, stop)
        play_paced(self.playback, options, stop, self._publish, report)
        if not report.stopped:
            self.wait_for_acks()
        return report

    def _publish(self, msg: PlaybackMessage) -> bool:
        try:
            self.publishers_by_topic[msg.topic].publish(msg.data)  # (bytes: published as the serialized message)
        except _rclpy.RCLError:  # a reliable writer whose history a slow reader filled
            return False
        return True

    def wait_for_acks(self) -> None:
        """Let reliable subscribers take the last messages before the writers go (bounded)."""
        deadline = time.monotonic() + ACK_WAIT_S
        for pub in self.publishers_by_topic.values():
            left = deadline - time.monotonic()
            if left <= 0:
                return
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))


def play_bag(playback: BagPlayback, options: PlayOptions, *, context: Context, stop: threading.Event) -> PlayReport:
    """Play ``playback`` from a node of ``context`` (initialised), destroyed afterwards."""
    player = BagPlayer(playback, context=context)
    try:
        return player.play(options, stop)
    finally:
        player.destroy_node()


__all__ = ["BagPlayer", "PlayOptions", "PlayReport", "play_bag", "rclpy_qos"]
