"""The rig claim on the graph: the ``rig_claim`` topic, and a watcher any node can hold.

The ROS side of :mod:`maglev_plant.rig_claim`: a plant publishes its claim (transient-local, so a
late joiner hears it at once, and again every ``CLAIM_PERIOD_S``); any node that watches the topic
learns within one period of discovery when two plants claim the same rig (domain + namespace).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from maglev_interfaces.msg import RigClaim
from rclpy.node import Node

from maglev_plant.graph_contract import RIG_CLAIM, publisher, subscription
from maglev_plant.rig_claim import CLAIM_PERIOD_S, Claim, ClaimBook, keeps_rig
from maglev_plant.stamps import time_of_ns
from maglev_plant.steady_timer import steady_timer

ConflictFn = Callable[[Claim, Claim], None]  # (keeper, intruder)


def claim_msg(claim: Claim, stamp_ns: int) -> RigClaim:
    msg = RigClaim()
    msg.header.stamp = time_of_ns(stamp_ns)
    msg.rig_id, msg.started_ns, msg.node, msg.pid = claim.rig_id, claim.started_ns, claim.node, claim.pid
    msg.model, msg.mode, msg.rate_hz, msg.lease_s = claim.model, claim.mode, claim.rate_hz, claim.lease_s
    return msg


def claim_of(msg: RigClaim) -> Claim:
    return Claim(msg.rig_id, msg.started_ns, msg.node, msg.pid, msg.model, msg.mode, msg.rate_hz, msg.lease_s)


class ClaimWatcher:
    """Hears ``rig_claim`` on ``node``; ``on_conflict(keeper, intruder)`` once per intruder.

    With ``own`` given the watcher also holds that claim (publishes it now and every period):
    that is what a plant does.
    """

    def __init__(self, node: Node, on_conflict: ConflictFn, own: Claim | None = None) -> None:
        self.node = node
        self.own = own
        self.book = ClaimBook()
        self.on_conflict = on_conflict
        self.reported: set[str] = set()
        self._pub = publisher(node, RIG_CLAIM) if own is not None else None
        subscription(node, RIG_CLAIM, self._on_claim)
        steady_timer(node, CLAIM_PERIOD_S, self._tick)
        self._tick()

    def _tick(self) -> None:
        if self._pub is not None and self.own is not None:
            self._pub.publish(claim_msg(self.own, time.time_ns()))
            self.book.heard(self.own, time.monotonic())
        self._check()

    def _on_claim(self, msg: RigClaim) -> None:
        self.book.heard(claim_of(msg), time.monotonic())
        self._check()

    def _check(self) -> None:
        live = self.book.live(time.monotonic())
        if len(live) < 2:
            return
        keeper = live[0]
        for intruder in live[1:]:
            if intruder.rig_id not in self.reported:
                self.reported.add(intruder.rig_id)
                self.on_conflict(keeper, intruder)

    def live_claims(self) -> list[Claim]:
        return self.book.live(time.monotonic())

    @property
    def conflict(self) -> bool:
        """Two plants hold live claims now."""
        return len(self.live_claims()) >= 2


__all__ = ["ClaimWatcher", "claim_msg", "claim_of", "keeps_rig"]
