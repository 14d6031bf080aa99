"""maglev_plant.wire: generated CDR codecs against rclpy's (Fast-CDR's) own serialization, and over DDS."""

from __future__ import annotations

import struct
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from maglev_interfaces.msg import (
    CoilCommand,
    CoilCurrent,
    ControllerStatus,
    ExternalForce,
    GapMeasurement,
    PlantEvent,
    PlantState,
)
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from maglev_plant.wire import UnsupportedFieldError, WireCodec, WireFormatError

BIG_INDEX = 2**64 - 3  # uint64 beyond int64 and beyond float64's exact integers


def _stamped(cls: type, sec: int, nanosec: int, frame_id: str, **fields: object) -> object:
    msg = cls(**fields)
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = sec, nanosec, frame_id
    return msg


def _cases() -> list[object]:
    five = [4.9e-3, 5.0e-3, 5.1e-3, -0.0, 1e-300]
    return [
        GapMeasurement(),
        _stamped(GapMeasurement, 12, 345_678_901, "", sample_index=7, gap_m=[5e-3], in_range=[True]),
        _stamped(GapMeasurement, -3, 999_999_999, "plate", sample_index=BIG_INDEX, gap_m=five,
                 in_range=[True, False, True, True, False]),
        _stamped(GapMeasurement, 1, 2, "x", gap_m=[], in_range=[False]),  # empty 8-byte sequence: not aligned
        _stamped(GapMeasurement, 1, 2, "ab", gap_m=[1.5], in_range=[]),
        _stamped(CoilCurrent, 0, 1_000_000, "coil", sample_index=1, current_a=[0.75]),
        _stamped(CoilCurrent, 2**31 - 1, 0, "c" * 13, sample_index=99, current_a=[0.1, 0.2, 0.3, 0.4, 0.5]),
        _stamped(CoilCommand, 5, 6, "", sample_index=3, mode=CoilCommand.MODE_VOLTAGE, value=[12.0]),
        _stamped(CoilCommand, 5, 6, "cmd", sample_index=4, mode=255, value=[-1.0, 2.0, -3.0, 4.0, -5.0]),
        _stamped(ExternalForce, 0, 0, "", sample_index=2, force_n=-0.25, actuator_offset=[]),
        _stamped(ExternalForce, 9, 9, "vc", sample_index=2, force_n=1e3, actuator_offset=[0.1, -0.1]),
        _stamped(PlantState, 4, 5, "truth", sample_index=6, model="ball_inoue",
                 state_names=["gap_m", "velocity_m_s", "current_a"], state=[5e-3, 0.0, 0.7]),
        _stamped(PlantState, 4, 5, "", model="", state_names=["", "a", "abcd"], state=[]),
        _stamped(PlantState, 4, 5, "", model="plate", state_names=[], state=[1.0] * 10),
        _stamped(PlantEvent, 1, 0, "", sample_index=8, kind=PlantEvent.DROP, channel=-1, detail="fell"),
        _stamped(PlantEvent, 1, 0, "p", sample_index=8, kind=PlantEvent.SATURATION, channel=-(2**31),
                 detail="coil 3 at 2.0 A limit"),
        _stamped(PlantEvent, 1, 0, "é", kind=PlantEvent.REJECTED_INPUT, channel=2**31 - 1, detail="µ ≤ 1"),
        _stamped(ControllerStatus, 3, 4, "ctl", sample_index=11, law="lqr", saturated=[False, True],
                 command=[0.5, 0.6], gap_error_m=[1e-6, -2e-6], error=""),
        _stamped(ControllerStatus, 3, 4, "", law="", saturated=[], command=[], gap_error_m=[],
                 error="measurement out of range on channel 0"),
        Clock(),
        Clock(clock=Time(sec=1_700_000_000, nanosec=999_999_999)),
    ]  # fmt: skip


CASES = _cases()


def _id(msg: object) -> str:
    return type(msg).__name__


def _values(msg: object) -> tuple:
    """The nested tuple of a rosidl message's field values (sequences as tuples)."""
    out = []
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if hasattr(value, "get_fields_and_field_types"):
            out.append(_values(value))
        elif isinstance(value, (bool, int, float, str)):
            out.append(value)
        else:
            out.append(tuple(value))
    return tuple(out)


@pytest.fixture(scope="module")
def codecs() -> dict[type, WireCodec]:
    return {cls: WireCodec(cls) for cls in {type(msg) for msg in CASES}}


@pytest.mark.parametrize("msg", CASES, ids=_id)
def test_encoded_bytes_deserialize_to_the_message(msg: object, codecs: dict[type, WireCodec]) -> None:
    codec = codecs[type(msg)]
    assert deserialize_message(codec.encode_values(_values(msg)), type(msg)) == msg
    by_name = dict(zip(codec.record._fields, _values(msg), strict=True))
    assert deserialize_message(codec.encode(**by_name), type(msg)) == msg


@pytest.mark.parametrize("msg", CASES, ids=_id)
def test_decodes_rclpy_serialization(msg: object, codecs: dict[type, WireCodec]) -> None:
    codec = codecs[type(msg)]
    data = serialize_message(msg)
    record = codec.decode(data)
    assert record == _values(msg)
    assert type(record) is codec.record and record._fields == tuple(msg.get_fields_and_field_types())
    # Encoding the record gives the message's exact CDR: the same length as Fast-CDR's content
    # (rclpy adds slack) and the same decoded fields.
    again = codec.encode_values(record)
    assert len(again) <= len(data) and codec.decode(again) == record


def test_record_fields_and_stamp_forms(codecs: dict[type, WireCodec]) -> None:
    codec = codecs[GapMeasurement]
    data = codec.encode(1_500_000_123, sample_index=BIG_INDEX, gap_m=np.array([5e-3, 6e-3]),
                        in_range=np.array([True, False]))  # fmt: skip
    rec = codec.decode(data)
    assert rec.header.stamp == (1, 500_000_123) and rec.header.stamp.nanosec == 500_000_123
    assert rec.header.frame_id == "" and rec.sample_index == BIG_INDEX
    assert rec.gap_m == (5e-3, 6e-3) and rec.in_range == (True, False)
    assert codec.encode((1, 500_000_123), sample_index=BIG_INDEX, gap_m=[5e-3, 6e-3],
                        in_range=[True, False]) == data  # fmt: skip
    assert codec.encode(header=(1_500_000_123, ""), sample_index=BIG_INDEX, gap_m=(5e-3, 6e-3),
                        in_range=(1, 0)) == data  # fmt: skip
    # Negative nanoseconds: sec rounds down, nanosec stays in [0, 1e9) as builtin_interfaces wants.
    assert codecs[GapMeasurement].decode(codec.encode(-1)).header.stamp == (-1, 999_999_999)
    assert codecs[Clock].decode(codecs[Clock].encode(clock=2_000_000_001)).clock == (2, 1)
    assert codec.decode(codec.encode()) == codec.defaults == _values(GapMeasurement())


def test_layout_changes_between_messages(codecs: dict[type, WireCodec]) -> None:
    # Same total size, different split between the two sequences: the length prefixes must be
    # checked, not just the size, whichever layout the decoder saw last.
    codec = codecs[GapMeasurement]
    a = codec.encode(1, gap_m=[1.0], in_range=[True] * 9)
    b = codec.encode(1, gap_m=[1.0, 2.0], in_range=[True])
    c = codec.encode(1, gap_m=[1.0, 2.0, 3.0], in_range=[])
    assert len(a) == len(b) == len(c) - 7
    for _ in range(3):  # alternating two layouts, then cycling through three
        assert codec.decode(a).in_range == (True,) * 9
        assert codec.decode(b).gap_m == (1.0, 2.0)
    for _ in range(3):
        assert codec.decode(a).in_range == (True,) * 9
        assert codec.decode(b).gap_m == (1.0, 2.0)
        assert codec.decode(c) == (((0, 1), ""), 0, (1.0, 2.0, 3.0), ())


def test_trailing_slack_is_ignored(codecs: dict[type, WireCodec]) -> None:
    msg = CASES[2]
    data = codecs[GapMeasurement].encode_values(_values(msg))
    assert codecs[GapMeasurement].decode(data + b"\xa5" * 11) == _values(msg)
    assert codecs[GapMeasurement].decode(memoryview(bytearray(data))) == _values(msg)


@pytest.mark.parametrize("msg", [CASES[2], CASES[11], CASES[17]], ids=_id)
def test_every_truncation_raises(msg: object) -> None:
    codec = WireCodec(type(msg))
    data = codec.encode_values(_values(msg))
    codec.decode(data)  # warm the fast path for this layout
    for cut in range(len(data)):
        with pytest.raises(WireFormatError, match=type(msg).__name__):
            codec.decode(data[:cut])


def test_errors_name_the_field(codecs: dict[type, WireCodec]) -> None:
    gap = codecs[GapMeasurement]
    data = bytearray(gap.encode(1, gap_m=[1.0], in_range=[True]))
    gap_len_at = 4 + 24  # after stamp (8), frame_id (4 + 1, padded to 16) and sample_index (8)
    assert struct.unpack_from("<I", data, gap_len_at) == (1,)
    data[gap_len_at : gap_len_at + 4] = struct.pack("<I", 1_000_000)
    with pytest.raises(WireFormatError, match=r"GapMeasurement\.gap_m: .*sequence of 1000000"):
        gap.decode(bytes(data))
    long_frame = bytearray(gap.encode(1))
    long_frame[12:16] = struct.pack("<I", 50)
    with pytest.raises(WireFormatError, match=r"header\.frame_id: .*string of 50 bytes"):
        gap.decode(bytes(long_frame))
    state = codecs[PlantState]
    names = bytearray(state.encode(1, state_names=["a"]))
    count_at = 4 + 32  # stamp, frame_id '' (padded to 16), sample_index, model '' (padded to 32)
    assert struct.unpack_from("<I", names, count_at) == (1,)
    names[count_at : count_at + 4] = struct.pack("<I", 2**32 - 1)
    with pytest.raises(WireFormatError, match=r"PlantState\.state_names: .*4294967295 strings"):
        state.decode(bytes(names))
    with pytest.raises(WireFormatError, match="not little-endian CDR"):
        gap.decode(b"\x00\x00\x00\x00" + bytes(gap.encode(1))[4:])


def test_invalid_utf8_names_the_field() -> None:
    codec = WireCodec(PlantEvent)
    good = codec.encode(1, detail="ab")
    codec.decode(good)  # the fast path for this layout is now current
    bad = good[:-3] + b"\xff\xfe\x00"
    with pytest.raises(WireFormatError, match=r"PlantEvent\.detail: string is not UTF-8"):
        codec.decode(bad)


@pytest.mark.parametrize(
    ("cls", "fields", "pattern"),
    [
        (CoilCommand, {"mode": 256}, r"CoilCommand\.mode: does not fit uint8"),
        (GapMeasurement, {"sample_index": -1}, r"GapMeasurement\.sample_index: does not fit uint64"),
        (PlantEvent, {"channel": 2**31}, r"PlantEvent\.channel: does not fit int32"),
        (ControllerStatus, {"law": 3}, r"ControllerStatus\.law: does not fit string"),
        (CoilCurrent, {"current_a": [1.0, "x"]}, r"CoilCurrent\.current_a: does not fit sequence<double>"),
        (PlantState, {"state_names": ["a", None]}, r"PlantState\.state_names: does not fit sequence<string>"),
        (GapMeasurement, {"header": (0.5, "")}, r"GapMeasurement\.header\.stamp: need nanoseconds"),
        (GapMeasurement, {"header": (0,)}, r"GapMeasurement\.header: need 2 field values, got 1"),
    ],
)
def test_bad_values_raise(cls: type, fields: dict, pattern: str, codecs: dict[type, WireCodec]) -> None:
    with pytest.raises(WireFormatError, match=pattern):
        codecs[cls].encode(**fields)


def test_misuse_raises(codecs: dict[type, WireCodec]) -> None:
    with pytest.raises(TypeError, match="not both"):
        codecs[GapMeasurement].encode(1, header=(1, ""))
    with pytest.raises(TypeError, match="unexpected keyword"):
        codecs[GapMeasurement].encode(1, gap=[1.0])
    with pytest.raises(TypeError):  # no header field: no positional stamp
        codecs[Clock].encode(1)

    class FixedArray:  # what a rosidl class with ``float64[3] xyz`` reports
        @staticmethod
        def get_fields_and_field_types() -> dict[str, str]:
            return {"xyz": "double[3]"}

    with pytest.raises(UnsupportedFieldError, match=r"xyz: field type 'double\[3\]'"):
        WireCodec(FixedArray)


# -- through DDS ---------------------------------------------------------------------------------


def _spin_until(executor: object, done: object, poke: object, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not done():
        assert time.monotonic() < deadline, "nothing received within the deadline"
        poke()
        executor.spin_once(timeout_sec=0.05)


@pytest.fixture
def two_nodes(ros_context: object):
    import rclpy
    from rclpy.experimental import EventsExecutor

    nodes = [rclpy.create_node(name, context=ros_context) for name in ("wire_talker", "wire_listener")]
    executor = EventsExecutor(context=ros_context)
    for node in nodes:
        executor.add_node(node)
    yield executor, *nodes
    executor.shutdown()
    for node in nodes:
        node.destroy_node()


def test_raw_subscription_decodes_a_normal_publisher(two_nodes: tuple) -> None:
    executor, talker, listener = two_nodes
    msg = CASES[2]
    got: list[bytes] = []
    pub = talker.create_publisher(GapMeasurement, "wire_test_gap", 10)
    listener.create_subscription(GapMeasurement, "wire_test_gap", got.append, 10, raw=True)
    _spin_until(executor, lambda: got, lambda: pub.publish(msg))
    codec = WireCodec(GapMeasurement)
    assert isinstance(got[0], bytes)
    assert codec.decode(got[0]) == _values(msg)
    # Byte for byte what Fast-CDR wrote (zero padding), up to any end padding.
    ours = codec.encode_values(_values(msg))
    assert got[0][: len(ours)] == ours


def test_normal_subscription_receives_published_bytes(two_nodes: tuple) -> None:
    executor, talker, listener = two_nodes
    msg = CASES[17]
    got: list[object] = []
    data = WireCodec(ControllerStatus).encode_values(_values(msg))
    pub = talker.create_publisher(ControllerStatus, "wire_test_status", 10)
    listener.create_subscription(ControllerStatus, "wire_test_status", got.append, 10)
    _spin_until(executor, lambda: got, lambda: pub.publish(data))
    assert got[0] == msg


def test_sample_index_is_read_from_the_bytes_of_every_per_sample_type() -> None:
    from maglev_plant.graph_contract import PER_SAMPLE_TYPES, TOPICS, SampleTopic
    from maglev_plant.wire_index import CdrIndexError, sample_index_of

    topics = [t for t in TOPICS if isinstance(t, SampleTopic) and t.msgtype in PER_SAMPLE_TYPES]
    assert len(topics) == len(PER_SAMPLE_TYPES) == 6
    for topic in topics:
        for frame_id in ("", "a", "rig/sensor_12"):  # every alignment of sample_index after the frame id
            msg = topic.msg_type(sample_index=2**40 + 7)
            msg.header.frame_id = frame_id
            assert sample_index_of(serialize_message(msg)) == 2**40 + 7, (topic.name, frame_id)
        # and as the layout engine places it (the codec's bytes), for every frame id length mod 8
        for n in range(17):
            data = topic.wire.encode_values(topic.wire.defaults._replace(
                header=((3, 4), "f" * n), sample_index=2**33 + n))
            assert sample_index_of(data) == 2**33 + n, (topic.name, n)
    with pytest.raises(CdrIndexError, match="data: 6 bytes"):
        sample_index_of(b"\x00\x01\x00\x00ab")
