"""A recorder process killed with SIGKILL mid-run: ``maglev bag repair`` gives a readable bag."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import rclpy
from rosbags.highlevel import AnyReader

from maglev_experiments.nodes.forcing import ForcingNode
from maglev_experiments.protocols import HarmonicProtocol
from maglev_experiments.rig.graph import GraphOptions, run_graph
from maglev_plant.ros_spin import make_executor, spin_until

RATE_HZ = 1000.0


def _wait_for_recorder(ros_context, timeout_s: float = 30.0) -> bool:
    probe = rclpy.create_node("recorder_probe", context=ros_context)
    executor = make_executor(ros_context)
    executor.add_node(probe)
    try:
        return spin_until(executor, lambda: probe.count_subscribers("/gap") > 0, timeout_s=timeout_s)
    finally:
        executor.shutdown()
        probe.destroy_node()


def test_sigkill_then_repair_gives_a_readable_bag(tmp_path, ros_context) -> None:
    bag = tmp_path / "killed"
    recorder = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "maglev_experiments.nodes.recorder",
            "--ros-args",
            "-p",
            f"bag_dir:={bag}",
            "-p",
            "flush_period_s:=0.2",
            "--log-level",
            "warn",
        ]
    )
    try:
        assert _wait_for_recorder(ros_context), "the recorder process did not subscribe"
        mcap = bag / f"{bag.name}_0.mcap"
        killed_at: list[float] = []

        def kill_midway(t_s: float, total_s: float) -> None:
            # Once chunks and a tally of them are durable and the run is under way: SIGKILL, no chance to
            # clean up. (The tally follows its chunk; a kill between the two would leave no tally to check.)
            if killed_at or t_s <= 1.5:
                return
            if mcap.exists() and mcap.stat().st_size > 400_000 and b"maglev.accounting" in mcap.read_bytes():
                os.kill(recorder.pid, signal.SIGKILL)
                killed_at.append(t_s)
            else:  # hold the lock-step graph back (this runs in the plant's callback, once a sample) until
                time.sleep(0.02)  # the recorder, another process, has caught up: the kill waits on that, not on luck

        protocol = HarmonicProtocol(freq_hz=12.0, n_periods=48)
        run = run_graph(
            GraphOptions(rate_hz=RATE_HZ, duration_s=4.0, record_gaps=False),
            extra_nodes=lambda ctx: [ForcingNode(protocol, RATE_HZ, context=ctx)],
            domain_id=int(os.environ["ROS_DOMAIN_ID"]),
            on_progress=kill_midway,
        )
        assert killed_at and run.samples == 4000
        assert recorder.wait(timeout=10) == -signal.SIGKILL
    finally:
        if recorder.poll() is None:
            recorder.kill()
    assert not (bag / "metadata.yaml").exists()  # a killed recording never wrote its summary
    repair = subprocess.run(
        [sys.executable, "-m", "maglev_experiments.cli.main", "bag", "repair", str(bag), "--json"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert repair.returncode == 0, repair.stderr
    report = json.loads(repair.stdout)
    assert report["repaired"] and report["accounting"]["recovered_at_least_tally"]
    with AnyReader([bag]) as reader:
        conns = {c.topic: c for c in reader.connections}
        gaps = [
            reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=[conns["/gap"]])
        ]
    index = np.array([g.sample_index for g in gaps])
    # The kill comes once the bag holds more than 400 kB and a tally: two or three chunks of about 0.2 s
    # (flush_period_s) each, the last maybe cut. At least the first whole chunk must come back: 150
    # gaps leaves room for a chunk closed by size. (It asked for 500 before: two or three whole chunks
    # at the moment of the kill was a coin flip, and the soak hit 383.)
    assert report["recovered"]["/gap"] == len(gaps) >= 150
    assert index[-1] < 4000  # the tail after the kill is gone ...
    unique = np.unique(index)
    np.testing.assert_array_equal(unique, np.arange(unique[0], unique[-1] + 1))  # ... the rest has no hole
