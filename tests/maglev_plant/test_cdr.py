"""The CDR layout engine on layouts worked out by hand (XCDR1: alignment from byte 4, lengths, empty sequences)."""

from __future__ import annotations

import struct

import pytest

from maglev_plant.cdr import Field, Slot, place, signature_of
from maglev_plant.errors import WireFormatError

# std_msgs/Header, uint64 sample_index, float64[] gap_m
SAMPLE = (
    Field("header.stamp.sec", "prim", "int32", "i", 4),
    Field("header.stamp.nanosec", "prim", "uint32", "I", 4),
    Field("header.frame_id", "string", "string"),
    Field("sample_index", "prim", "uint64", "Q", 8),
    Field("gap_m", "seq", "sequence<double>", "d", 8),
)


def _sample_bytes(order: str, frame: bytes, gaps: tuple[float, ...]) -> bytes:
    head = b"\x00\x01\x00\x00" if order == "<" else b"\x00\x00\x00\x00"
    body = struct.pack(f"{order}iII", 3, 4, len(frame) + 1) + frame + b"\x00"
    body += b"\x00" * (-len(body) % 8) + struct.pack(f"{order}Q", 99)
    body += struct.pack(f"{order}I", len(gaps))
    if gaps:
        body += b"\x00" * (-len(body) % 8) + struct.pack(f"{order}{len(gaps)}d", *gaps)
    return head + body


def test_offsets_of_a_sample_message_by_hand() -> None:
    slots, size = place(SAMPLE, (2, 2))  # frame id "ab", two gaps
    # sec 4, nanosec 8, frame prefix 12, "ab\0" 16-18, sample_index aligned to 8 from byte 4: 20,
    # the sequence prefix 28, its doubles aligned to 8 from byte 4: 36, end 52
    assert slots == (Slot(4), Slot(8), Slot(16, 2, 12), Slot(20), Slot(36, 2, 28))
    assert size == 52
    empty, size = place(SAMPLE, (2, 0))
    assert empty[4] == Slot(32, 0, 28) and size == 32  # an empty sequence is not aligned
    zero, _ = place(SAMPLE, (-1, 0))
    assert zero[2] == Slot(None, 0, 12)  # a zero length prefix: no content, not even the NUL


@pytest.mark.parametrize("order", ["<", ">"])
def test_signature_is_read_back_in_either_byte_order(order: str) -> None:
    data = _sample_bytes(order, b"ab", (1.5, -2.0))
    assert signature_of(SAMPLE, data, "t") == (2, 2)
    slots, size = place(SAMPLE, (2, 2))
    assert size == len(data)
    assert struct.unpack_from(f"{order}2d", data, slots[4].offset) == (1.5, -2.0)
    assert signature_of(SAMPLE, _sample_bytes(order, b"", ()) + b"\x00" * 3, "t") == (0, 0)  # slack ignored


def test_truncation_and_bad_bytes_name_the_field() -> None:
    data = _sample_bytes("<", b"ab", (1.5, -2.0))
    with pytest.raises(WireFormatError, match=r"gap_m.*sequence of 2 elements"):
        signature_of(SAMPLE, data[:-1], "t")
    with pytest.raises(WireFormatError, match="sample_index"):
        signature_of(SAMPLE, data[:24], "t")
    with pytest.raises(WireFormatError, match=r"frame_id.*not UTF-8"):
        signature_of(SAMPLE, data[:16] + b"\xff" + data[17:], "t")
    with pytest.raises(WireFormatError, match="not a plain CDR buffer"):
        signature_of(SAMPLE, b"\x01\x02" + data[2:], "t")


def test_sequences_of_strings_and_of_messages() -> None:
    key_value = (Field("key", "string", "string"), Field("value", "prim", "float64", "d", 8))
    fields = (
        Field("names", "strseq", "sequence<string>"),
        Field("pairs", "msgseq", "pkg/msg/KeyValue", element=key_value),
        Field("fixed", "seq", "double[2]", "d", 8, fixed=2),
    )
    signature = ((0, 2), ((1,), (-1,)))  # names "", "ab"; pairs ("k", _), ("", _) with an empty prefix
    slots, size = place(fields, signature)
    # names: prefix 4; "": prefix 8, NUL at 12; "ab": prefix 16, 20-22. pairs: prefix 24; "k": prefix
    # 28, 32-33, value 8-aligned from byte 4 at 36; "": prefix 44, value at 52. fixed (no prefix): 60; end 76
    assert slots[0] == Slot(None, 2, 4, (Slot(12, 0, 8), Slot(20, 2, 16)))
    assert slots[1] == Slot(None, 2, 24, ((Slot(32, 1, 28), Slot(36)), (Slot(None, 0, 44), Slot(52))))
    assert slots[2] == Slot(60, 2, None) and size == 76
    data = bytearray(size)
    data[:4] = b"\x00\x01\x00\x00"
    for offset, length in ((4, 2), (8, 1), (16, 3), (24, 2), (28, 2), (44, 0)):
        struct.pack_into("<I", data, offset, length)
    data[20:22], data[32] = b"ab", ord("k")
    assert signature_of(fields, bytes(data), "t") == signature
