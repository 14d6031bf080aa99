"""What watching costs the graph: the lock-step graph's samples/s with a Foxglove view, against the
same graph unwatched, four ways: ``maglev view`` beside it with no client (idle); ``maglev view``
beside it with a client subscribed to what the shipped layout shows; the view in the graph's own
process (``maglev up --view``) with that client, every message and thinned to 200 a second a topic.

The graph (plant + controller in this process, 1 kHz, plant_state published) runs each way
``--runs`` times, with unwatched runs between the ways; each figure is the median of its runs
against the median unwatched run (runs of the same graph differ by up to 15 % here). The separate
view and the client are processes of their own, as a user runs them (the client stands for the
Foxglove app), pinned to the CPUs the graph is not on (``--no-pin``: anywhere); the client counts
what it received (the note). In-process, the client connects while the graph starts: the first
tenth of a second or so of that run goes unwatched.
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
                             max_rate_hz=max_rate_hz)]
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


def in_process_runs(seconds: float, runs: int, max_rate_hz: float = 0.0) -> tuple[list[float], dict[str, Any]]:
    """``runs`` graphs with a view node of their own and a client; their samples/s, what the client got."""
    rates, received = [], {}
    for _ in range(runs):
        port = free_port()
        client = start(["-c", CLIENT, str(port), *WATCHED])
        try:
            rates.append(graph_steps_per_s(seconds, view_port=port, max_rate_hz=max_rate_hz))
        finally:
            out = stop(client).strip().splitlines()
        counts = json.loads(out[-1]) if out and out[-1].startswith("{") else {}
        received = {t: received.get(t, 0) + n for t, n in counts.items()}
    return rates, received


def beside_runs(seconds: float, runs: int) -> tuple[list[float], list[float], dict[str, Any]]:
    """``runs`` graphs with ``maglev view`` beside them, idle, then ``runs`` with a client subscribed:
    both lists of samples/s, and what the client got."""
    view = start(["-m", "maglev_experiments.cli.main", "view", "--port", "0"])
    client = None
    try:
        assert view.stderr is not None
        port = int(re.search(r"serving ws://[\d.]+:(\d+)", view.stderr.readline()).group(1))  # type: ignore[union-attr]
        idle = [graph_steps_per_s(seconds) for _ in range(runs)]
        client = start(["-c", CLIENT, str(port), *WATCHED])
        # a first graph makes the topics known (the view advertises what it finds on the domain) and
        # runs while the client subscribes to them
        graph_steps_per_s(max(seconds, 10.0))
        assert client.stdout is not None
        if client.stdout.readline().strip() != "subscribed":
            raise RuntimeError(f"bench_view: the client did not subscribe: {stop(client)}")
        rates = [graph_steps_per_s(seconds) for _ in range(runs)]
        return idle, rates, json.loads(stop(client).strip().splitlines()[-1])
    finally:
        if client is not None:
            stop(client)
        stop(view)


def _received(counts: dict[str, int]) -> str:
    each = ", ".join(f"{t} {n:,}" for t, n in counts.items())
    return f"the client received {sum(counts.values()):,} messages ({each})"


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=30.0, help="plant seconds per run (1 kHz)")
    parser.add_argument("--runs", type=int, default=3, help="runs of each way (their median is the figure)")
    parser.add_argument("--no-pin", action="store_true", help="let every process run on every CPU")
    args, _ = parser.parse_known_args(argv)
    pin_cpus(not args.no_pin)
    n = args.runs
    # Not counted: the first graph of a process runs about 20 % faster than the ones after it (9.6-10k
    # against ~8k samples/s in every probe here), and as the first unwatched run it raised the baseline.
    graph_steps_per_s(min(args.seconds, 10.0))
    unwatched = [graph_steps_per_s(args.seconds)]
    idle, beside, beside_got = beside_runs(args.seconds, n)
    unwatched.append(graph_steps_per_s(args.seconds))
    inside, inside_got = in_process_runs(args.seconds, n)
    unwatched.append(graph_steps_per_s(args.seconds))
    thinned, thinned_got = in_process_runs(args.seconds, n, max_rate_hz=THINNED_HZ)
    unwatched.append(graph_steps_per_s(args.seconds))
    base = median(unwatched)

    def runs(rates: list[float]) -> str:
        return f"runs {', '.join(f'{r:,.0f}' for r in rates)} against {', '.join(f'{r:,.0f}' for r in unwatched)}"

    baseline = "the same graph unwatched"
    return [
        Figure("bench_view", "maglev view beside the graph, no client", median(idle), "samples/s", baseline, base,
               goal=">= 0.9", note=runs(idle) + "; an idle view reads nothing"),
        Figure("bench_view", "maglev view beside the graph, a client on the layout's 5 topics", median(beside),
               "samples/s", baseline, base, note=runs(beside) + "; " + _received(beside_got)),
        Figure("bench_view", "maglev up --view (in the graph's process), a client on the layout's 5 topics",
               median(inside), "samples/s", baseline, base, goal=">= 0.9",
               note=runs(inside) + "; " + _received(inside_got)),
        Figure("bench_view", f"maglev up --view --view-max-rate-hz {THINNED_HZ:g}, that client", median(thinned),
               "samples/s", baseline, base, goal=">= 0.9", note=runs(thinned) + "; " + _received(thinned_got)),
    ]


if __name__ == "__main__":
    print_table(main())
