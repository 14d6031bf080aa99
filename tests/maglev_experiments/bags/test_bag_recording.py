"""Recorder core -> rosbag2/MCAP bag: readable by rosbags and mcap_ros2, metadata, accounting."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from maglev_experiments.bags import (
    BagFormatError,
    BagRecorder,
    ExperimentMetadata,
    MetadataError,
    RecorderStateError,
    SweepStep,
    UnknownTypeError,
    WriterOptions,
    bag_info,
    maglev_typestore,
    parse_custom_data,
)
from maglev_experiments.bags.manifest import read_manifest
from maglev_experiments.bags.typestore import GAP_MEASUREMENT, PLANT_STATE

STORE = maglev_typestore()
META = ExperimentMetadata(
    protocol="sweep",
    sample_rate_hz=1000.0,
    software_version="0.1.0",
    protocol_params={"force_amplitude_n": 0.98, "setpoint_gap_m": 5.25e-3},
    model="ball_inoue",
    param_set="theory",
    controller="pd",
    gains={"kp_a_per_m": 1368.0, "kd_a_s_per_m": 17.6},
)


def gap_msg(k: int, gap: float, frame: str = "ball"):
    t = STORE.types["builtin_interfaces/msg/Time"](sec=k // 1000, nanosec=(k % 1000) * 1_000_000)
    header = STORE.types["std_msgs/msg/Header"](stamp=t, frame_id=frame)
    cls = STORE.types[GAP_MEASUREMENT]
    return cls(header=header, sample_index=k, gap_m=np.array([gap]), in_range=np.array([True]))


def state_msg(k: int):
    t = STORE.types["builtin_interfaces/msg/Time"](sec=0, nanosec=k)
    header = STORE.types["std_msgs/msg/Header"](stamp=t, frame_id="")
    cls = STORE.types[PLANT_STATE]
    return cls(
        header=header,
        sample_index=k,
        model="ball",
        state_names=["x_m", "v_m_s", "i_a"],
        state=np.array([k * 1e-3, 0.5, 2.0]),
    )


def record(path, n=300, version=9, sequence_skip=(), options=None):
    opts = options or WriterOptions(chunk_size_bytes=4096, version=version)
    with BagRecorder(path, typestore=STORE, experiment=META, options=opts) as rec:
        rec.add_sweep_step(SweepStep(12.3, "down", 0, 100_000_000, 300_000_000))
        for k in range(n):
            if k in sequence_skip:
                continue
            data = STORE.serialize_cdr(gap_msg(k, 5e-3 + 1e-5 * k), GAP_MEASUREMENT)
            rec.receive("/gap", "maglev_interfaces/GapMeasurement", data, 10**9 + k * 10**6, sequence=k)
            if k % 10 == 0:
                rec.receive(
                    "/plant_state",
                    PLANT_STATE,
                    STORE.serialize_cdr(state_msg(k), PLANT_STATE),
                    10**9 + k * 10**6,
                )
    return rec.close()


@pytest.mark.parametrize("version", [8, 9])
def test_rosbags_reads_every_message_and_metadata(tmp_path, version):
    bag = tmp_path / "run"
    report = record(bag, version=version)
    assert report.check.complete
    with AnyReader([bag]) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert conns["/gap"].msgtype == GAP_MEASUREMENT
        assert conns["/gap"].msgcount == 300 and conns["/plant_state"].msgcount == 30
        assert conns["/gap"].digest == STORE.hash_rihs01(GAP_MEASUREMENT)
        gaps = [
            reader.deserialize(raw, c.msgtype).gap_m[0]
            for c, _, raw in reader.messages(connections=[conns["/gap"]])
        ]
    np.testing.assert_allclose(gaps, 5e-3 + 1e-5 * np.arange(300))
    assert read_manifest(bag)["version"] == version
    with Reader(bag) as raw_reader:  # custom data as rosbags parses it
        assert raw_reader.message_count == 330
        meta = parse_custom_data(raw_reader.storage.metadata.custom)
    assert meta.experiment == META
    assert meta.sweep_steps == (SweepStep(12.3, "down", 0, 100_000_000, 300_000_000),)


def test_mcap_ros2_decodes_without_the_workspace_types(tmp_path):
    bag = tmp_path / "run"
    record(bag, n=50)
    msgs = list(read_ros2_messages(str(bag / "run_0.mcap"), topics=["/plant_state"]))
    assert [m.ros_msg.sample_index for m in msgs] == [0, 10, 20, 30, 40]
    assert list(msgs[1].ros_msg.state_names) == ["x_m", "v_m_s", "i_a"]


def test_accounting_counts_sequence_gaps(tmp_path):
    bag = tmp_path / "run"
    report = record(bag, n=100, sequence_skip={5, 6, 50})
    acc = report.accounts["/gap"]
    assert (acc.received, acc.written, acc.missing, acc.published) == (97, 97, 3, 100)
    assert not report.check.complete and report.check.lost == 3
    info = bag_info(bag)
    assert not info["healthy"] and info["accounting"]["lost"] == 3
    stored = json.loads(read_manifest(bag)["custom_data"]["maglev.accounting"])
    assert stored["/gap"]["missing"] == 3


def test_bag_info_of_a_complete_bag(tmp_path):
    bag = tmp_path / "run"
    record(bag, n=100)
    info = bag_info(bag)
    assert info["healthy"], info["message"]
    assert {t["name"]: t["message_count"] for t in info["topics"]} == {"/gap": 100, "/plant_state": 10}
    assert info["experiment"]["gains"]["kp_a_per_m"] == 1368.0
    assert info["duration_s"] == pytest.approx(0.099)


def test_writer_refuses_misuse(tmp_path):
    bag = tmp_path / "run"
    record(bag, n=5)
    with pytest.raises(BagFormatError, match="exists already"):
        BagRecorder(bag, typestore=STORE).open()
    rec = BagRecorder(tmp_path / "other", typestore=STORE).open()
    rec.close()
    with pytest.raises(RecorderStateError, match="closed"):
        rec.receive("/gap", GAP_MEASUREMENT, b"\x00\x01\x00\x00", 0)
    with BagRecorder(tmp_path / "third", typestore=STORE) as rec2:
        with pytest.raises(UnknownTypeError, match="not in the typestore"):
            rec2.receive("/x", "nope_msgs/msg/Nothing", b"", 0)
        with pytest.raises(ValueError, match="reserved"):
            rec2.set_custom_data("maglev.experiment", "{}")
    with pytest.raises(ValueError, match="chunk_size_bytes"):
        WriterOptions(chunk_size_bytes=10)


def test_metadata_validation_names_the_field():
    with pytest.raises(MetadataError, match="t_measure_ns"):
        SweepStep(10.0, "up", 0, 200, 100)
    with pytest.raises(MetadataError, match="direction"):
        SweepStep(10.0, "sideways", 0, 1, 2)
    with pytest.raises(MetadataError, match="freq_hz"):
        SweepStep(-1.0, "up", 0, 1, 2)
    with pytest.raises(MetadataError, match="sample_rate_hz"):
        ExperimentMetadata(protocol="sweep", sample_rate_hz=0.0, software_version="x")
    with pytest.raises(MetadataError, match=r"maglev\.experiment\.protocol"):
        ExperimentMetadata.from_json('{"sample_rate_hz": 1, "software_version": "x"}')
    assert ExperimentMetadata.from_json(META.to_json()) == META
