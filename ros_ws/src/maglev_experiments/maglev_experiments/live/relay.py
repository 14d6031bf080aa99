"""A Foxglove server in a process of its own, fed through a pipe: what a view in the rig's process
(``maglev up --view``) serves from.

Why: the SDK's ``Channel.log`` holds the GIL for about 2 us a message; called in the rig's process
it took a lock-step graph watched at full rate down to 0.84-0.90 of its speed. Here a message
costs the rig's process one C call inside the publishing call (the listener is a list's own
``append``) and, once a batch, a share of a join and of a pipe write. The server's process, with a
GIL of its own and on the CPUs its parent ran on when it started it, does the per-message work:
read the stamp, thin (``max_rate_hz``), log. It ends when its parent closes the pipe, and with its
parent.

Who makes and writes the batches: whoever calls :meth:`RelayedBridge.flush`, the view node's
executor between the rig's callbacks (``flush_period_s=None``), or else a thread of the bridge.
No thread writes the pipe on its own: a thread of the rig's process that wakes on the other CPU
takes the GIL from the rig's thread and can be preempted there holding it, which cost more than
its work (bench_view, a client on the layout's 5 topics at full rate: the graph kept 0.77-0.81 of
its speed with a flusher and a writer thread, 0.83-0.85 with the writer alone, 0.93-0.94 with
neither). So the pipe does not block: what it cannot take waits for the next flush, and past
:data:`BATCHES_KEPT` batches waiting the oldest goes.

:class:`RelayedBridge` has :class:`~maglev_experiments.live.bridge.FoxgloveBridge`'s interface;
``python -m maglev_experiments.live.relay`` is the server's side (not a command for users).
Frames on the pipe: a header (kind, channel, count, payload bytes) then the payload; see ``_Kind``.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import json
import os
import select
import signal
import struct
import subprocess
import sys
import threading
import time
from array import array
from collections import deque
from collections.abc import Callable, Mapping
from enum import IntEnum
from types import MappingProxyType
from typing import IO, Any

from maglev_experiments.live import DEFAULT_HOST, DEFAULT_PORT, FLUSH_PERIOD_S, check_port, min_interval_ns

__all__ = ["START_TIMEOUT_S", "RelayedBridge", "main"]

#: How long the server's process may take to start and bind, s (a cold start here: about 0.5 s).
START_TIMEOUT_S = 60.0
#: How long :meth:`RelayedBridge.close` waits for the server's process to end before it kills it, s.
STOP_TIMEOUT_S = 10.0
#: Messages of one topic relayed per batch at most (older ones are dropped: a server behind by
#: more than this is a stalled one); the server's client backlog holds one such batch.
BATCH_LIMIT = 16384
#: Batches waiting for the pipe at most (a second's worth): a server's process that does not read
#: (stopped, starved) costs the rig's process this much memory, not more; older batches go first.
BATCHES_KEPT = 25
#: The pipe's buffer, bytes: a batch at full rate (about 100 kB) in one write, not one per 64 KiB.
PIPE_BYTES = 1 << 20
_HEADER = struct.Struct("<BHII")  # kind, channel index, message count, payload bytes
_U64 = struct.Struct("<Q")


class _Kind(IntEnum):
    ADVERTISE = 1  # payload: JSON {topic, msgtype, definition}; channel: the index the parent gave it
    STAMPED = 2  # payload: count u32 lengths, then the messages; each logged at its leading stamp
    TIMED = 3  # payload: count u32 lengths, count u64 log times (ns), then the messages
    END = 4  # end of a batch: send it; payload: the plant time (u64 ns) to tell the clients, if any


class RelayedBridge:
    """:class:`~maglev_experiments.live.bridge.FoxgloveBridge` served by a process of its own.

    Parameters as the bridge's (``playback_time_range`` aside; ``flush_period_s=None``: the owner
    calls :meth:`flush`, on the thread that runs the rig); ``start_timeout_s``: how long the
    server's process may take to bind (RuntimeError with its reason if it cannot, as the bridge
    raises). :meth:`stamped_sender` is the cheap path: a list's ``append``, called with each
    message's bytes. :attr:`forwarded` counts what was relayed, and once closed what the server sent.
    """

    def __init__(self, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, name: str = "maglev",
                 on_demand: Callable[[], None] | None = None, max_rate_hz: float = 0.0,
                 flush_period_s: float | None = FLUSH_PERIOD_S, start_timeout_s: float = START_TIMEOUT_S) -> None:
        check_port(port)
        min_interval_ns(max_rate_hz)  # (checked here: the server's process would only say it on stderr)
        self.host = host
        self._on_demand = on_demand
        self._advertised: dict[str, Any] = {}
        self._senders: dict[str, Callable[[bytes, int], None]] = {}  # (forward is called per message)
        self._stamped: list[list[bytes]] = []  # by channel index: what stamped_sender appended
        self._timed: deque[tuple[int, bytes, int]] = deque(maxlen=BATCH_LIMIT)
        self._time_ns: int | None = None
        self._wanted: frozenset[str] = frozenset()
        self._watched = threading.Event()
        self._closing = threading.Event()
        # Written, not yet taken by the pipe: (frames, messages; 0: an advertisement, never dropped).
        # The first may be partly written; at most BATCHES_KEPT batches.
        self._batches: deque[tuple[bytes | memoryview, int]] = deque()
        self._head_started = False  # the first of _batches is partly written (it cannot be dropped)
        self._writing = threading.Lock()  # (flush and advertise may come from two threads)
        self._broken = False
        self.forwarded = 0
        #: Messages dropped because the server's process did not read them in time.
        self.dropped = 0
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "maglev_experiments.live.relay", "--host", host, "--port", str(int(port)),
             "--name", name, "--max-rate-hz", repr(float(max_rate_hz))],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, close_fds=True)
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._pipe: IO[bytes] = self._proc.stdin
        self._fd = self._pipe.fileno()
        with contextlib.suppress(OSError, AttributeError):  # (Linux; pipe-max-size caps it)
            fcntl.fcntl(self._fd, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        os.set_blocking(self._fd, False)  # a server's process that stops reading never blocks the rig
        self._replies: IO[bytes] = self._proc.stdout
        ready = self._first_reply(start_timeout_s)
        if "port" not in ready:
            self._stop_process()
            raise RuntimeError(str(ready.get("error", ready)))
        self._port = int(ready["port"])
        self._reader = threading.Thread(target=self._read_replies, name="foxglove-relay-replies", daemon=True)
        self._reader.start()
        self._flusher: threading.Thread | None = None
        if flush_period_s is not None:
            self._flusher = threading.Thread(target=self._flush_until_closed, args=(float(flush_period_s),),
                                             name="foxglove-flush", daemon=True)
            self._flusher.start()

    def _first_reply(self, timeout_s: float) -> dict[str, Any]:
        got: list[bytes] = []
        reading = threading.Thread(target=lambda: got.append(self._replies.readline()), daemon=True)
        reading.start()
        reading.join(timeout_s)
        if not got or not got[0]:
            return {"error": f"the Foxglove server's process did not start within {timeout_s:g} s"
                             if not got else "the Foxglove server's process ended before it served"}
        return dict(json.loads(got[0]))

    @property
    def port(self) -> int:
        """The port the server listens on."""
        return self._port

    @property
    def advertised(self) -> Mapping[str, Any]:
        """The topics offered so far, by name (:class:`~maglev_experiments.live.bridge.AdvertisedTopic`)."""
        return MappingProxyType(self._advertised)

    def advertise(self, topic: str, msgtype: str, definition: str) -> Any:
        """Offer ``topic`` of ``msgtype`` with its ros2msg ``definition``; again: no-op."""
        from maglev_experiments.live.bridge import AdvertisedTopic

        known = self._advertised.get(topic)
        if known is not None:
            return known
        index = len(self._stamped)
        payload = json.dumps({"topic": topic, "msgtype": msgtype, "definition": definition}).encode()
        self._write(_HEADER.pack(_Kind.ADVERTISE, index, 0, len(payload)) + payload, 0)
        self._stamped.append([])
        self._advertised[topic] = AdvertisedTopic(topic, msgtype, index)
        return self._advertised[topic]

    def wanted(self) -> set[str]:
        """Topics at least one client subscribes to now (as the server last said)."""
        return set(self._wanted)

    def stamped_sender(self, topic: str) -> Callable[[bytes], None]:
        """A function of one message's bytes, for a topic whose messages start with their plant stamp
        (logged at it): the topic's pending list's own ``append``, no Python frame per message."""
        return self._stamped[self._advertised[topic].channel_id].append

    def sender(self, topic: str) -> Callable[[bytes, int], None]:
        """A function of ``(data, log_time_ns)`` for ``topic`` (messages that carry no plant stamp)."""
        known = self._senders.get(topic)
        if known is not None:
            return known
        index, append, watched = self._advertised[topic].channel_id, self._timed.append, self._watched.is_set

        def send(data: bytes, log_time_ns: int) -> None:
            if watched():
                append((index, data, log_time_ns))

        self._senders[topic] = send
        return send

    def forward(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Queue one message for its subscribed clients, logged at ``log_time_ns``."""
        self.sender(topic)(data, log_time_ns)

    def set_time(self, time_ns: int, *, wall_ns: int | None = None, force: bool = False) -> bool:
        """Tell the clients the plant time ``time_ns`` after the batch it came with (the latest, once a
        batch; once a second while nobody watches anything); True: it goes with the next batch."""
        self._time_ns = int(time_ns)
        return True

    def flush(self) -> int:
        """Relay what is pending now as one batch; how many messages that was. While nobody watches,
        what was queued meanwhile (a race with an unsubscribe) goes, and only the time is relayed."""
        if not self._watched.is_set():
            for pending in self._stamped:
                pending.clear()
            self._timed.clear()
        frames: list[Any] = []
        sent = 0
        for index, pending in enumerate(self._stamped):
            n = len(pending)
            if not n:
                continue
            batch = pending[:n]
            del pending[:n]  # (what the publisher appended meanwhile stays, in order)
            batch = batch[-BATCH_LIMIT:]
            lengths = array("I", map(len, batch))
            frames += (_HEADER.pack(_Kind.STAMPED, index, len(batch), 4 * len(batch) + sum(lengths)), lengths,
                       *batch)
            sent += len(batch)
        while self._timed:
            timed = [self._timed.popleft() for _ in range(len(self._timed))]
            for index in sorted({i for i, _, _ in timed}):
                mine = [(data, t) for i, data, t in timed if i == index]
                lengths = array("I", (len(d) for d, _ in mine))
                times = array("Q", (t for _, t in mine))
                frames += (_HEADER.pack(_Kind.TIMED, index, len(mine), 12 * len(mine) + sum(lengths)), lengths,
                           times, *(d for d, _ in mine))
                sent += len(mine)
        time_ns, self._time_ns = self._time_ns, None
        if not frames and time_ns is None:
            if self._batches:  # (what the pipe could not take last time)
                with self._writing:
                    self._write_what_fits()
            return 0
        end = b"" if time_ns is None else _U64.pack(time_ns)
        frames += (_HEADER.pack(_Kind.END, 0, 0, len(end)), end)
        self._write(b"".join(frames), sent)
        return sent

    def _write(self, data: bytes, count: int) -> None:
        """Queue ``data`` (``count`` messages; 0: an advertisement) and give the pipe what it takes now.
        The pipe does not block: what it cannot take waits for the next call, and past BATCHES_KEPT
        batches waiting the oldest whole one goes (no thread of the rig's process ever waits for the
        server's, and none takes the GIL from the rig's thread to write)."""
        with self._writing:
            if self._broken:
                return
            waiting = [k for k, (_, n) in enumerate(self._batches) if n and (k or not self._head_started)]
            if count and len(waiting) >= BATCHES_KEPT:
                self.dropped += self._batches[waiting[0]][1]
                del self._batches[waiting[0]]
            self._batches.append((data, count))
            self._write_what_fits()

    def _write_what_fits(self) -> bool:
        """Give the pipe what it takes now; True once nothing waits. (Holding ``_writing``.)"""
        while self._batches and not self._broken:
            data, count = self._batches[0]
            try:
                n = os.write(self._fd, data)
            except BlockingIOError:
                return False
            except OSError:  # the server's process ended: nothing to relay to
                self._broken = True
                break
            if n < len(data):
                self._batches[0] = (memoryview(data)[n:], count)
                self._head_started = True
                return False
            self._batches.popleft()
            self._head_started = False
            self.forwarded += count
        return True

    def _write_the_rest(self, timeout_s: float) -> bool:
        """Wait for the pipe to take everything, ``timeout_s`` at most; False: it did not."""
        deadline = time.monotonic() + timeout_s
        with self._writing:
            while not self._write_what_fits():
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                select.select([], [self._fd], [], min(left, 0.1))
        return True

    def _flush_until_closed(self, period_s: float) -> None:
        while not self._closing.is_set():
            if not self._watched.wait(1.0):  # nobody watches: the time goes out once a second
                self.flush()
                continue
            if not self._closing.wait(period_s):
                self.flush()

    def _read_replies(self) -> None:
        for line in self._replies:
            reply = json.loads(line)
            if "wanted" in reply:
                self._wanted = frozenset(reply["wanted"])
                (self._watched.set if self._wanted else self._watched.clear)()
                if self._on_demand is not None:
                    self._on_demand()
            elif "forwarded" in reply:
                self.forwarded = int(reply["forwarded"])

    def close(self) -> None:
        """Relay what is pending, then end the server's process (clients are disconnected); again: no-op."""
        if self._closing.is_set():
            return
        self._closing.set()
        self._watched.set()  # (wakes a flusher asleep on it)
        if self._flusher is not None:
            self._flusher.join()
        self.flush()
        if not self._write_the_rest(STOP_TIMEOUT_S):  # the server's process reads nothing: it goes
            self._proc.kill()
        self._stop_process()
        self._reader.join(STOP_TIMEOUT_S)

    def _stop_process(self) -> None:
        try:
            self._pipe.close()  # the server's end of the pipe reads EOF: it stops its server and ends
        except OSError:
            pass
        try:
            self._proc.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()

    def __enter__(self) -> RelayedBridge:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


# -- the server's process -------------------------------------------------------------------------


def _end_with_parent() -> None:
    """SIGTERM when the parent dies (Linux), and exit now if it already did; a Ctrl-C meant for the
    parent's process group is the parent's to handle (it closes the pipe)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:
        sys.exit(0)


def _serve(pipe: IO[bytes], bridge: Any, say: Callable[[dict[str, Any]], None]) -> None:
    senders: dict[int, tuple[Callable[[bytes], None], Callable[[bytes, int], None]]] = {}
    while True:
        head = pipe.read(_HEADER.size)
        if len(head) < _HEADER.size:
            return  # EOF: the parent closed the pipe
        kind, index, count, size = _HEADER.unpack(head)
        payload = memoryview(pipe.read(size))
        if kind == _Kind.ADVERTISE:
            spec = json.loads(bytes(payload))
            bridge.advertise(spec["topic"], spec["msgtype"], spec["definition"])
            senders[index] = (bridge.stamped_sender(spec["topic"]), bridge.sender(spec["topic"]))
        elif kind == _Kind.END:
            if len(payload):
                bridge.set_time(_U64.unpack(payload)[0], force=True)
            bridge.flush()
        else:
            lengths = array("I")
            lengths.frombytes(payload[:4 * count])
            offset = 4 * count
            if kind == _Kind.STAMPED:
                send_stamped = senders[index][0]
                for n in lengths:
                    send_stamped(bytes(payload[offset:offset + n]))
                    offset += n
            else:
                times = array("Q")
                times.frombytes(payload[offset:offset + 8 * count])
                offset += 8 * count
                send = senders[index][1]
                for n, t in zip(lengths, times, strict=True):
                    send(bytes(payload[offset:offset + n]), t)
                    offset += n


def main(argv: list[str] | None = None) -> int:
    """The server's process: serve, relaying what comes on stdin, until stdin ends."""
    parser = argparse.ArgumentParser(prog="python -m maglev_experiments.live.relay", description=__doc__)
    parser.add_argument("--host", default=DEFAULT_HOST)
    parser.add_argument("--port", type=int, default=DEFAULT_PORT)
    parser.add_argument("--name", default="maglev")
    parser.add_argument("--max-rate-hz", type=float, default=0.0)
    args = parser.parse_args(argv)
    _end_with_parent()
    from maglev_experiments.live.bridge import FoxgloveBridge

    out, lock = sys.stdout, threading.Lock()

    def say(reply: dict[str, Any]) -> None:
        with lock:
            out.write(json.dumps(reply) + "\n")
            out.flush()

    holder: list[Any] = []

    def changed() -> None:  # (the server's thread)
        if holder:
            say({"wanted": sorted(holder[0].wanted())})

    try:
        bridge = FoxgloveBridge(host=args.host, port=args.port, name=args.name, on_demand=changed,
                                max_rate_hz=args.max_rate_hz, flush_period_s=None)
    except (RuntimeError, ValueError) as exc:
        say({"error": str(exc)})
        return 1
    holder.append(bridge)
    say({"port": bridge.port})
    try:
        _serve(sys.stdin.buffer, bridge, say)
    finally:
        bridge.close()
        say({"forwarded": bridge.forwarded})
    return 0


if __name__ == "__main__":
    sys.exit(main())
