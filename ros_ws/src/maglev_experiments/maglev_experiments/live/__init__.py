"""Live view: a Foxglove WebSocket server fed from the graph or a bag (``maglev view``).

The defaults live here, without importing ``foxglove`` (the command line reads them to build its
help): :mod:`.bridge` is the server, :mod:`.relay` the same server in a process of its own (for a
view in the rig's process), :mod:`.layout` the shipped layout, :mod:`.client` a minimal client of
the protocol.
"""

import math

#: Foxglove's default WebSocket port; the app's "Open connection" dialog proposes ws://localhost:8765.
DEFAULT_PORT = 8765
#: Loopback by default: a rig's data is not served to the network unless asked (``--host 0.0.0.0``).
DEFAULT_HOST = "127.0.0.1"
#: How often queued messages go to the server, s: 25 batches a second, a live plot's frame rate.
#: Each batch wakes the server's writer once, not once a message, and each takes the GIL once: in a
#: rig's process a flush every 5 ms held the lock-step graph to 0.81-0.90 of its speed, every 50 ms
#: to 0.87-0.94 (bench_view's in-process way, thinned to 200 Hz, before :mod:`.relay`).
FLUSH_PERIOD_S = 0.04


def check_port(port: int) -> int:
    """``port`` if it is a TCP port number (0: any free one), else ValueError naming it."""
    if not 0 <= int(port) <= 65535:
        raise ValueError(f"port: must be 0..65535, not {port!r}")
    return int(port)


def min_interval_ns(max_rate_hz: float) -> int:
    """The log time between two forwarded messages of a topic, ns, at most ``max_rate_hz`` a second
    (0: every message, interval 0); ValueError naming it unless a finite rate >= 0."""
    if not (isinstance(max_rate_hz, (int, float)) and math.isfinite(max_rate_hz) and max_rate_hz >= 0):
        raise ValueError(f"max_rate_hz: must be a finite rate >= 0 Hz (0: every message), not {max_rate_hz!r}")
    return round(1e9 / max_rate_hz) if max_rate_hz > 0 else 0
