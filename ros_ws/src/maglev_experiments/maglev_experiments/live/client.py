"""A minimal client of the Foxglove WebSocket protocol (``foxglove.sdk.v1``), for scripts, the
tests and the benchmark of ``maglev view`` (the Foxglove app is the client a user runs).

Speaks what the Foxglove app speaks to a server (the SDK's server names the protocol
``foxglove.sdk.v1``; it is the ``foxglove.websocket.v1`` message set): reads ``serverInfo`` and ``advertise``, sends
``subscribe`` and ``unsubscribe``, and splits the binary frames into message data (opcode 1: subscription id, log
time, payload) and time (opcode 2).
"""

from __future__ import annotations

import contextlib
import json
import struct
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect
from websockets.typing import Subprotocol

SUBPROTOCOL = "foxglove.sdk.v1"
_MESSAGE_DATA = struct.Struct("<BIQ")
_TIME = struct.Struct("<BQ")


@dataclass
class FoxgloveClient:
    """``with FoxgloveClient.open(port) as c: c.subscribe("/gap"); c.messages(...)``."""

    ws: ClientConnection
    server_info: dict[str, Any] = field(default_factory=dict)
    channels: dict[str, dict[str, Any]] = field(default_factory=dict)  # by topic
    received: list[tuple[str, int, bytes]] = field(default_factory=list)  # (topic, log_time_ns, payload)
    times_ns: list[int] = field(default_factory=list)
    _subscriptions: dict[int, str] = field(default_factory=dict)  # every id given, by id (ids are not reused)
    _active: set[int] = field(default_factory=set)  # the ids subscribed now
    closed: bool = False  # the server closed the connection

    @classmethod
    @contextlib.contextmanager
    def open(cls, port: int, host: str = "127.0.0.1", *, timeout_s: float = 10.0,
             retry_s: float = 0.0) -> Iterator[FoxgloveClient]:
        """Connect (``retry_s``: go on trying a refused connection that long: a server still starting)."""
        deadline = time.monotonic() + retry_s
        with contextlib.ExitStack() as stack:
            while True:
                try:
                    ws = stack.enter_context(connect(
                        f"ws://{host}:{port}", subprotocols=[Subprotocol(SUBPROTOCOL)], open_timeout=timeout_s,
                        close_timeout=1.0))  # (a server that went away sends no close frame)
                    break
                except ConnectionRefusedError:
                    if time.monotonic() >= deadline:
                        raise
                    time.sleep(0.05)
            assert ws.subprotocol == SUBPROTOCOL
            yield cls(ws)

    def pump(self, timeout_s: float) -> bool:
        """Handle one frame if one comes within ``timeout_s``; False if none came (or the server has
        gone: :attr:`closed`)."""
        if self.closed:
            return False
        try:
            frame = self.ws.recv(timeout=timeout_s)
        except TimeoutError:
            return False
        except ConnectionClosed:
            self.closed = True
            return False
        if isinstance(frame, str):
            op = json.loads(frame)
            if op["op"] == "serverInfo":
                self.server_info = op
            elif op["op"] == "advertise":
                self.channels.update({c["topic"]: c for c in op["channels"]})
            elif op["op"] == "unadvertise":
                self.channels = {t: c for t, c in self.channels.items() if c["id"] not in op["channelIds"]}
        elif frame[0] == 1:
            _, sub, log_time = _MESSAGE_DATA.unpack_from(frame)
            # (a message of a subscription just ended may still come: the server sent it before it knew)
            self.received.append((self._subscriptions[sub], log_time, bytes(frame[_MESSAGE_DATA.size:])))
        elif frame[0] == 2:
            self.times_ns.append(_TIME.unpack_from(frame)[1])
        return True

    def wait_for(self, predicate: Any, timeout_s: float = 30.0) -> bool:
        """Pump frames until ``predicate(self)`` holds (True) or ``timeout_s`` passed (False)."""
        deadline = time.monotonic() + timeout_s
        while not predicate(self):
            left = deadline - time.monotonic()
            if left <= 0 or self.closed:
                return False
            self.pump(min(left, 0.5))
        return True

    def subscribe(self, *topics: str) -> None:
        subs = []
        for topic in topics:
            sub = len(self._subscriptions) + 1
            self._subscriptions[sub] = topic
            self._active.add(sub)
            subs.append({"id": sub, "channelId": self.channels[topic]["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def unsubscribe(self, *topics: str) -> None:
        """End this client's subscriptions of ``topics`` (all of them when none is named)."""
        ended = sorted(s for s in self._active if not topics or self._subscriptions[s] in topics)
        self._active.difference_update(ended)
        self.ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": ended}))

    @property
    def subscribed(self) -> list[str]:
        """Topics subscribed now."""
        return sorted({self._subscriptions[s] for s in self._active})

    def of(self, topic: str) -> list[tuple[int, bytes]]:
        """``(log_time_ns, payload)`` received on ``topic``."""
        return [(t, data) for name, t, data in self.received if name == topic]
