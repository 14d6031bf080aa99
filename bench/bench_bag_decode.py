"""Messages/s from a bag into numpy arrays: bulk CDR decode vs rosbags' per-message deserialize.

Writes a bag of GapMeasurement (/gap, 1 sensor) and CoilCurrent (/coil_current, 1 coil) messages,
then times (1) :func:`maglev_experiments.bags.read_topic_arrays` on each topic and (2) rosbags
``AnyReader.messages`` + ``deserialize`` on the first ``--ref-messages`` gap messages (the
reference is slow, so it is timed on a subset and reported per message); each bulk decode is a
figure against the reference. Run briefly:

    PYTHONPATH=ros_ws/src/maglev_experiments python bench/bench_bag_decode.py --messages 200000
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from maglev_experiments.bags import read_topic_arrays, write_arrays_bag

from figures import Figure, print_table


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=200_000, help="messages per topic")
    parser.add_argument("--ref-messages", type=int, default=20_000, help="messages for the rosbags reference")
    parser.add_argument("--repeat", type=int, default=3, help="bulk timing: best of this many")
    parser.add_argument("--json", action="store_true", help="also print the measurements as JSON")
    args = parser.parse_args(argv)
    n = args.messages
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bench"
        t = np.arange(n, dtype=np.int64) * 1_000_000
        t_write = time.perf_counter()
        write_arrays_bag(bag, stamps_ns=t, gap_m=5e-3 + 1e-4 * np.sin(t * 1e-8), current_a=np.ones(n))
        t_write = time.perf_counter() - t_write
        result: dict[str, float | int] = {"messages_per_topic": n, "write_s": round(t_write, 3)}
        for topic, field in (("/gap", "gap_m"), ("/coil_current", "current_a")):
            best = float("inf")
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                arrays = read_topic_arrays(bag, topic)
                best = min(best, time.perf_counter() - t0)
            assert arrays.fields[field].shape == (n, 1)
            result[f"bulk_{topic.strip('/')}_msgs_per_s"] = round(n / best)
        m = min(args.ref_messages, n)
        t0 = time.perf_counter()
        with AnyReader([bag]) as reader:
            conns = [c for c in reader.connections if c.topic == "/gap"]
            values = np.empty(m)
            for k, (conn, _, raw) in enumerate(reader.messages(connections=conns)):
                if k == m:
                    break
                values[k] = reader.deserialize(raw, conn.msgtype).gap_m[0]  # type: ignore[attr-defined]
        ref = time.perf_counter() - t0
        result["rosbags_deserialize_msgs_per_s"] = round(m / ref)
        result["speedup_gap"] = round(
            result["bulk_gap_msgs_per_s"] / result["rosbags_deserialize_msgs_per_s"], 1
        )
        if args.json:
            print(json.dumps(result))
    reference = f"rosbags AnyReader.messages + deserialize, /gap (first {m:,} messages)"
    note = f"{n:,} messages per topic; bag written in {t_write:.2f} s"
    return [
        Figure("bench_bag_decode", f"read_topic_arrays {topic} (bulk CDR decode, best of {args.repeat})",
               float(result[f"bulk_{topic.strip('/')}_msgs_per_s"]), "messages/s", reference,
               float(result["rosbags_deserialize_msgs_per_s"]), note=note)
        for topic in ("/gap", "/coil_current")
    ]


if __name__ == "__main__":
    figures = main()
    if "--json" not in sys.argv[1:]:
        print_table(figures)
