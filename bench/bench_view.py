"""What watching costs the graph: the lock-step graph's samples/s while a Foxglove client watches
it, against the same graph while nobody does.

**Watched and unwatched blocks of one run** (the figures that answer "how much"): a client process
(standing for the Foxglove app) subscribes to what the shipped layout shows, unsubscribes
``--block`` s later, subscribes again, and so on for a run of ``--toggled-seconds`` of wall time;
the graph's plant time is sampled every 20 ms. Each watched block's rate (after ``SETTLE_S``: the
view follows a subscription within about a batch) is divided by the mean of its two unwatched
neighbours'; the figure is the median of those ratios, with a 95 % bootstrap interval. Why blocks
and not runs: this machine's speed jumps by up to 2x for seconds at a time (0.1 s windows of one
unwatched run went 4,000-9,000 samples/s); runs of 30 s, even in pairs, moved a figure by +-8 %
from one bench to the next, while neighbouring blocks share the machine's state. Ways:

- ``maglev up --view``: the view node in the graph's process, its server in a process of its own;
  every message, and thinned to ``THINNED_HZ`` a topic;
- ``maglev view`` beside the graph (its DDS readers come and go with the client);
- no view: the same Foxglove traffic beside the graph (a relayed server fed at the graph's rate by
  a process of its own, the client on it): what that work on the other CPU costs the graph's CPU;
- no view, no client: the blocks' schedule laid on an unwatched run, the method's null (= 1 within
  its interval, or the method is biased).

**An idle view within one run**: the view node (in the graph's process, no client) leaves the
graph's executor for ``--block`` s and comes back, and so on; present blocks against their absent
neighbours, as above. What it measures is what the view does while the executor has it (its
flush, discovery and demand timers); its start is not in it.

**Pairs of runs** (``--runs``, what cannot come and go within a run): an unwatched run next to one
with an idle view (in the graph's process; ``maglev view`` beside), or a bare rclpy subscriber of
the layout's topics beside (no Foxglove: what any DDS reader costs); which of the two goes first
alternates; a run's rate is that of its second half (its start is its nodes' discovery); each
figure is the median of its pairs' ratios.

The graph (plant + controller in this process, 1 kHz, plant_state published) is pinned to the first
CPU, and what watches it (a view, its server's process, the client, a subscriber) to the others, as
the app on a workstation beside the rig (``--no-pin``: anywhere).
Usage: python bench/bench_view.py [--toggled-seconds S] [--block S] [--seconds S] [--runs N] [--no-pin]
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
import threading
import time
from collections.abc import Callable, Sequence
from itertools import pairwise
from statistics import median
from typing import Any

import numpy as np

from maglev_experiments.rig.graph import GraphOptions, run_graph

from figures import Figure, print_table
from view_watchers import BARE_SUBSCRIBER, TOGGLING_CLIENT, TRAFFIC

RATE_HZ = 1000.0
#: The thinned view's rate per topic, Hz: more than a plot on a screen shows.
THINNED_HZ = 200.0
#: What a watched or unwatched block's rate leaves out at its start, s: the view follows a client's
#: (un)subscription within its 50 ms demand timer, and a batch (40 ms) in flight still arrives.
SETTLE_S = 0.15
#: How often the graph's plant time is sampled during a toggled run, s.
SAMPLE_PERIOD_S = 0.02
DOMAIN_ID = int(os.environ.get("MAGLEV_BENCH_DOMAIN_ID", "59"))
#: What the shipped layout plots (maglev_experiments/live/layout.py) and the clock.
WATCHED = ("/gap", "/coil_current", "/coil_command", "/plant_state", "/clock")
#: Serialized sizes of the watched topics' messages (ball, one sensor), bytes, in WATCHED's order.
WATCHED_BYTES = (49, 44, 44, 132, 12)

#: CPUs of the graph (this process) and of the processes beside it (view, client), when pinned.
PINS: dict[str, set[int] | None] = {"graph": None, "beside": None}


def pin_cpus(enabled: bool) -> None:
    """With two CPUs or more: the graph on the first, what watches it on the others (as the app on a
    workstation beside the rig), so the figure is what watching costs the graph, not a shared core."""
    cpus = sorted(os.sched_getaffinity(0))
    if enabled and len(cpus) >= 2:
        PINS.update(graph={cpus[0]}, beside=set(cpus[1:]))
        os.sched_setaffinity(0, PINS["graph"])


def view_in_graph(port: int, max_rate_hz: float = 0.0) -> Callable[[Any], list[Any]]:
    """``extra_nodes`` of a graph with a view node of its own on ``port`` (as ``maglev up --view``)."""
    def view(context: Any) -> list[Any]:
        from maglev_experiments.nodes.view import ViewNode

        beside, graph = PINS["beside"], PINS["graph"]
        if beside is not None and graph is not None:  # its server's process, started now, runs beside the graph
            os.sched_setaffinity(0, beside)
        try:
            return [ViewNode(port=port, context=context, max_rate_hz=max_rate_hz, server_process=True)]
        finally:
            if graph is not None:
                os.sched_setaffinity(0, graph)
    return view


def graph_run(seconds: float, extra_nodes: Callable[[Any], list[Any]] | None = None,
              marks: list[tuple[float, float]] | None = None) -> float:
    """One lock-step run of ``seconds`` of plant time; its samples/s. ``marks``: filled with
    ``(monotonic s, plant s)`` every :data:`SAMPLE_PERIOD_S` while it runs."""
    plant_s = [0.0]
    done = threading.Event()
    sampler: threading.Thread | None = None
    if marks is not None:
        def sample(marks: list[tuple[float, float]] = marks) -> None:
            while not done.wait(SAMPLE_PERIOD_S):
                marks.append((time.monotonic(), plant_s[0]))

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()

    def progress(t_s: float, _: float) -> None:
        plant_s[0] = t_s

    try:
        run = run_graph(GraphOptions(duration_s=seconds, rate_hz=RATE_HZ, record_gaps=False, publish_state=True),
                        domain_id=DOMAIN_ID, extra_nodes=extra_nodes, wait_for_force=False,
                        on_progress=progress if sampler is not None else None)
    finally:
        done.set()
        if sampler is not None:
            sampler.join()
    if run.faulted:
        raise RuntimeError(f"bench_view: the graph faulted: {run.fault}")
    return run.steps_per_s


def steady_run(plant_s: float, extra_nodes: Callable[[Any], list[Any]] | None = None) -> float:
    """Samples/s of a run of ``plant_s`` once it is going: over its second half (its first second
    or so of wall time is its nodes' start and discovery, which a short run's mean rate is mostly of)."""
    marks: list[tuple[float, float]] = []
    graph_run(plant_s, extra_nodes, marks)
    t, plant = np.asarray(marks[len(marks) // 2:], dtype=float).T
    return float((plant[-1] - plant[0]) / (t[-1] - t[0]) * RATE_HZ)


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
    """A process beside the graph (a view, a subscriber, a feed), once it printed ``ready``."""
    proc = start(argv)
    assert proc.stdout is not None and proc.stderr is not None
    stream = proc.stderr if ready == "serving" else proc.stdout
    line = stream.readline()
    if ready not in line:
        raise RuntimeError(f"bench_view: {argv[:3]} did not say {ready!r}: {line!r} {stop(proc)}")
    proc.ready_line = line  # type: ignore[attr-defined]
    return proc


def last_json(out: str) -> dict[str, Any]:
    """What a client or subscriber printed last (a JSON object), {} if nothing."""
    lines = out.strip().splitlines()
    return json.loads(lines[-1]) if lines and lines[-1].startswith("{") else {}


# -- watched and unwatched blocks of one run --------------------------------------------------------


def block_ratios(marks: Sequence[tuple[float, float]], switches: Sequence[tuple[float, bool]],
                 settle_s: float = SETTLE_S) -> list[float]:
    """Each watched block's rate over the mean of its two unwatched neighbours'. ``marks``:
    ``(monotonic s, plant s)`` of a run; ``switches``: ``(monotonic s, watched from then on)``; a
    block runs from ``settle_s`` after its switch to the next switch, and counts if the run covers it."""
    t, plant = np.asarray(marks, dtype=float).T
    rates: list[tuple[bool, float]] = []
    for (begin, watched), (end, _) in pairwise(switches):
        begin += settle_s
        if t[0] <= begin < end <= t[-1]:
            p0, p1 = np.interp([begin, end], t, plant)
            rates.append((watched, (p1 - p0) / (end - begin)))
        else:
            rates.append((watched, float("nan")))  # (outside the run: no neighbour of a watched block)
    ratios = []
    for (before_watched, before), (watched, rate), (after_watched, after) in zip(
            rates, rates[1:], rates[2:], strict=False):
        if watched and not before_watched and not after_watched and np.isfinite([before, rate, after]).all():
            ratios.append(rate / ((before + after) / 2))
    return ratios


def median_interval(ratios: Sequence[float], draws: int = 4000, seed: int = 1) -> tuple[float, float, float]:
    """``(median, low, high)``: the median of ``ratios`` and its 95 % percentile-bootstrap interval."""
    values = np.asarray(ratios, dtype=float)
    resampled = values[np.random.default_rng(seed).integers(0, len(values), (draws, len(values)))]
    low, high = np.percentile(np.median(resampled, axis=1), [2.5, 97.5])
    return float(np.median(values)), float(low), float(high)


def toggled(wall_s: float, block_s: float, samples_per_s: float, *, view_port: int | None = None,
            max_rate_hz: float = 0.0, client_port: int | None = None) -> tuple[float, list[float], dict[str, int]]:
    """A run of about ``wall_s`` (at ``samples_per_s``) with a client watching on and off on
    ``client_port`` (None: no client; the schedule is laid on the run); ``view_port``: with a view
    node in the graph on it. Returns the run's samples/s, the blocks' ratios, and what the client got."""
    client = start(["-c", TOGGLING_CLIENT, str(client_port), str(block_s), *WATCHED]) if client_port else None
    marks: list[tuple[float, float]] = []
    try:
        if client is not None and view_port is None:  # (a server beside: watching starts before the run)
            assert client.stdout is not None
            if "ready" not in client.stdout.readline():
                raise RuntimeError(f"bench_view: the client did not start: {stop(client)}")
        rate = graph_run(wall_s * samples_per_s / RATE_HZ,
                         view_in_graph(view_port, max_rate_hz) if view_port is not None else None, marks)
    finally:
        out = last_json(stop(client)) if client is not None else {}
    if client is None:
        switches = [(marks[0][0] + k * block_s, k % 2 == 1) for k in range(int(wall_s / block_s) + 2)]
        received = {}
    else:
        switches = [(t, bool(w)) for t, w in out["switches"]]
        counts = out["received"]
        received = {"watched": sum(n for n, (_, w) in zip(counts, switches, strict=False) if w),
                    "unwatched": sum(n for n, (_, w) in zip(counts, switches, strict=False) if not w)}
    return rate, block_ratios(marks, switches), received


def view_present_on_and_off(port: int, block_s: float,
                            switches: list[tuple[float, bool]]) -> Callable[[Any], list[Any]]:
    """``extra_nodes``: a view in the graph (no client) that leaves the executor for ``block_s``,
    comes back for ``block_s``, and so on; ``switches`` gets ``(monotonic s, present from then on)``.
    Out of the executor its timers (flush, discovery, demand) do not run: what an idle view does
    to the graph while the executor has it, measured within one run. Not in it: the view's start
    (its server's process, the first discovery), which the pairs of runs include."""
    import rclpy

    def nodes(context: Any) -> list[Any]:
        view = view_in_graph(port)(context)[0]
        toggler = rclpy.create_node("bench_presence", context=context)

        def flip() -> None:
            executor = toggler.executor
            if executor is None:
                return
            present = not switches[-1][1] if switches else True
            if switches:  # (the first call only marks: the view is in the executor from the start)
                if present:
                    executor.add_node(view)
                else:
                    executor.remove_node(view)
            switches.append((time.monotonic(), present))

        toggler.create_timer(block_s, flip)
        return [view, toggler]
    return nodes


def presence_toggled(wall_s: float, block_s: float, samples_per_s: float) -> tuple[float, list[float]]:
    """A run of about ``wall_s`` with an idle view in and out of its executor every ``block_s``;
    the run's samples/s and the present blocks' ratios to their absent neighbours."""
    marks: list[tuple[float, float]] = []
    switches: list[tuple[float, bool]] = []
    rate = graph_run(wall_s * samples_per_s / RATE_HZ, view_present_on_and_off(free_port(), block_s, switches),
                     marks)
    return rate, block_ratios(marks, switches)


# -- pairs of runs ----------------------------------------------------------------------------------


class Way:
    """One way of watching, run in pairs: the graph unwatched (``baseline``) and watched (``rates``),
    so that the machine's drift over minutes falls on both alike."""

    def __init__(self) -> None:
        self.baseline: list[float] = []
        self.rates: list[float] = []
        self.received: dict[str, int] = {}

    def pair(self, seconds: float, watched_run: Callable[[], tuple[float, dict[str, int]]]) -> None:
        """One pair; every other pair the watched run goes first (which of two runs goes first
        biases their ratio by a few per cent here, either way: alternating cancels it)."""
        watched_first = len(self.rates) % 2 == 1
        if not watched_first:
            self.baseline.append(steady_run(seconds))
        rate, counts = watched_run()
        if watched_first:
            self.baseline.append(steady_run(seconds))
        self.rates.append(rate)
        self.received = {t: self.received.get(t, 0) + n for t, n in counts.items()}

    @property
    def ratio(self) -> float:
        """The median of the pairs' ratios, watched over unwatched."""
        return median(w / b for w, b in zip(self.rates, self.baseline, strict=True))

    def note(self) -> str:
        pairs = ", ".join(f"{w:,.0f}/{b:,.0f}" for w, b in zip(self.rates, self.baseline, strict=True))
        return f"median of the pairs' ratios; runs watched/unwatched {pairs} samples/s"


def view_idle_in_graph(seconds: float) -> tuple[float, dict[str, int]]:
    return steady_run(seconds, view_in_graph(free_port())), {}


def view_idle_beside(seconds: float) -> tuple[float, dict[str, int]]:
    view = watching(["-m", "maglev_experiments.cli.main", "view", "--port", "0"], "serving")
    try:
        return steady_run(seconds), {}
    finally:
        stop(view)


def bare_subscribed(seconds: float) -> tuple[float, dict[str, int]]:
    from maglev_plant.graph_contract import TOPICS

    types = {"/" + t.name.lstrip("/"): t.msgtype for t in TOPICS}  # (the rig's namespace is the root)
    subscriber = watching(["-c", BARE_SUBSCRIBER, *(f"{t}={types[t]}" for t in WATCHED)], "subscribed")
    try:
        rate = steady_run(seconds)
    finally:
        out = stop(subscriber)
    return rate, last_json(out)


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--toggled-seconds", type=float, default=75.0,
                        help="wall seconds of each run watched on and off (about 60 blocks of each at 0.6 s)")
    parser.add_argument("--block", type=float, default=0.6, help="seconds watched, then unwatched, and so on")
    parser.add_argument("--seconds", type=float, default=120.0,
                        help="plant seconds of each run of a pair (1 kHz; its second half is timed)")
    parser.add_argument("--runs", type=int, default=6, help="pairs of runs of each way (medians: the figure)")
    parser.add_argument("--no-pin", action="store_true", help="let every process run on every CPU")
    args, _ = parser.parse_known_args(argv)
    pin_cpus(not args.no_pin)
    # Not counted: the first graph of a process runs about 20 % faster than the ones after it.
    graph_run(10.0)
    speed = steady_run(30.0)
    print(f"bench_view: the graph runs {speed:,.0f} samples/s unwatched", file=sys.stderr)
    figures: list[Figure] = []

    def toggled_figure(name: str, goal: str = "", **how: Any) -> None:
        rate, ratios, received = toggled(args.toggled_seconds, args.block, speed, **how)
        value, low, high = median_interval(ratios)
        got = (f"the client received {received['watched']:,} messages in watched blocks, "
               f"{received['unwatched']:,} in unwatched ones (in flight at a switch)") if received else "no client"
        figures.append(Figure(
            "bench_view", name, value, "x unwatched", "unwatched blocks of the same run (= 1)", 1.0, goal=goal,
            note=f"median of {len(ratios)} watched blocks' ratios, 95 % interval {low:.3f}-{high:.3f}; "
                 f"the run: {rate:,.0f} samples/s; {got}"))

    toggled_figure("maglev up --view (in the graph's process), a client on the layout's 5 topics", ">= 0.9",
                   view_port=(port := free_port()), client_port=port)
    toggled_figure(f"maglev up --view --view-max-rate-hz {THINNED_HZ:g}, that client", ">= 0.9",
                   view_port=(port := free_port()), max_rate_hz=THINNED_HZ, client_port=port)
    view = watching(["-m", "maglev_experiments.cli.main", "view", "--port", "0"], "serving")
    try:
        port = int(re.search(r"serving ws://[\d.]+:(\d+)", view.ready_line).group(1))  # type: ignore[attr-defined, union-attr]
        graph_run(10.0)  # (its topics become known to the view: it offers what it finds)
        toggled_figure("maglev view beside the graph, that client", client_port=port)
    finally:
        stop(view)
    port = free_port()
    sizes = ",".join(str(n) for n in WATCHED_BYTES)
    traffic = watching(["-c", TRAFFIC, str(port), f"{speed:.0f}", sizes, *WATCHED], "feeding")
    try:
        toggled_figure("no view: the same Foxglove traffic beside the graph (a relayed server fed at the "
                       "graph's rate by a process of its own), that client", client_port=port)
    finally:
        stop(traffic)
    toggled_figure("no view, no client: the blocks laid on an unwatched run (the method's null)",
                   "= 1 within its interval")
    rate, ratios = presence_toggled(args.toggled_seconds, args.block, speed)
    value, low, high = median_interval(ratios)
    figures.append(Figure(
        "bench_view", "maglev up --view, no client: the view in and out of the graph's executor", value,
        "x without", "blocks of the same run without it (= 1)", 1.0, goal=">= 0.95",
        note=f"median of {len(ratios)} present blocks' ratios, 95 % interval {low:.3f}-{high:.3f}; the run: "
             f"{rate:,.0f} samples/s; its start (server process, first discovery) is in the pairs below"))

    idle_in, idle_beside, bare = Way(), Way(), Way()
    for _ in range(args.runs):
        idle_in.pair(args.seconds, lambda: view_idle_in_graph(args.seconds))
        idle_beside.pair(args.seconds, lambda: view_idle_beside(args.seconds))
        bare.pair(args.seconds, lambda: bare_subscribed(args.seconds))
    received = ", ".join(f"{t} {n:,}" for t, n in bare.received.items())
    for name, way, goal, note in (
        ("maglev up --view, no client (pairs of runs)", idle_in, ">= 0.95", "an idle view reads nothing"),
        ("maglev view beside the graph, no client (pairs of runs)", idle_beside, ">= 0.95",
         "an idle view reads nothing"),
        ("a bare rclpy subscriber beside the graph (no Foxglove), the layout's 5 topics (pairs of runs)", bare, "",
         f"what any DDS reader costs; it received {sum(bare.received.values()):,} messages ({received})"),
    ):
        figures.append(Figure("bench_view", name, way.ratio, "x unwatched",
                              "the same graph unwatched, next to it (= 1)", 1.0, goal=goal,
                              note=f"{way.note()}; {note}"))
    return figures


if __name__ == "__main__":
    print_table(main())
