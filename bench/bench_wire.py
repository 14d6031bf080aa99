"""Microseconds per message: maglev_plant.wire codecs vs rclpy serialize/deserialize_message.

For GapMeasurement, CoilCurrent and CoilCommand with 1 and 5 channels, times (best of
``--repeat``) ``WireCodec.encode`` (by field name, stamp in ns), ``encode_values`` (a tuple) and
``decode``; against ``serialize_message`` of a prebuilt message, building the message plus
``serialize_message`` (what a node publishing message objects pays), and ``deserialize_message``:
each codec call is a figure against its rclpy counterpart (``--json``: every timing as well, one JSON
line per type and channel count). Run briefly (a few seconds):

    source scripts/env.sh && python bench/bench_wire.py
"""

from __future__ import annotations

import argparse
import json
import sys
import timeit
from collections.abc import Callable
from typing import Any

from builtin_interfaces.msg import Time
from maglev_interfaces.msg import CoilCommand, CoilCurrent, GapMeasurement
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header

from maglev_plant.wire import WireCodec

from figures import Figure, print_table

STAMP_NS = 12_345_678_901


def _fields(cls: type, n: int) -> dict[str, object]:
    """Per-type hot-path fields (sequences of ``n`` channels) as a node would publish them."""
    values = [5e-3 + 1e-5 * k for k in range(n)]
    return {
        GapMeasurement: {"sample_index": 123_456, "gap_m": values, "in_range": [True] * n},
        CoilCurrent: {"sample_index": 123_456, "current_a": values},
        CoilCommand: {"sample_index": 123_456, "mode": CoilCommand.MODE_CURRENT, "value": values},
    }[cls]


def _us(fn: Callable[[], object], number: int, repeat: int) -> float:
    return round(min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6, 3)


#: (figure, its rclpy baseline, name of each in the table): the encoders against serialize_message.
PAIRS = (
    ("wire_encode_us", "rclpy_build_serialize_us", "WireCodec.encode (fields, stamp ns)",
     "message built + serialize_message"),
    ("wire_encode_values_us", "rclpy_serialize_us", "WireCodec.encode_values (tuple)",
     "serialize_message (prebuilt message)"),
    ("wire_decode_us", "rclpy_deserialize_us", "WireCodec.decode", "deserialize_message"),
)


def main(argv: list[str] | None = None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=2_000, help="calls per timing")
    parser.add_argument("--repeat", type=int, default=5, help="best of this many timings")
    parser.add_argument("--json", action="store_true", help="also print the measurements as JSON lines")
    args, _ = parser.parse_known_args(argv)
    timing = {"number": args.number, "repeat": args.repeat}
    rows: list[dict[str, Any]] = []
    for cls in (GapMeasurement, CoilCurrent, CoilCommand):
        codec = WireCodec(cls)
        for n in (1, 5):
            fields = _fields(cls, n)
            data = codec.encode(STAMP_NS, **fields)
            values = codec.decode(data)
            msg = deserialize_message(data, cls)
            assert deserialize_message(codec.encode_values(values), cls) == msg

            def build_and_serialize(fields: dict = fields, cls: type = cls) -> bytes:
                sec, nanosec = divmod(STAMP_NS, 1_000_000_000)
                header = Header(stamp=Time(sec=sec, nanosec=nanosec))
                return serialize_message(cls(header=header, **fields))

            def encode(fields: dict = fields, codec: WireCodec = codec) -> bytes:
                return codec.encode(STAMP_NS, **fields)

            def encode_values(v: tuple = values, c: WireCodec = codec) -> bytes:
                return c.encode_values(v)

            def decode(d: bytes = data, c: WireCodec = codec) -> tuple:
                return c.decode(d)

            def serialize(m: object = msg) -> bytes:
                return serialize_message(m)

            def deserialize(d: bytes = data, c: type = cls) -> object:
                return deserialize_message(d, c)

            rows.append({
                "type": cls.__name__,
                "channels": n,
                "bytes": len(data),
                "wire_encode_us": _us(encode, **timing),
                "wire_encode_values_us": _us(encode_values, **timing),
                "wire_decode_us": _us(decode, **timing),
                "rclpy_serialize_us": _us(serialize, **timing),
                "rclpy_build_serialize_us": _us(build_and_serialize, **timing),
                "rclpy_deserialize_us": _us(deserialize, **timing),
            })  # fmt: skip
    if args.json:
        for row in rows:
            print(json.dumps(row))
    return [
        Figure("bench_wire", f"{row['type']} x{row['channels']}: {name}", row[key], "µs/msg",
               f"rclpy {base_name}", row[base_key], note=f"{row['bytes']} bytes, best of {args.repeat}")
        for row in rows
        for key, base_key, name, base_name in PAIRS
    ]


if __name__ == "__main__":
    figures = main()
    if "--json" not in sys.argv[1:]:
        print_table(figures)
