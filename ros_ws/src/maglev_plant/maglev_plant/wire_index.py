"""Read ``sample_index`` straight from a serialized per-sample message (no decode).

Every per-sample message of the graph (:data:`maglev_plant.graph_contract.PER_SAMPLE_TYPES`)
starts with ``std_msgs/Header header`` then ``uint64 sample_index``. In little-endian XCDR1 (see
``maglev_plant.wire``) that is: the 4-byte encapsulation header, ``int32 sec`` and ``uint32
nanosec``, the ``frame_id`` length prefix ``n`` (counting the NUL) and its bytes, then
``sample_index`` aligned to 8 bytes from byte 4: the place :mod:`maglev_plant.cdr` gives it (the
test reads it from the codec's bytes for every frame id length), written out here because this
runs once per received sample.
"""

from __future__ import annotations

import struct

_HEAD = struct.Struct("<iII")  # header.stamp sec, nanosec, frame_id length (at byte 4)
_U64 = struct.Struct("<Q")


class CdrIndexError(ValueError):
    """``data`` is too short to hold a header and ``sample_index``."""


def sample_index_of(data: bytes | memoryview) -> int:
    """``sample_index`` of a serialized per-sample message (see the module docstring)."""
    try:
        n = _HEAD.unpack_from(data, 4)[2]
        rel = 12 + n
        return _U64.unpack_from(data, 4 + rel + (-rel % 8))[0]
    except struct.error as exc:
        raise CdrIndexError(f"data: {len(data)} bytes hold no header and sample_index ({exc})") from None

