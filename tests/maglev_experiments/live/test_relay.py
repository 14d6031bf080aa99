"""The relayed bridge (a Foxglove server in a process of its own), ROS-free: what a real WebSocket
client sees, thinning in the server's process, and that the process never outlives its owner."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from maglev_experiments.bags.playback import clock_cdr
from maglev_experiments.bags.typestore import maglev_typestore, message_definition
from maglev_experiments.live import relay
from maglev_experiments.live.client import FoxgloveClient
from maglev_experiments.live.relay import RelayedBridge

CLOCK = "rosgraph_msgs/msg/Clock"
STATUS = "std_msgs/msg/String"
TIMEOUT_S = 30.0


def advertise_clock(bridge: RelayedBridge) -> None:
    bridge.advertise("/clock", CLOCK, message_definition(maglev_typestore(), CLOCK)[0])


def subscribed(bridge: RelayedBridge, changed: threading.Event, client: FoxgloveClient, *topics: str) -> None:
    assert client.wait_for(lambda c: set(topics) <= c.channels.keys(), TIMEOUT_S), client.channels.keys()
    client.subscribe(*topics)
    wanted_becomes(bridge, changed, set(topics))


def wanted_becomes(bridge: RelayedBridge, changed: threading.Event, topics: set[str]) -> None:
    """Wait on ``on_demand`` until the bridge says ``topics`` are wanted."""
    deadline = time.monotonic() + TIMEOUT_S
    while bridge.wanted() != topics:  # (each subscription is its own change)
        assert changed.wait(max(0.0, deadline - time.monotonic())), bridge.wanted()
        changed.clear()


def test_stamped_messages_go_out_untouched_at_their_stamp_and_the_time_after_them() -> None:
    changed = threading.Event()
    with RelayedBridge(port=0, on_demand=changed.set) as bridge:
        advertise_clock(bridge)
        bridge.advertise("/status", STATUS, message_definition(maglev_typestore(), STATUS)[0])
        with FoxgloveClient.open(bridge.port) as client:
            assert client.channels.keys() <= {"/clock", "/status"}
            subscribed(bridge, changed, client, "/clock", "/status")
            stamps = [1_000_000_000 + k * 1_000_000 for k in range(500)]
            send = bridge.stamped_sender("/clock")
            for t in stamps:
                send(clock_cdr(t))
            status = maglev_typestore().serialize_cdr(maglev_typestore().types[STATUS](data="held"), STATUS)
            bridge.sender("/status")(status, 42)  # (no stamp of its own: logged at the time given)
            bridge.set_time(stamps[-1])
            assert client.wait_for(lambda c: len(c.of("/clock")) == len(stamps) and c.of("/status")
                                   and c.times_ns, TIMEOUT_S)
        assert client.of("/clock") == [(t, clock_cdr(t)) for t in stamps]  # every one, in order, as sent
        assert client.of("/status") == [(42, bytes(status))]
        assert client.times_ns[-1] == stamps[-1]
    assert bridge.forwarded == len(stamps) + 1  # what the server sent, once it ended
    assert bridge._proc.poll() == 0  # (closed: its process ended, by itself)


def test_an_unsubscribed_client_gets_nothing_more_and_a_new_subscription_starts_afresh() -> None:
    changed = threading.Event()
    with RelayedBridge(port=0, on_demand=changed.set, flush_period_s=None) as bridge:  # (flushed by hand)
        advertise_clock(bridge)
        send = bridge.stamped_sender("/clock")
        with FoxgloveClient.open(bridge.port) as client:
            subscribed(bridge, changed, client, "/clock")
            watched = [clock_cdr(k * 10**6) for k in range(100)]
            for data in watched:
                send(data)
            bridge.flush()
            assert client.wait_for(lambda c: len(c.of("/clock")) == len(watched), TIMEOUT_S)
            client.unsubscribe()
            assert client.subscribed == []
            wanted_becomes(bridge, changed, set())  # on_demand: nobody watches now
            for k in range(100, 200):  # relayed (or dropped first), but to nobody
                send(clock_cdr(k * 10**6))
            bridge.flush()
            client.subscribe("/clock")
            wanted_becomes(bridge, changed, {"/clock"})
            again = [clock_cdr(k * 10**6) for k in range(200, 300)]
            for data in again:
                send(data)
            bridge.flush()
            assert client.wait_for(lambda c: c.of("/clock")[-1][1] == again[-1], TIMEOUT_S)
    assert [data for _, data in client.of("/clock")] == watched + again


def test_a_batch_larger_than_the_pipe_is_written_over_the_next_flushes_whole_and_in_order() -> None:
    changed = threading.Event()
    with RelayedBridge(port=0, on_demand=changed.set, flush_period_s=None) as bridge:  # (flushed by hand)
        advertise_clock(bridge)
        with FoxgloveClient.open(bridge.port) as client:
            subscribed(bridge, changed, client, "/clock")
            stamps = [k * 1_000_000 for k in range(8000)]
            padding = bytes(3 * relay.PIPE_BYTES // len(stamps))  # (the batch: three times the pipe's buffer)
            send = bridge.stamped_sender("/clock")
            for t in stamps:
                send(clock_cdr(t) + padding)
            os.kill(bridge._proc.pid, signal.SIGSTOP)  # (the server reads nothing while the batch is written)
            try:
                assert bridge.flush() == len(stamps)  # returns: the pipe never blocks the rig's thread
                assert bridge._head_started and bridge.forwarded == 0  # it took a part, the rest waits
            finally:
                os.kill(bridge._proc.pid, signal.SIGCONT)
            deadline = time.monotonic() + TIMEOUT_S
            while len(client.of("/clock")) < len(stamps) and time.monotonic() < deadline:
                bridge.flush()  # (nothing new: what waits goes on)
                client.pump(0.05)
            assert not bridge._batches and bridge.dropped == 0
        assert client.of("/clock") == [(t, clock_cdr(t) + padding) for t in stamps]


def test_the_server_process_thins_to_one_message_per_interval_of_log_time() -> None:
    changed = threading.Event()
    with RelayedBridge(port=0, on_demand=changed.set, max_rate_hz=50.0) as bridge:
        advertise_clock(bridge)
        with FoxgloveClient.open(bridge.port) as client:
            subscribed(bridge, changed, client, "/clock")
            send = bridge.stamped_sender("/clock")
            for k in range(1001):  # 1 s at 1 kHz, and the first message of the next second
                send(clock_cdr(k * 1_000_000))
            # (a channel's messages come in order: the last one kept says that all before it came)
            assert client.wait_for(lambda c: c.of("/clock") and c.of("/clock")[-1][0] == 10**9, TIMEOUT_S)
    assert [t for t, _ in client.of("/clock")] == [k * 20_000_000 for k in range(51)]


def test_bad_arguments_are_refused_by_name_and_a_port_in_use_with_the_servers_reason() -> None:
    with pytest.raises(ValueError, match=r"^port:"):
        RelayedBridge(port=70000)
    with pytest.raises(ValueError, match=r"^max_rate_hz:"):
        RelayedBridge(port=0, max_rate_hz=float("nan"))
    with RelayedBridge(port=0) as bridge, pytest.raises(RuntimeError, match="bind"):
        RelayedBridge(port=bridge.port)


def test_the_server_process_ends_with_its_owner_even_when_the_owner_is_killed() -> None:
    owner_code = textwrap.dedent("""
        import sys, time
        from maglev_experiments.live.relay import RelayedBridge
        bridge = RelayedBridge(port=0)
        print(bridge._proc.pid, flush=True)
        time.sleep(600)
    """)
    owner = subprocess.Popen([sys.executable, "-c", owner_code], stdout=subprocess.PIPE, text=True)
    try:
        assert owner.stdout is not None
        server_pid = int(owner.stdout.readline())
        os.kill(owner.pid, signal.SIGKILL)  # no close, no clean-up: the pipe ends and the kernel says so
        owner.wait(TIMEOUT_S)
        deadline = time.monotonic() + TIMEOUT_S
        while os.path.exists(f"/proc/{server_pid}") and time.monotonic() < deadline:
            time.sleep(0.05)  # (not our child: nothing to wait on but its /proc entry)
        assert not os.path.exists(f"/proc/{server_pid}"), f"the server's process {server_pid} outlived its owner"
    finally:
        if owner.poll() is None:
            owner.kill()
            owner.wait()


def test_a_server_process_that_stops_reading_costs_a_bounded_queue_and_is_ended_on_close(monkeypatch) -> None:
    monkeypatch.setattr(relay, "STOP_TIMEOUT_S", 1.0)
    changed = threading.Event()
    bridge = RelayedBridge(port=0, on_demand=changed.set, flush_period_s=None)  # (flushed by hand)
    try:
        advertise_clock(bridge)
        with FoxgloveClient.open(bridge.port) as client:
            subscribed(bridge, changed, client, "/clock")
            os.kill(bridge._proc.pid, signal.SIGSTOP)  # a server that reads nothing more
            send = bridge.stamped_sender("/clock")
            batches, each = relay.BATCHES_KEPT + 40, 200  # far more than the pipe and the queue hold
            padding = bytes(relay.PIPE_BYTES // (4 * each))  # (a batch: a quarter of the pipe's buffer)
            for b in range(batches):
                for k in range(each):
                    send(clock_cdr(b * 10**9 + k * 10**6) + padding)
                bridge.flush()
            assert len(bridge._batches) <= relay.BATCHES_KEPT + 1  # (+ the one the pipe took a part of)
            assert bridge.dropped >= each * (batches - relay.BATCHES_KEPT - 10)  # the oldest went
        started = time.monotonic()
    finally:
        bridge.close()  # ends the stopped process (killed: it would never read to the end)
    assert time.monotonic() - started < 30.0 and bridge._proc.poll() is not None
