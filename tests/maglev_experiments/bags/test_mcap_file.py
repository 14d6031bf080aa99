"""McapFile (the recorder's MCAP writer) against the mcap library's own reader and writer, and the
recorder's inboxes: order, accounting, batches, threads, close."""

from __future__ import annotations

import io
import threading

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Message, MessageIndex
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from maglev_experiments.bags import BagRecorder, maglev_typestore
from maglev_experiments.bags.mcap_file import McapFile
from maglev_experiments.bags.recorder import INBOX_BATCH
from maglev_experiments.bags.typestore import GAP_MEASUREMENT, PLANT_STATE
from maglev_plant.wire_index import sample_index_of

STORE = maglev_typestore()


def header(k: int):
    t = STORE.types["builtin_interfaces/msg/Time"](sec=0, nanosec=k)
    return STORE.types["std_msgs/msg/Header"](stamp=t, frame_id="ball")


def gap_bytes(k: int) -> bytes:
    cls = STORE.types[GAP_MEASUREMENT]
    msg = cls(header=header(k), sample_index=k, gap_m=np.array([5e-3]), in_range=np.array([True]))
    return bytes(STORE.serialize_cdr(msg, GAP_MEASUREMENT))


def state_bytes(k: int) -> bytes:
    cls = STORE.types[PLANT_STATE]
    msg = cls(header=header(k), sample_index=k, model="ball", state_names=["x_m"], state=np.array([0.0]))
    return bytes(STORE.serialize_cdr(msg, PLANT_STATE))

# (channel index, log time ns, payload, sequence): two channels interleaved, log times not sorted
MESSAGES = [(k % 2, 20_000 - 37 * k if k % 5 == 0 else 1_000 * k, bytes([k % 256]) * (k % 23), k) for k in range(300)]


def write_ours(compression: str, chunks_at: tuple[int, ...] = (100, 200)) -> bytes:
    out = io.BytesIO()
    f = McapFile(out, compression=compression)  # type: ignore[arg-type]
    f.start("ros2", "test")
    sid = f.register_schema("pkg/msg/A", "ros2msg", b"int32 a")
    cids = [f.register_channel(t, "cdr", sid, {"k": t}) for t in ("/a", "/b")]
    f.add_metadata("first", {"x": "1"})
    for n, (c, t, data, seq) in enumerate(MESSAGES):
        if n in chunks_at:
            f.close_chunk()
        f.add_message(cids[c], t, data, t + 1, seq)
    f.add_metadata("last", {"y": "2"})
    f.finish()
    return out.getvalue()


def write_theirs() -> bytes:
    out = io.BytesIO()
    w = McapWriter(out, compression=CompressionType.NONE)
    w.start("ros2", "test")
    sid = w.register_schema("pkg/msg/A", "ros2msg", b"int32 a")
    cids = [w.register_channel(t, "cdr", sid, {"k": t}) for t in ("/a", "/b")]
    w.add_metadata("first", {"x": "1"})
    for c, t, data, seq in MESSAGES:
        w.add_message(cids[c], log_time=t, data=data, publish_time=t + 1, sequence=seq)
    w.add_metadata("last", {"y": "2"})
    w.finish()
    return out.getvalue()


def content(blob: bytes) -> tuple:
    reader = make_reader(io.BytesIO(blob), validate_crcs=True)
    messages = [(ch.topic, m.log_time, m.publish_time, m.sequence, m.data)
                for _, ch, m in reader.iter_messages(log_time_order=False)]
    metadata = [(m.name, m.metadata) for m in reader.iter_metadata()]
    summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    stats = summary.statistics
    return messages, metadata, (stats.message_count, dict(stats.channel_message_counts), stats.message_start_time,
                                stats.message_end_time, stats.channel_count, stats.schema_count, stats.metadata_count)


@pytest.mark.parametrize("compression", ["none", "zstd", "lz4"])
def test_mcap_reader_sees_what_mcaps_own_writer_would_have_written(compression):
    ours, theirs = content(write_ours(compression)), content(write_theirs())
    assert ours == theirs
    assert ours[2][0] == len(MESSAGES) and ours[2][2] == min(t for _, t, _, _ in MESSAGES)


def test_every_record_streams_and_every_message_index_points_at_its_message():
    blob = write_ours("none")
    records = list(StreamReader(io.BytesIO(blob), skip_magic=False, emit_chunks=False).records)
    assert sum(isinstance(r, Message) for r in records) == len(MESSAGES)
    summary = make_reader(io.BytesIO(blob)).get_summary()
    assert summary is not None and len(summary.chunk_indexes) == 3
    seen = 0
    for chunk in summary.chunk_indexes:
        times = []
        start = chunk.chunk_start_offset
        records_at = start + 1 + 8 + 8 + 8 + 8 + 4 + 4 + len(chunk.compression) + 8  # records of the chunk
        for cid, offset in chunk.message_index_offsets.items():
            index = next(iter(StreamReader(io.BytesIO(blob[offset:]), skip_magic=True).records))
            assert isinstance(index, MessageIndex) and index.channel_id == cid
            for log_time, rel in index.records:
                at = records_at + rel
                assert blob[at] == 0x05  # a message record
                assert int.from_bytes(blob[at + 9:at + 11], "little") == cid
                assert int.from_bytes(blob[at + 15:at + 23], "little") == log_time
                times.append(log_time)
                seen += 1
        assert (chunk.message_start_time, chunk.message_end_time) == (min(times), max(times))
    assert seen == len(MESSAGES)


def test_an_empty_chunk_is_not_written_and_finish_is_once():
    out = io.BytesIO()
    f = McapFile(out)
    f.start("ros2", "test")
    assert f.close_chunk() is False
    f.finish()
    summary = make_reader(io.BytesIO(out.getvalue()), validate_crcs=True).get_summary()
    assert summary is not None and summary.chunk_indexes == [] and summary.statistics.message_count == 0
    with pytest.raises(ValueError, match="finished already"):
        f.finish()
    with pytest.raises(ValueError, match="compression"):
        McapFile(io.BytesIO(), compression="gzip")  # type: ignore[arg-type]


# -- inboxes ------------------------------------------------------------------------------------
def recorded(path) -> list[tuple[str, int]]:
    reader = make_reader(open(next(path.glob("*.mcap")), "rb"))
    return [(ch.topic, m.sequence) for _, ch, m in reader.iter_messages(log_time_order=False)]


def test_inbox_messages_and_receive_are_written_in_arrival_order_with_their_accounting(tmp_path):
    with BagRecorder(tmp_path / "bag") as rec:
        gap = rec.inbox("/gap", GAP_MEASUREMENT, sequence_of=sample_index_of)
        state = rec.inbox("/plant_state", PLANT_STATE)
        for k in range(5):
            gap(gap_bytes(k))
            state(state_bytes(k))
            if k == 2:  # a message handed over directly comes after what the inboxes hold
                rec.receive("/plant_state", PLANT_STATE, state_bytes(99), 1, 99)
        gap(gap_bytes(7))  # 5 and 6 never came
        accounts = rec.accounts()
        report = rec.close()
    assert accounts["/gap"].received == 6 and accounts["/gap"].missing == 2
    assert report.accounts["/plant_state"].received == 6
    assert report.check.mismatched == {} and report.check.lost == 2
    order = recorded(tmp_path / "bag")
    assert order[:7] == [("/gap", 0), ("/plant_state", 0), ("/gap", 1), ("/plant_state", 0), ("/gap", 2),
                         ("/plant_state", 0), ("/plant_state", 99)]
    assert order[-1] == ("/gap", 7)


def test_inbox_writes_a_batch_without_being_asked_and_drops_what_comes_after_close(tmp_path):
    rec = BagRecorder(tmp_path / "bag").open()
    gap = rec.inbox("/gap", GAP_MEASUREMENT, sequence_of=sample_index_of)
    data = [gap_bytes(k) for k in range(INBOX_BATCH + 3)]
    for d in data[:INBOX_BATCH]:
        gap(d)
    assert rec._writer.message_counts["/gap"] == INBOX_BATCH  # written at the batch, none asked for
    for d in data[INBOX_BATCH:]:
        gap(d)
    report = rec.close()
    assert report.accounts["/gap"].written == INBOX_BATCH + 3 and report.check.complete
    gap(data[0])  # late: a callback after close is not part of the recording, and is dropped
    assert rec.accounts()["/gap"].written == INBOX_BATCH + 3


def test_inbox_loses_nothing_when_threads_deliver_at_once(tmp_path):
    threads_n, per_thread = 4, 3 * INBOX_BATCH + 11
    with BagRecorder(tmp_path / "bag") as rec:
        inboxes = [rec.inbox(f"/gap{j}", GAP_MEASUREMENT, sequence_of=sample_index_of) for j in range(threads_n)]
        data = [gap_bytes(k) for k in range(per_thread)]

        def deliver(inbox):
            for d in data:
                inbox(d)

        threads = [threading.Thread(target=deliver, args=(ib,)) for ib in inboxes]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        report = rec.close()
    for j in range(threads_n):
        account = report.accounts[f"/gap{j}"]
        counts = (account.received, account.written, account.missing, account.out_of_order)
        assert counts == (per_thread, per_thread, 0, 0)
    assert report.check.complete
