"""``maglev bag play``: a recorded bag republished onto the domain, subscribed by a real rclpy node."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rosgraph_msgs.msg import Clock

from maglev_experiments.bags import BagRecorder, maglev_typestore
from maglev_experiments.bags.playback import BagPlayback
from maglev_experiments.bags.recorder import leading_stamp_ns
from maglev_experiments.bags.typestore import GAP_MEASUREMENT
from maglev_experiments.nodes.player import BagPlayer, PlayOptions
from maglev_plant.graph_contract import CLOCK, DATA_QOS, GAP
from maglev_plant.ros_spin import close_graph, make_executor, spin_until

STORE = maglev_typestore()
N = 40
DT_NS = 5_000_000  # 200 Hz: a 0.195 s bag


def gap_cdr(k: int, stamp_ns: int) -> bytes:
    t = STORE.types["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
    header = STORE.types["std_msgs/msg/Header"](stamp=t, frame_id="")
    msg = STORE.types[GAP_MEASUREMENT](header=header, sample_index=k, gap_m=np.array([5e-3 + k * 1e-6]),
                                       in_range=np.array([True]))
    return bytes(STORE.serialize_cdr(msg, GAP_MEASUREMENT))


def small_bag(path: Path, *, n: int = N, dt_ns: int = DT_NS) -> list[bytes]:
    """A plant-time bag of ``n`` gap samples and no /clock (the player generates it); their bytes."""
    sent = [gap_cdr(k, k * dt_ns) for k in range(n)]
    with BagRecorder(path, log_time="plant") as rec:
        rec.add_topic("/gap", GAP_MEASUREMENT, plant_stamp_of=leading_stamp_ns)
        listener = rec.inbox("/gap", GAP_MEASUREMENT)
        for data in sent:
            listener(data)
    return sent


class Listener:
    """A node on /gap (raw) and /clock, recording what arrives in arrival order."""

    def __init__(self, context) -> None:
        self.node = rclpy.create_node("play_listener", context=context)
        self.arrived: list[tuple[str, bytes | int]] = []
        self.node.create_subscription(GAP.msg_type, "/gap", lambda d: self.arrived.append(("/gap", d)), DATA_QOS,
                                      raw=True)
        self.node.create_subscription(Clock, CLOCK.name, self._on_clock, DATA_QOS)

    def _on_clock(self, msg: Clock) -> None:
        self.arrived.append(("/clock", msg.clock.sec * 10**9 + msg.clock.nanosec))

    def of(self, topic: str) -> list:
        return [v for t, v in self.arrived if t == topic]


def play_in_thread(player: BagPlayer, options: PlayOptions, stop: threading.Event) -> tuple[threading.Thread, dict]:
    out: dict = {}
    thread = threading.Thread(target=lambda: out.update(report=player.play(options, stop)), daemon=True)
    thread.start()
    return thread, out


@pytest.mark.parametrize("rate", [1.0, 2.0])
def test_messages_arrive_in_order_with_recorded_bytes_and_clock(ros_context, tmp_path, rate) -> None:
    sent = small_bag(tmp_path / "bag")
    listener = Listener(ros_context)
    player = BagPlayer(BagPlayback(tmp_path / "bag"), context=ros_context)
    executor = make_executor(ros_context)
    executor.add_node(listener.node)
    stop = threading.Event()
    thread, out = play_in_thread(player, PlayOptions(rate=rate, wait_for_subscribers=1), stop)
    try:
        assert spin_until(executor, lambda: len(listener.of("/gap")) == N and len(listener.of("/clock")) == N,
                          timeout_s=30.0)
        thread.join(timeout=10.0)
        assert not thread.is_alive()
    finally:
        stop.set()
        thread.join(timeout=5.0)
        close_graph(executor, [listener.node, player])
    assert listener.of("/gap") == sent, "every message, in order, as the recorded bytes"
    assert listener.of("/clock") == [k * DT_NS for k in range(N)], "/clock generated from the log times"
    report = out["report"]
    assert report.messages == 2 * N and report.topics == {"/gap": N, "/clock": N} and not report.stopped
    assert report.generated_clock and report.log_time == "plant"
    span_s = (N - 1) * DT_NS * 1e-9
    assert report.duration_s == pytest.approx(span_s)
    assert report.scheduled_wall_s == pytest.approx(span_s / rate)  # --rate 2: half the wall span
    # never before its due time (up to the player's slack): a bound that a slow machine cannot break
    assert report.wall_s >= report.scheduled_wall_s - 0.001


def test_stop_ends_a_playback_promptly(ros_context, tmp_path) -> None:
    small_bag(tmp_path / "slow", n=3, dt_ns=100 * 10**9)  # 100 s between samples
    listener = Listener(ros_context)
    player = BagPlayer(BagPlayback(tmp_path / "slow", clock=False), context=ros_context)
    executor = make_executor(ros_context)
    executor.add_node(listener.node)
    stop = threading.Event()
    thread, out = play_in_thread(player, PlayOptions(wait_for_subscribers=1), stop)
    try:
        assert spin_until(executor, lambda: len(listener.of("/gap")) == 1, timeout_s=30.0)
        stop.set()
        thread.join(timeout=5.0)
        assert not thread.is_alive(), "the wait for the next message ends with the stop"
    finally:
        stop.set()
        thread.join(timeout=5.0)
        close_graph(executor, [listener.node, player])
    assert out["report"].stopped and out["report"].messages == 1


def test_cli_play_stops_on_sigterm_with_a_json_report(ros_context, tmp_path) -> None:
    small_bag(tmp_path / "slow", n=3, dt_ns=100 * 10**9)
    listener = Listener(ros_context)
    executor = make_executor(ros_context)
    executor.add_node(listener.node)
    cmd = [sys.executable, "-m", "maglev_experiments.cli.main", "bag", "play", str(tmp_path / "slow"), "--json",
           "--rate", "1", "--wait-for-subscribers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        assert spin_until(executor, lambda: len(listener.of("/gap")) == 1 or proc.poll() is not None,
                          timeout_s=60.0)
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        close_graph(executor, [listener.node])
    assert proc.returncode == 0, err
    report = json.loads(out)
    assert report["stopped"] and report["messages"] == 2  # the first sample and its generated /clock
    assert report["rate"] == 1.0 and report["topics"] == {"/clock": 1, "/gap": 1}
