"""Microseconds per message: maglev_plant.wire codecs vs rclpy serialize/deserialize_message.

For GapMeasurement, CoilCurrent and CoilCommand with 1 and 5 channels, times (best of
``--repeat``) ``WireCodec.encode`` (by field name, stamp in ns), ``encode_values`` (a tuple) and
``decode``; against ``serialize_message`` of a prebuilt message, building the message plus
``serialize_message`` (what a node publishing message objects pays), and ``deserialize_message``.
Run briefly (a few seconds):

    source scripts/env.sh && python bench/bench_wire.py
"""

from __future__ import annotations

import argparse
import json
import timeit
from collections.abc import Callable

from builtin_interfaces.msg import Time
from maglev_interfaces.msg import CoilCommand, CoilCurrent, GapMeasurement
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header

from maglev_plant.wire import WireCodec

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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=2_000, help="calls per timing")
    parser.add_argument("--repeat", type=int, default=5, help="best of this many timings")
    args, _ = parser.parse_known_args(argv)
    timing = {"number": args.number, "repeat": args.repeat}
    rows = []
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

            rows.append({
                "type": cls.__name__,
                "channels": n,
                "bytes": len(data),
                "wire_encode_us": _us(encode, **timing),
                "wire_encode_values_us": _us(lambda v=values, c=codec: c.encode_values(v), **timing),
                "wire_decode_us": _us(lambda d=data, c=codec: c.decode(d), **timing),
                "rclpy_serialize_us": _us(lambda m=msg: serialize_message(m), **timing),
                "rclpy_build_serialize_us": _us(build_and_serialize, **timing),
                "rclpy_deserialize_us": _us(lambda d=data, c=cls: deserialize_message(d, c), **timing),
            })  # fmt: skip
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
