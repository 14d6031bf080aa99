"""Who holds the rig: the plant's claim on its topics (ROS-free).

Two plants on one domain and namespace answer on the same topics and mix their samples, so each
plant holds a *claim*: it publishes a :class:`Claim` when it starts and every
:data:`CLAIM_PERIOD_S` (transient-local, so a node that starts later hears it as soon as discovery
matches it). A claim not heard for :data:`LEASE_S` is stale: its plant stopped or died (a killed
plant stays listed by discovery, but it cannot send). :class:`ClaimBook` keeps the live claims a
node has heard and says when there are two; :func:`keeps_rig` decides which plant keeps the rig
(the earlier start; the id breaks a tie), so the later one refuses and both agree without talking.
"""

from __future__ import annotations

import os
import secrets
import time
from dataclasses import dataclass

#: A plant re-publishes its claim this often, s.
CLAIM_PERIOD_S = 0.25
#: A claim not heard for this long is stale, s (several periods: a loaded machine delays some).
LEASE_S = 1.5


@dataclass(frozen=True)
class Claim:
    """One plant's claim: ``rig_id`` (random hex per start), ``started_ns`` (wall clock, ns since
    the epoch), who (``node``, ``pid``) and what (``model``, ``mode``, ``rate_hz``)."""

    rig_id: str
    started_ns: int
    node: str
    pid: int
    model: str = ""
    mode: str = ""
    rate_hz: float = 0.0
    lease_s: float = LEASE_S

    @classmethod
    def new(cls, node: str, model: str, mode: str, rate_hz: float) -> Claim:
        """A fresh claim for this process."""
        return cls(secrets.token_hex(8), time.time_ns(), node, os.getpid(), model, mode, float(rate_hz))

    def describe(self) -> str:
        return f"{self.node} (pid {self.pid}, {self.model} {self.mode} at {self.rate_hz:g} Hz, claim {self.rig_id})"


def keeps_rig(a: Claim, b: Claim) -> Claim:
    """Of two claims, the one that keeps the rig: the earlier start (the smaller id on a tie)."""
    return min(a, b, key=lambda c: (c.started_ns, c.rig_id))


class ClaimBook:
    """The live claims one node has heard (monotonic receive times, s)."""

    def __init__(self, lease_s: float = LEASE_S) -> None:
        self.lease_s = lease_s
        self._heard: dict[str, tuple[Claim, float]] = {}

    def heard(self, claim: Claim, now_s: float) -> bool:
        """Note ``claim`` heard at ``now_s``; True when it is a claim not live before."""
        new = claim.rig_id not in self._heard or self._stale(claim.rig_id, now_s)
        self._heard[claim.rig_id] = (claim, now_s)
        return new

    def _stale(self, rig_id: str, now_s: float) -> bool:
        claim, at = self._heard[rig_id]
        return now_s - at > max(self.lease_s, claim.lease_s)

    def live(self, now_s: float) -> list[Claim]:
        """Claims heard within their lease, earliest start first."""
        for rig_id in [r for r in self._heard if self._stale(r, now_s)]:
            del self._heard[rig_id]
        return sorted((c for c, _ in self._heard.values()), key=lambda c: (c.started_ns, c.rig_id))

    def conflict(self, now_s: float) -> tuple[Claim, Claim] | None:
        """(keeper, intruder) when two or more plants hold live claims, else None."""
        live = self.live(now_s)
        return (live[0], live[1]) if len(live) >= 2 else None
