"""``maglev view`` as a user runs it: a real process beside a running rig (or serving a bag), a real
WebSocket client speaking the Foxglove protocol, live samples decoded from the CDR it forwards."""

from __future__ import annotations

import contextlib
import json
import re
import selectors
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import rclpy
from node_processes import LOCKSTEP_RIG, START_TIMEOUT_S, python_module, stop_and_time

from maglev_experiments.bags import write_arrays_bag
from maglev_experiments.bags.playback import BagPlayback
from maglev_experiments.bags.typestore import GAP_MEASUREMENT, maglev_typestore
from maglev_experiments.live.client import FoxgloveClient


@contextlib.contextmanager
def serving(*argv: str) -> Iterator[tuple[subprocess.Popen, int]]:
    """``maglev ARGV``, a command that serves a view: the process and the port it announced; killed
    (by pid) at the end if the test left it running."""
    proc = subprocess.Popen(python_module("maglev_experiments.cli.main", *argv),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        yield proc, announced_port(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()


def running_view(*args: str) -> contextlib.AbstractContextManager[tuple[subprocess.Popen, int]]:
    """``maglev view --port 0 ARGS --json`` (:func:`serving`)."""
    return serving("view", "--port", "0", *args, "--json")


def announced_port(proc: subprocess.Popen) -> int:
    """The port of the ``serving ws://HOST:PORT`` line on the process's stderr."""
    assert proc.stderr is not None
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stderr, selectors.EVENT_READ)
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline and sel.select(timeout=deadline - time.monotonic()):
            line = proc.stderr.readline()
            found = re.search(r"serving ws://[\d.]+:(\d+)", line)
            if found:
                return int(found.group(1))
            if not line:  # the process ended before it served
                break
    proc.kill()
    out, err = proc.communicate()
    raise AssertionError(f"maglev view did not announce its port: {out} {err}")


def relay_servers_of(pid: int) -> list[int]:
    """The Foxglove server processes (``live.relay``) that process ``pid`` started and that run now."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            if ppid == pid and b"maglev_experiments.live.relay" in (entry / "cmdline").read_bytes():
                found.append(int(entry.name))
        except (OSError, ValueError, IndexError):  # (not a process, or one that ended meanwhile)
            continue
    return found


def assert_ended(pids: list[int]) -> None:
    """Each of ``pids`` ends within START_TIMEOUT_S (they are not our children: watch /proc)."""
    deadline = time.monotonic() + START_TIMEOUT_S
    while any(Path(f"/proc/{p}").exists() for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in pids if Path(f"/proc/{p}").exists()], f"left running: {pids}"


def finish(proc: subprocess.Popen) -> dict:
    """SIGTERM ``proc``; it must end at once with status 0 and its JSON report."""
    code, _ = stop_and_time(proc, signal.SIGTERM)  # (fails, with the stacks, if it outlives the deadline)
    out = proc.stdout.read() if proc.stdout is not None else ""
    assert code == 0, (code, out, proc.stderr.read() if proc.stderr is not None else "")
    return json.loads(out)


def test_view_beside_a_running_rig_forwards_live_gap_samples_in_plant_time(procs) -> None:
    procs.start("controller", *LOCKSTEP_RIG)
    procs.start("plant", *LOCKSTEP_RIG)
    with running_view() as (view, port):
        with FoxgloveClient.open(port) as client:
            assert client.wait_for(lambda c: {"/gap", "/clock", "/coil_command"} <= c.channels.keys(),
                                   START_TIMEOUT_S), client.channels.keys()
            assert client.channels["/gap"]["schemaName"] == GAP_MEASUREMENT
            client.subscribe("/gap", "/clock")
            got = client.wait_for(lambda c: len(c.of("/gap")) >= 200 and c.times_ns, START_TIMEOUT_S)
            if not got:
                view.kill()
                raise AssertionError(f"gap {len(client.of('/gap'))}, clock {len(client.of('/clock'))}, times "
                                     f"{len(client.times_ns)}, closed {client.closed}; view: {view.communicate()}")
        report = finish(view)
    store = maglev_typestore()
    samples = [(t, store.deserialize_cdr(data, GAP_MEASUREMENT)) for t, data in client.of("/gap")]
    index = np.array([m.sample_index for _, m in samples])
    # in order: best effort may drop one, never reorders (a lock-step plant re-sends a sample nobody answered)
    assert np.all(np.diff(index) >= 0) and index[-1] > index[0]
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in samples])
    log_ns = np.array([t for t, _ in samples])
    assert np.allclose(stamps, index * 1_000_000)  # the plant's own time: 1 kHz samples
    # log time is plant time from /clock (the latest one the view has heard), not the wall clock
    assert np.all(np.abs(log_ns - stamps) <= 50_000_000), np.abs(log_ns - stamps).max()
    gaps = np.array([m.gap_m[0] for _, m in samples])
    assert np.all((gaps > 1e-3) & (gaps < 2e-2))  # a levitating ball, in m
    # the clients' clock is plant time too (not the wall clock's 1.8e18 ns), and never runs back; it may
    # lead the gap samples taken so far by what /clock's reader got ahead of gap's
    times = np.array(client.times_ns)
    assert np.all(np.diff(times) >= 0) and times.max() <= stamps.max() + 1_000_000_000
    assert {"/gap", "/clock", "/coil_command", "/coil_current"} <= set(report["topics"])
    assert report["forwarded"] >= len(samples) and report["stopped"] and not report["skipped"]


def test_view_serves_a_bag_at_its_recorded_speed_with_the_recorded_bytes(tmp_path) -> None:
    n = 400
    stamps = 10**9 + np.arange(n, dtype=np.int64) * 1_000_000  # 0.4 s of plant time at 1 kHz
    gap = 5e-3 + 1e-4 * np.sin(np.arange(n) / 20.0)
    write_arrays_bag(tmp_path / "bag", stamps_ns=stamps, gap_m=gap)
    recorded = [(m.log_time_ns, m.data) for m in BagPlayback(tmp_path / "bag").messages() if m.topic == "/gap"]
    with running_view("--bag", str(tmp_path / "bag"), "--rate", "4") as (view, port):
        with FoxgloveClient.open(port) as client:
            assert client.wait_for(lambda c: "/gap" in c.channels and "/clock" in c.channels, START_TIMEOUT_S)
            client.subscribe("/gap", "/clock")  # the bag starts playing now
            ended = client.wait_for(lambda c: len(c.of("/gap")) == n and c.times_ns
                                    and c.times_ns[-1] == stamps[-1], START_TIMEOUT_S)  # the bag's end time
        report = finish(view)  # (after its end the server stays up until stopped)
    assert ended, (len(client.of("/gap")), client.times_ns[-3:])
    assert client.of("/gap") == recorded  # every message, in order, its bytes and log time as recorded
    assert report["mode"] == "bag" and report["topics"]["/gap"] == n
    assert report["stopped"] is False  # the bag had played to its end before the stop
    assert report["rate"] == 4.0 and report["scheduled_wall_s"] == pytest.approx(report["duration_s"] / 4)
    assert report["duration_s"] == pytest.approx((n - 1) * 1e-3)


@pytest.mark.parametrize("max_rate_hz", [0.0, 50.0])
def test_up_with_a_view_serves_the_graph_from_its_own_process(max_rate_hz: float) -> None:
    """``maglev up --view``: the per-sample topics come from their publishers in the rig's process;
    ``--view-max-rate-hz`` thins them to one message per interval of plant time, only when asked."""
    with serving("up", "--view", "0", "--duration", "600", "--view-max-rate-hz", str(max_rate_hz),
                 "--json") as (up, port):
        servers = relay_servers_of(up.pid)
        assert len(servers) == 1  # the view's server: a process of its own, so it takes no GIL from the rig
        with FoxgloveClient.open(port) as client:
            assert client.wait_for(lambda c: "/gap" in c.channels, START_TIMEOUT_S), client.channels.keys()
            client.subscribe("/gap")
            assert client.wait_for(lambda c: len(c.of("/gap")) >= 200, START_TIMEOUT_S)
        report = finish(up)
        assert_ended(servers)
    store = maglev_typestore()
    samples = [(t, store.deserialize_cdr(data, GAP_MEASUREMENT)) for t, data in client.of("/gap")]
    index = np.array([m.sample_index for _, m in samples])
    step = 1 if max_rate_hz == 0 else round(1000 / max_rate_hz)  # samples at 1 kHz per forwarded one
    assert np.all(np.diff(index) == step)  # in-process: every (kept) sample, none dropped, in order
    log_ns = np.array([t for t, _ in samples])
    assert np.array_equal(log_ns, index * 1_000_000)  # plant time: the sample's own stamp
    assert report["stopped"] and report["samples"] > index[-1]


def test_an_experiment_with_a_view_is_watched_live_from_its_own_process(tmp_path) -> None:
    """``maglev experiment --view``: the recorded run is served as it happens, from the process that
    runs it; a stop ends the experiment, its bag and the view's server."""
    bag = tmp_path / "bag"
    with serving("experiment", "harmonic", "--param", "freq_hz=12", "--param", "amplitude_n=0.05", "--param",
                 "duration_s=600", "--bag", str(bag), "--attach", "never", "--view", "0", "--no-analysis",
                 "--json") as (exp, port):
        servers = relay_servers_of(exp.pid)
        assert len(servers) == 1
        with FoxgloveClient.open(port) as client:
            assert client.wait_for(lambda c: {"/gap", "/force"} <= c.channels.keys(), START_TIMEOUT_S), \
                client.channels.keys()
            client.subscribe("/gap", "/force")
            assert client.wait_for(lambda c: len(c.of("/gap")) >= 200 and c.of("/force"), START_TIMEOUT_S)
        stop_and_time(exp, signal.SIGTERM)
        assert_ended(servers)
    store = maglev_typestore()
    index = np.array([store.deserialize_cdr(d, GAP_MEASUREMENT).sample_index for _, d in client.of("/gap")])
    assert np.all(np.diff(index) == 1)  # every sample from the moment it subscribed, in order
    recorded = {m.data for m in BagPlayback(bag).messages() if m.topic == "/gap"}
    assert {d for _, d in client.of("/gap")} <= recorded  # what was watched is what was recorded


@pytest.mark.parametrize("server_process", [False, True])
def test_a_view_in_a_graph_goes_with_the_graph(server_process: bool) -> None:
    """A view node among a graph's nodes stops its server and its thread when the graph is torn down
    (``close_graph`` calls ``on_exit``): graph after graph in one process left servers behind. A
    server in a process of its own (``maglev up --view``'s) ends with the graph too."""
    import threading

    from maglev_experiments.live.bridge import FoxgloveBridge
    from maglev_experiments.nodes.view import ViewNode
    from maglev_experiments.rig.graph import GraphOptions, run_graph

    views: list[ViewNode] = []

    def view(context):
        views.append(ViewNode(port=0, context=context, server_process=server_process))
        return views[-1:]

    for _ in range(2):
        run = run_graph(GraphOptions(duration_s=0.2), extra_nodes=view)  # (a view forces nothing: no wait)
        assert run.samples >= 200 and not run.faulted
    assert not [t for t in threading.enumerate() if t.name.startswith("foxglove-")]
    if server_process:
        assert all(v.bridge._proc.poll() == 0 for v in views)  # ended by itself, when its pipe closed
    for v in views:  # its port is free again
        FoxgloveBridge(port=v.bridge.port).close()


def test_a_silent_subscription_with_publishers_is_made_again(ros_context) -> None:
    """A watched per-sample topic whose publisher is matched but whose subscription hears nothing
    gets a new subscription (a subscription made while the executor spun once never delivered)."""
    from maglev_interfaces.msg import GapMeasurement

    from maglev_experiments.nodes.view import ViewNode
    from maglev_plant.ros_spin import make_executor, spin_until

    view = ViewNode(port=0, context=ros_context)
    quiet = rclpy.create_node("quiet_plant", context=ros_context)
    quiet.create_publisher(GapMeasurement, "/gap", 10)  # matched, never publishes
    executor = make_executor(ros_context)
    executor.add_node(view)
    executor.add_node(quiet)
    try:
        assert spin_until(executor, lambda: "/gap" in view.bridge.advertised, timeout_s=START_TIMEOUT_S)
        with FoxgloveClient.open(view.bridge.port) as client:
            assert client.wait_for(lambda c: "/gap" in c.channels, START_TIMEOUT_S)
            client.subscribe("/gap")
            assert spin_until(executor, lambda: "/gap" in view._renewed, timeout_s=START_TIMEOUT_S)
            assert "/gap" in view.watched  # subscribed again, not dropped
    finally:
        executor.remove_node(view)
        executor.remove_node(quiet)
        executor.shutdown()
        view.close()
        quiet.destroy_node()
