"""Bulk CDR decode equals rosbags' per-message deserialize; layout changes are handled, not misread."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_experiments.bags import (
    BagRecorder,
    LayoutError,
    TopicSelectionError,
    WriterOptions,
    compile_layout,
    maglev_typestore,
    read_topic_arrays,
    read_topic_arrays_slow,
    write_arrays_bag,
)
from maglev_experiments.bags.bulk import McapBag
from maglev_experiments.bags.typestore import COIL_COMMAND, CONTROLLER_STATUS, GAP_MEASUREMENT, PLANT_STATE

STORE = maglev_typestore()


def header(k: int, frame: str = ""):
    t = STORE.types["builtin_interfaces/msg/Time"](sec=k, nanosec=k * 7)
    return STORE.types["std_msgs/msg/Header"](stamp=t, frame_id=frame)


def assert_same(a, b):
    assert a.fields.keys() == b.fields.keys()
    for key in b.fields:
        assert a.fields[key].shape == b.fields[key].shape, key
        np.testing.assert_array_equal(a.fields[key], b.fields[key], err_msg=key)
    np.testing.assert_array_equal(a.log_time_ns, b.log_time_ns)


@pytest.mark.parametrize("compression", ["none", "zstd", "lz4"])
def test_bulk_equals_rosbags_for_the_signal_topics(tmp_path, compression):
    n = 1500
    t = np.arange(n) * 1_000_000
    rng = np.random.default_rng(1)
    write_arrays_bag(
        tmp_path / "b",
        stamps_ns=t,
        gap_m=rng.normal(5e-3, 1e-4, (n, 5)),
        force_n=rng.normal(size=n),
        current_a=rng.normal(size=(n, 5)),
        options=WriterOptions(chunk_size_bytes=4096, compression=compression),
    )
    for topic in ("/gap", "/force", "/coil_current"):
        fast = read_topic_arrays(tmp_path / "b", topic)
        assert_same(fast, read_topic_arrays_slow(tmp_path / "b", topic))
    assert fast.fields["current_a"].shape == (n, 5)
    np.testing.assert_array_equal(fast.stamp_ns, t)


def test_layout_groups_when_strings_and_sequences_change_length(tmp_path):
    """frame_id and the controller's law/error strings change length mid-run; sequences of 0 and 2."""
    with BagRecorder(tmp_path / "b", typestore=STORE, options=WriterOptions(chunk_size_bytes=2048)) as rec:
        for k in range(200):
            law = "pd" if k < 120 else "hinf"
            msg = STORE.types[CONTROLLER_STATUS](
                header=header(k, "x" * (k % 3)),
                sample_index=k,
                law=law,
                saturated=np.array([k % 2 == 0, False]),
                command=np.array([0.1 * k, -0.1 * k]),
                gap_error_m=np.array([1e-6 * k] * 2),
                error="" if k % 50 else "out of range",
            )
            rec.receive(
                "/controller_status", CONTROLLER_STATUS, STORE.serialize_cdr(msg, CONTROLLER_STATUS), k
            )
            cmd = STORE.types[COIL_COMMAND](
                header=header(k), sample_index=k, mode=0, value=np.zeros(0) if k < 5 else np.array([1.0 * k])
            )
            rec.receive("/coil_command", COIL_COMMAND, STORE.serialize_cdr(cmd, COIL_COMMAND), k)
    fast = read_topic_arrays(tmp_path / "b", "/controller_status")
    assert_same(fast, read_topic_arrays_slow(tmp_path / "b", "/controller_status"))
    np.testing.assert_allclose(fast.fields["command"][:, 0], 0.1 * np.arange(200))
    with pytest.raises(LayoutError, match="value: changes length"):
        read_topic_arrays(tmp_path / "b", "/coil_command")


def test_big_endian_and_padded_buffers():
    msg = STORE.types[PLANT_STATE](
        header=header(3, "ab"),
        sample_index=2**40 + 3,
        model="m",
        state_names=["a", "bb"],
        state=np.array([1.5, -2.0]),
    )
    for little in (True, False):
        raw = bytes(STORE.serialize_cdr(msg, PLANT_STATE, little_endian=little)) + b"\x00\x00"  # end padding
        layout = compile_layout(raw, PLANT_STATE, STORE.fielddefs)
        out = layout.decode(np.frombuffer(raw * 3, np.uint8).reshape(3, -1))
        assert out["sample_index"][2] == 2**40 + 3
        np.testing.assert_array_equal(out["state"][1], [1.5, -2.0])
    # rclpy's serialize_message (rmw_fastrtps) sizes the buffer by an estimate: 4 extra bytes per empty
    # float64 sequence were seen (ControllerStatus with empty arrays: 57 bytes for 53); they are ignored
    slack = compile_layout(raw + b"\x00" * 4, PLANT_STATE, STORE.fielddefs)
    assert slack.decode(np.frombuffer(raw + b"\x00" * 4, np.uint8)[None])["state"].tolist() == [[1.5, -2.0]]
    with pytest.raises(LayoutError, match="do not fit"):
        compile_layout(raw + b"\x00" * 64, PLANT_STATE, STORE.fielddefs)
    with pytest.raises(LayoutError, match="not a plain CDR"):
        compile_layout(b"\x01\x02\x00\x00" + raw[4:], PLANT_STATE, STORE.fielddefs)


def test_matches_rejects_rows_of_another_layout():
    a = bytes(
        STORE.serialize_cdr(
            STORE.types[GAP_MEASUREMENT](
                header=header(1, "ab"), sample_index=1, gap_m=np.array([1.0]), in_range=np.array([True])
            ),
            GAP_MEASUREMENT,
        )
    )
    b = bytes(
        STORE.serialize_cdr(
            STORE.types[GAP_MEASUREMENT](
                header=header(1, "abcd"), sample_index=1, gap_m=np.zeros(0), in_range=np.zeros(0, bool)
            ),
            GAP_MEASUREMENT,
        )
    )
    assert len(a) != len(b) or a != b
    layout = compile_layout(a, GAP_MEASUREMENT, STORE.fielddefs)
    rows = np.frombuffer(a + (b + b"\x00" * (len(a) - len(b)))[: len(a)], np.uint8).reshape(2, -1)
    np.testing.assert_array_equal(layout.matches(rows), [True, False])


def test_topics_are_found_by_type(tmp_path):
    write_arrays_bag(tmp_path / "b", stamps_ns=np.arange(10), gap_m=np.ones(10), topics={"gap": "/rig/gap"})
    with McapBag(tmp_path / "b") as bag:
        assert bag.topic_of_type(GAP_MEASUREMENT) == "/rig/gap"
        with pytest.raises(TopicSelectionError, match="found \\[\\]"):
            bag.topic_of_type(PLANT_STATE)
    with pytest.raises(TopicSelectionError, match="not in"):
        read_topic_arrays(tmp_path / "b", "/gap")
