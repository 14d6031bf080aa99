"""Bag topics into numpy arrays, in bulk.

The MCAP summary gives each chunk's message index: ``(log_time, offset)`` per message. From it,
numpy gathers every message of a topic into an ``(n, size)`` byte matrix per chunk without a
per-message Python step, and :mod:`.cdr_layout` decodes the matrix through one structured view.
Types come from the definitions embedded in the bag (this workspace is not needed). Topics
whose messages change layout mid-bag (a string or sequence changing length) are decoded per
layout group; :func:`read_topic_arrays_slow` is the per-message rosbags path, for comparison.
"""

from __future__ import annotations

import mmap
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.records import ChunkIndex
from rosbags.typesys import get_types_from_msg

from .cdr_layout import CdrLayout, compile_layout
from .errors import BagFormatError, LayoutError, TopicSelectionError
from .repair import find_mcap_file, mcap_is_complete

Progress = Callable[[int, int], None]  # (bytes done, bytes total)
_MESSAGE_DATA_OFFSET = 31  # opcode 1 + length 8 + channel 2 + sequence 4 + log time 8 + publish time 8
_MAX_LAYOUTS = 64


@dataclass(frozen=True)
class TopicArrays:
    """The numeric fields of every message of one topic, in log-time order.

    Attributes
    ----------
    topic, msgtype : str
        Topic name and message type.
    log_time_ns : ndarray, shape (n,), int64
        Time each message was recorded (receive time), ns.
    fields : dict of str to ndarray
        Dotted field name -> ``(n,)`` for scalars, ``(n, k)`` for sequences/arrays of length k.
    """

    topic: str
    msgtype: str
    log_time_ns: np.ndarray
    fields: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.log_time_ns.shape[0])

    @property
    def stamp_ns(self) -> np.ndarray:
        """``header.stamp`` in ns, shape (n,), int64 (the sample's own time)."""
        try:
            sec = self.fields["header.stamp.sec"].astype(np.int64)
            nsec = self.fields["header.stamp.nanosec"].astype(np.int64)
        except KeyError:
            raise LayoutError(f"{self.msgtype}: has no header.stamp") from None
        return sec * 1_000_000_000 + nsec


@dataclass(frozen=True)
class BagTopic:
    """A topic of a bag as its MCAP summary lists it."""

    name: str
    msgtype: str
    message_count: int
    msgdef: str


class McapBag:
    """Memory-mapped, indexed view of a finished bag's MCAP file (use as a context manager)."""

    def __init__(self, bag_dir: Path | str) -> None:
        self.path = find_mcap_file(Path(bag_dir))
        if not mcap_is_complete(self.path):
            raise BagFormatError(
                self.path, "has no MCAP summary/footer (crashed recording?): run `maglev bag repair`"
            )
        self._file = self.path.open("rb")
        try:
            summary = make_reader(self._file).get_summary()
            if summary is None or (
                not summary.chunk_indexes and summary.statistics and summary.statistics.message_count
            ):
                raise BagFormatError(
                    self.path, "has no chunk index; rewrite it with `maglev bag repair --force`"
                )
            self._mm = mmap.mmap(self._file.fileno(), 0, access=mmap.ACCESS_READ)
        except BaseException:
            self._file.close()
            raise
        self.summary = summary
        self._buf = np.frombuffer(self._mm, dtype=np.uint8)

    def close(self) -> None:
        """Release the mapping and the file."""
        del self._buf
        self._mm.close()
        self._file.close()

    def __enter__(self) -> McapBag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def topics(self) -> list[BagTopic]:
        """Every topic with its type, count and embedded ros2msg definition."""
        counts = self.summary.statistics.channel_message_counts if self.summary.statistics else {}
        out: dict[str, BagTopic] = {}
        for cid, chan in self.summary.channels.items():
            schema = self.summary.schemas.get(chan.schema_id)
            name = schema.name if schema else ""
            text = schema.data.decode("utf-8") if schema else ""
            prev = out.get(chan.topic)
            n = counts.get(cid, 0) + (prev.message_count if prev else 0)
            out[chan.topic] = BagTopic(chan.topic, name, n, text)
        return list(out.values())

    def find_topics(self, msgtype: str) -> list[str]:
        """Names of the topics carrying ``msgtype`` (analysis finds topics by type, not by name)."""
        return [t.name for t in self.topics() if t.msgtype == msgtype]

    def topic_of_type(self, msgtype: str, topic: str | None = None) -> str:
        """The one topic of ``msgtype`` (or check that ``topic`` has it)."""
        names = self.find_topics(msgtype)
        if topic is not None:
            if topic not in names:
                raise TopicSelectionError(
                    msgtype, f"topic {topic!r} is not in the bag with this type (have {names})"
                )
            return topic
        if len(names) != 1:
            raise TopicSelectionError(
                msgtype, f"need exactly one topic of this type, found {names}; pass topic="
            )
        return names[0]

    def _chunk_records(self, index: ChunkIndex) -> np.ndarray:
        start = index.chunk_start_offset + 1 + 8 + 8 + 8 + 8 + 4 + 4 + len(index.compression) + 8
        if index.compression == "":
            return self._buf[start : start + index.uncompressed_size]
        raw = self._mm[start : start + index.compressed_size]
        if index.compression == "zstd":
            import zstandard

            data = zstandard.ZstdDecompressor().decompress(raw, max_output_size=index.uncompressed_size)
        elif index.compression == "lz4":
            import lz4.frame

            data = lz4.frame.decompress(raw)
        else:
            raise BagFormatError(self.path, f"unsupported chunk compression {index.compression!r}")
        return np.frombuffer(data, dtype=np.uint8)

    def raw_rows(
        self, topic: str, progress: Progress | None = None
    ) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        """Gather a topic's message buffers: ``(log_time_ns (n,), [(indices (k,), rows (k, L)), ...])``.

        ``indices`` place each row group in log-time order; one group per buffer length L.
        """
        cids = {cid for cid, c in self.summary.channels.items() if c.topic == topic}
        if not cids:
            raise TopicSelectionError("", f"topic {topic!r} is not in {self.path}")
        chunks = [c for c in self.summary.chunk_indexes if cids & c.message_index_offsets.keys()]
        total = sum(c.compressed_size for c in chunks) or 1
        times: list[np.ndarray] = []
        groups: dict[int, list[np.ndarray]] = {}
        positions: dict[int, list[np.ndarray]] = {}
        n_done, done = 0, 0
        for chunk in chunks:
            records = self._chunk_records(chunk)
            for cid in sorted(cids & chunk.message_index_offsets.keys()):
                off = chunk.message_index_offsets[cid]
                nbytes = int(self._buf[off + 11 : off + 15].view("<u4")[0])
                pairs = self._buf[off + 15 : off + 15 + nbytes].view("<u8").reshape(-1, 2)
                offsets = pairs[:, 1].astype(np.int64)
                lens = _sliding(records, np.dtype("<u8"))[offsets + 1].astype(np.int64) - 22
                times.append(pairs[:, 0].astype(np.int64))
                lengths = np.unique(lens)
                for length in lengths:
                    sel = np.flatnonzero(lens == length) if lengths.shape[0] > 1 else np.arange(lens.shape[0])
                    rows = _sliding(records, np.dtype(f"V{length}"))[offsets[sel] + _MESSAGE_DATA_OFFSET]
                    groups.setdefault(int(length), []).append(rows)
                    positions.setdefault(int(length), []).append(sel + n_done)
                n_done += offsets.shape[0]
            done += chunk.compressed_size
            if progress is not None:
                progress(done, total)
        log_time = np.concatenate(times) if times else np.zeros(0, np.int64)
        order = np.argsort(log_time, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(order.shape[0])
        out = [
            (rank[np.concatenate(positions[L])], np.concatenate(groups[L]).view(np.uint8).reshape(-1, L))
            for L in sorted(groups)
        ]
        return log_time[order], out


def _sliding(buf: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """View of ``buf`` (uint8) whose element i is ``dtype`` read from bytes ``[i, i + itemsize)`` (no copy).

    Indexing it with message offsets copies each message's bytes in one step (one index per message,
    not one per byte).
    """
    count = buf.shape[0] - dtype.itemsize + 1
    if count <= 0:
        return np.zeros(0, dtype=dtype)
    return np.ndarray(shape=(count,), dtype=dtype, buffer=buf, offset=0, strides=(1,))


def _typedefs(bag_topic: BagTopic) -> dict:
    if not bag_topic.msgdef:
        raise LayoutError(f"{bag_topic.name}: the bag has no message definition for {bag_topic.msgtype}")
    return get_types_from_msg(bag_topic.msgdef, bag_topic.msgtype)


def decode_rows(
    groups: list[tuple[np.ndarray, np.ndarray]], n: int, msgtype: str, typedefs: dict
) -> dict[str, np.ndarray]:
    """Decode row groups (from :meth:`McapBag.raw_rows`) into field arrays of length ``n``."""
    out: dict[str, np.ndarray] = {}
    layouts: list[CdrLayout] = []
    for idx, rows in groups:
        remaining = np.ones(rows.shape[0], dtype=bool)
        while remaining.any():
            first = int(np.flatnonzero(remaining)[0])
            layout = compile_layout(rows[first].tobytes(), msgtype, typedefs)
            layouts.append(layout)
            if len(layouts) > _MAX_LAYOUTS:
                raise LayoutError(f"{msgtype}: more than {_MAX_LAYOUTS} layouts; use read_topic_arrays_slow")
            ok = remaining & layout.matches(rows)
            for name, values in layout.decode(rows[ok]).items():
                if name not in out:
                    out[name] = np.zeros((n, *values.shape[1:]), dtype=values.dtype)
                elif out[name].shape[1:] != values.shape[1:]:
                    raise LayoutError(
                        f"{name}: changes length within the topic "
                        f"({out[name].shape[1:]} vs {values.shape[1:]})"
                    )
                out[name][idx[ok]] = values
            remaining &= ~ok
    return out


def read_topic_arrays(bag_dir: Path | str, topic: str, *, progress: Progress | None = None) -> TopicArrays:
    """All numeric fields of ``topic`` as arrays (bulk decode; see module docstring).

    Raises
    ------
    BagFormatError
        Unfinished or unindexed bag.
    TopicSelectionError
        ``topic`` is not in the bag.
    LayoutError
        A field changes its length within the topic, or a type has no fixed layout.
    """
    with McapBag(bag_dir) as bag:
        info = {t.name: t for t in bag.topics()}
        if topic not in info:
            raise TopicSelectionError("", f"topic {topic!r} is not in {bag.path} (have {sorted(info)})")
        log_time, groups = bag.raw_rows(topic, progress)
        fields = decode_rows(groups, log_time.shape[0], info[topic].msgtype, _typedefs(info[topic]))
        return TopicArrays(topic, info[topic].msgtype, log_time, fields)


def _flatten(prefix: str, value: object, out: dict[str, object]) -> None:
    if isinstance(value, np.ndarray):
        out[prefix] = value
    elif isinstance(value, bool | int | float):
        out[prefix] = value
    elif hasattr(value, "__dataclass_fields__"):
        for name in value.__dataclass_fields__:
            if name != "__msgtype__":
                _flatten(f"{prefix}.{name}" if prefix else name, getattr(value, name), out)


def read_topic_arrays_slow(bag_dir: Path | str, topic: str) -> TopicArrays:
    """Same result as :func:`read_topic_arrays` via rosbags' per-message ``deserialize`` (reference path)."""
    from rosbags.highlevel import AnyReader

    rows: list[dict[str, object]] = []
    times: list[int] = []
    with AnyReader([Path(bag_dir)]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            raise TopicSelectionError("", f"topic {topic!r} is not in {bag_dir}")
        msgtype = conns[0].msgtype
        for conn, t, raw in reader.messages(connections=conns):
            flat: dict[str, object] = {}
            _flatten("", reader.deserialize(raw, conn.msgtype), flat)
            rows.append(flat)
            times.append(t)
    fields = {k: np.asarray([r[k] for r in rows]) for k in (rows[0] if rows else {})}
    return TopicArrays(topic, msgtype, np.asarray(times, dtype=np.int64), fields)
