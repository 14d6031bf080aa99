"""What watching costs the graph: the lock-step graph's samples/s with a Foxglove view, against the
same graph unwatched, five ways: ``maglev view`` beside it with no client (idle); ``maglev view``
beside it with a client subscribed to what the shipped layout shows; a bare rclpy subscriber of
those topics beside it (no Foxglove: what any DDS reader costs); the view in the graph's own
process (``maglev up --view``) with that client, every message and thinned to 200 a second a topic.
And a control with no view at all: the same Foxglove traffic (a relayed server fed at the watched
graph's rate by a process of its own, and that client) beside the unwatched graph, which says what
that work on the other CPU costs the graph's CPU by itself on this machine.

The graph (plant + controller in this process, 1 kHz, plant_state published) runs each way
``--runs`` times, each watched run next to an unwatched one (for the client on ``maglev view``:
with that view idle beside it), which of the two first alternating, the ways taking turns; each
figure is the median of the pairs' ratios, watched over unwatched (runs of the same graph differ by
up to 15 % here, drifting over minutes: a pair sees the same machine). The separate view, the
subscriber and the client are processes of their own, as a user runs them (the client stands for
the Foxglove app), started per run and pinned to the CPUs the graph is not on (``--no-pin``:
anywhere); the client counts what it received (the note). In-process, the view node is in the
graph's process and its server in a process of its own (as ``maglev up --view`` runs it), started
beside the graph; the client connects while the graph starts: the first tenth of a second or so
of that run goes unwatched.
Usage: python bench/bench_view.py [--seconds S] [--runs N] [--no-pin]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import socket
import subprocess
import sys
from statistics import median
from typing import Any

from maglev_experiments.rig.graph import GraphOptions, run_graph

from figures import Figure, print_table

RATE_HZ = 1000.0
#: The thinned view's rate per topic, Hz: more than a plot on a screen shows.
THINNED_HZ = 200.0
DOMAIN_ID = int(os.environ.get("MAGLEV_BENCH_DOMAIN_ID", "59"))
#: What the shipped layout plots (maglev_experiments/live/layout.py) and the clock.
WATCHED = ("/gap", "/coil_current", "/coil_command", "/plant_state", "/clock")
CLIENT = """
import json, signal, sys
from maglev_experiments.live.client import FoxgloveClient
stop = []
signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
with FoxgloveClient.open(int(sys.argv[1]), retry_s=60) as c:  # (in-process, the server comes up with the graph)
    topics = sys.argv[2:]
    if not c.wait_for(lambda c: set(topics) <= c.channels.keys(), 60):
        sys.exit(f"not advertised: {sorted(set(topics) - c.channels.keys())}")
    c.subscribe(*topics)
    print("subscribed", flush=True)
    while not stop and not c.closed:  # (in-process, the server ends with the graph)
        c.pump(0.05)
print(json.dumps({t: len(c.of(t)) for t in topics}), flush=True)
"""

#: A bare rclpy subscriber of the same topics in a process of its own, no Foxglove: what any DDS
#: reader beside the graph costs it (the writer hands each message to it in the publishing call).
BARE_SUBSCRIBER = """
import json, signal, sys
import rclpy
from rclpy.context import Context
from rclpy.experimental import EventsExecutor
from maglev_experiments.nodes.recorder import message_class
from maglev_experiments.nodes.view import view_qos
stop = []
context = Context()
rclpy.init(context=context)
signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
node = rclpy.create_node("bare_subscriber", context=context)
counts = {}
for arg in sys.argv[1:]:
    topic, msgtype = arg.split("=")
    counts[topic] = 0
    def heard(data, topic=topic):
        counts[topic] += 1
    node.create_subscription(message_class(msgtype), topic, heard, view_qos(), raw=True)
executor = EventsExecutor(context=context)
executor.add_node(node)
print("subscribed", flush=True)
while not stop:
    executor.spin_once(timeout_sec=0.1)
print(json.dumps(counts), flush=True)
executor.shutdown()
node.destroy_node()
context.try_shutdown()
"""

#: The Foxglove traffic of a watched graph without the graph: a relayed server (live/relay.py, as
#: ``maglev up --view`` has) fed ``sys.argv[2]`` messages a second per topic of the watched topics'
#: sizes, for the client; it runs beside an unwatched graph: what that traffic on the other CPUs
#: costs the graph's CPU by itself (this machine's CPUs share more than their memory).
TRAFFIC = """
import signal, sys, time
from maglev_experiments.bags.playback import clock_cdr
from maglev_experiments.live.relay import RelayedBridge
port, per_topic_hz, sizes = int(sys.argv[1]), float(sys.argv[2]), [int(n) for n in sys.argv[3].split(",")]
topics = sys.argv[4:]
stop = []
signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
with RelayedBridge(port=port) as bridge:
    sends = []
    for topic, size in zip(topics, sizes):
        bridge.advertise(topic, "rosgraph_msgs/msg/Clock", "builtin_interfaces/Time clock\\n")
        sends.append((bridge.stamped_sender(topic), bytes(max(0, size - 12))))
    print("feeding", flush=True)
    start, sent = time.monotonic(), 0
    while not stop:
        due = int((time.monotonic() - start) * per_topic_hz)
        for k in range(sent, due):
            t = int(k * 1e9 / per_topic_hz)
            for send, padding in sends:
                send(clock_cdr(t) + padding)
        sent = due
        time.sleep(0.002)
"""
#: Serialized sizes of the watched topics' messages (ball, one sensor), bytes, in WATCHED's order.
WATCHED_BYTES = (49, 44, 44, 132, 12)


def graph_steps_per_s(seconds: float, view_port: int | None = None, max_rate_hz: float = 0.0) -> float:
    """One lock-step run; ``view_port``: with a view node in the graph's process on that port
    (forwarding at most ``max_rate_hz`` messages a topic, 0: all)."""
    def view(context: Any) -> list[Any]:
        from maglev_experiments.nodes.view import ViewNode

        beside, graph = PINS["beside"], PINS["graph"]
        if beside is not None and graph is not None:  # the server's threads, made now, run beside the graph
            os.sched_setaffinity(0, beside)
        try:
            return [ViewNode(port=view_port if view_port is not None else 0, context=context,
                             max_rate_hz=max_rate_hz, server_process=True)]
        finally:
            if graph is not None:
                os.sched_setaffinity(0, graph)

    run = run_graph(GraphOptions(duration_s=seconds, rate_hz=RATE_HZ, record_gaps=False, publish_state=True),
                    domain_id=DOMAIN_ID, extra_nodes=view if view_port is not None else None, wait_for_force=False)
    if run.faulted:
        raise RuntimeError(f"bench_view: the graph faulted: {run.fault}")
    return run.steps_per_s


#: CPUs of the graph (this process) and of the processes beside it (view, client), when pinned.
PINS: dict[str, set[int] | None] = {"graph": None, "beside": None}


def pin_cpus(enabled: bool) -> None:
    """With two CPUs or more: the graph on the first, what watches it on the others (as the app on a
    workstation beside the rig), so the figure is what watching costs the graph, not a shared core."""
    cpus = sorted(os.sched_getaffinity(0))
    if enabled and len(cpus) >= 2:
        PINS.update(graph={cpus[0]}, beside=set(cpus[1:]))
        os.sched_setaffinity(0, PINS["graph"])


def start(argv: list[str]) -> subprocess.Popen:
    env = {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN_ID), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    beside = PINS["beside"]
    return subprocess.Popen([sys.executable, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, preexec_fn=(lambda: os.sched_setaffinity(0, beside)) if beside else None)


def stop(proc: subprocess.Popen) -> str:
    """SIGTERM, then what it printed (SIGKILL if it outlives 10 s)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        return proc.communicate(timeout=10)[0]
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.communicate()[0]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def watching(argv: list[str], ready: str) -> subprocess.Popen:
    """A process beside the graph (a view, a client, a subscriber), once it printed ``ready``."""
    proc = start(argv)
    assert proc.stdout is not None and proc.stderr is not None
    stream = proc.stderr if ready == "serving" else proc.stdout
    line = stream.readline()
    if ready not in line:
        raise RuntimeError(f"bench_view: {argv[:3]} did not say {ready!r}: {line!r} {stop(proc)}")
    proc.ready_line = line  # type: ignore[attr-defined]
    return proc


def counts_of(out: str) -> dict[str, int]:
    """What a client or subscriber printed last: messages received by topic."""
    lines = out.strip().splitlines()
    return json.loads(lines[-1]) if lines and lines[-1].startswith("{") else {}


class Way:
    """One way of watching, run in pairs: the graph unwatched (``baseline``), then watched (``rates``),
    so that the machine's drift (runs of the same graph differ by up to 15 % here over minutes)
    falls on both alike; ``received``: what the watcher got, summed over the runs."""

    def __init__(self) -> None:
        self.baseline: list[float] = []
        self.rates: list[float] = []
        self.received: dict[str, int] = {}

    def pair(self, seconds: float, watched_run: Any) -> None:
        """One pair; every other pair the watched run goes first (which of two runs goes first
        biases their ratio by a few per cent here, either way: alternating cancels it)."""
        watched_first = len(self.rates) % 2 == 1
        if not watched_first:
            self.baseline.append(graph_steps_per_s(seconds))
        rate, counts = watched_run()
        if watched_first:
            self.baseline.append(graph_steps_per_s(seconds))
        self.rates.append(rate)
        self.received = {t: self.received.get(t, 0) + n for t, n in counts.items()}

    @property
    def ratio(self) -> float:
        """The median of the pairs' ratios, watched over unwatched."""
        return median(w / b for w, b in zip(self.rates, self.baseline, strict=True))

    def note(self) -> str:
        pairs = ", ".join(f"{w:,.0f}/{b:,.0f}" for w, b in zip(self.rates, self.baseline, strict=True))
        return f"runs watched/unwatched {pairs}"


def in_process(seconds: float, max_rate_hz: float = 0.0) -> tuple[float, dict[str, int]]:
    """A graph with a view node of its own (its server in a process of its own) and a client."""
    port = free_port()
    client = start(["-c", CLIENT, str(port), *WATCHED])
    try:
        rate = graph_steps_per_s(seconds, view_port=port, max_rate_hz=max_rate_hz)
    finally:
        out = stop(client)
    return rate, counts_of(out)


def view_idle(seconds: float) -> tuple[float, dict[str, int]]:
    """A graph with ``maglev view`` beside it and no client."""
    view = watching(["-m", "maglev_experiments.cli.main", "view", "--port", "0"], "serving")
    try:
        return graph_steps_per_s(seconds), {}
    finally:
        stop(view)


def view_watched(seconds: float, port: int) -> tuple[float, dict[str, int]]:
    """A graph with the ``maglev view`` on ``port`` beside it (its topics known) and a client on it."""
    client = watching(["-c", CLIENT, str(port), *WATCHED], "subscribed")
    try:
        rate = graph_steps_per_s(seconds)
    finally:
        out = stop(client)
    return rate, counts_of(out)


def traffic_beside(seconds: float, samples_per_s: float) -> tuple[float, dict[str, int]]:
    """A graph unwatched, with :data:`TRAFFIC` at ``samples_per_s`` messages a topic and the client on
    it beside the graph."""
    port = free_port()
    sizes = ",".join(str(n) for n in WATCHED_BYTES)
    traffic = watching(["-c", TRAFFIC, str(port), f"{samples_per_s:.0f}", sizes, *WATCHED], "feeding")
    try:
        client = watching(["-c", CLIENT, str(port), *WATCHED], "subscribed")
        try:
            rate = graph_steps_per_s(seconds)
        finally:
            out = stop(client)
    finally:
        stop(traffic)
    return rate, counts_of(out)


def bare_subscribed(seconds: float) -> tuple[float, dict[str, int]]:
    """A graph with :data:`BARE_SUBSCRIBER` on the watched topics beside it."""
    from maglev_plant.graph_contract import TOPICS

    types = {"/" + t.name.lstrip("/"): t.msgtype for t in TOPICS}  # (the rig's namespace is the root)
    subscriber = watching(["-c", BARE_SUBSCRIBER, *(f"{t}={types[t]}" for t in WATCHED)], "subscribed")
    try:
        rate = graph_steps_per_s(seconds)
    finally:
        out = stop(subscriber)
    return rate, counts_of(out)


def _received(counts: dict[str, int]) -> str:
    each = ", ".join(f"{t} {n:,}" for t, n in counts.items())
    return f"the client received {sum(counts.values()):,} messages ({each})"


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=30.0, help="plant seconds per run (1 kHz)")
    parser.add_argument("--runs", type=int, default=6, help="pairs of runs of each way (medians: the figure)")
    parser.add_argument("--no-pin", action="store_true", help="let every process run on every CPU")
    args, _ = parser.parse_known_args(argv)
    pin_cpus(not args.no_pin)
    secs = args.seconds
    # Not counted: the first graph of a process runs about 20 % faster than the ones after it (9.6-10k
    # against ~8k samples/s in every probe here), and as the first unwatched run it raised the baseline.
    graph_steps_per_s(min(secs, 10.0))
    idle, beside, bare, inside, thinned, traffic = Way(), Way(), Way(), Way(), Way(), Way()
    view = watching(["-m", "maglev_experiments.cli.main", "view", "--port", "0"], "serving")
    try:
        port = int(re.search(r"serving ws://[\d.]+:(\d+)", view.ready_line).group(1))  # type: ignore[attr-defined, union-attr]
        graph_steps_per_s(min(secs, 10.0))  # (its topics become known to the view: it offers what it finds)
        for _ in range(args.runs):  # unwatched: the view beside is idle between its clients
            beside.pair(secs, lambda: view_watched(secs, port))
    finally:
        stop(view)
    for _ in range(args.runs):
        idle.pair(secs, lambda: view_idle(secs))
        bare.pair(secs, lambda: bare_subscribed(secs))
        inside.pair(secs, lambda: in_process(secs))
        thinned.pair(secs, lambda: in_process(secs, THINNED_HZ))
        traffic.pair(secs, lambda: traffic_beside(secs, median(inside.rates)))  # (the rate it was watched at)

    def figure(name: str, way: Way, note: str, goal: str = "", partner: str = "the same graph unwatched") -> Figure:
        # (the ratio of each pair, then their median: a slow minute of the machine falls on both runs
        # of a pair; the medians of the runs are in the note)
        return Figure("bench_view", name, way.ratio, "x its partner", f"{partner}, run beside it (= 1)", 1.0,
                      goal=goal, note=f"median of the pairs' ratios; {way.note()} (medians {median(way.rates):,.0f}"
                      f"/{median(way.baseline):,.0f} samples/s); {note}")

    return [
        figure("maglev view beside the graph, no client", idle, "an idle view reads nothing", ">= 0.9"),
        figure("maglev view beside the graph, a client on the layout's 5 topics", beside, _received(beside.received),
               partner="the same graph, that view idle beside it"),
        figure("a bare rclpy subscriber beside the graph (no Foxglove), the same 5 topics", bare,
               "what any DDS reader costs; it received " + _received(bare.received)[20:]),
        figure("maglev up --view (in the graph's process), a client on the layout's 5 topics", inside,
               _received(inside.received), ">= 0.9"),
        figure(f"maglev up --view --view-max-rate-hz {THINNED_HZ:g}, that client", thinned,
               _received(thinned.received), ">= 0.9"),
        figure("no view: the same Foxglove traffic beside the graph (a relayed server fed by a process of its "
               "own at the watched graph's rate, that client)", traffic,
               "what that traffic on the other CPU costs the graph's CPU by itself; " + _received(traffic.received)),
    ]


if __name__ == "__main__":
    print_table(main())
