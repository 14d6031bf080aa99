"""A streaming MCAP writer whose per-message cost is one ``struct`` pack and two array appends.

Why not ``mcap.writer.Writer`` for messages: it builds a ``Message`` dataclass and five separate
field writes per message (4-11 us here), which made the recorder cost the in-process rig more than
half of its rate (bench_recording). The file layout is the one that writer produces (records from
``mcap.records``, so readers see nothing new): header; schemas and channels in the data section as
they are registered; chunks, each followed by one message index per channel; metadata records as
they are set; then data end, and a summary of schemas, channels, statistics, chunk and metadata
indexes and summary offsets, with its CRC, before the footer. Only the message records of a chunk
are packed here (``Message`` layout: opcode, length, channel, sequence, log time, publish time).
"""

from __future__ import annotations

import struct
import sys
import zlib
from array import array
from collections.abc import Callable
from typing import BinaryIO, Literal

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

MCAP_MAGIC = b"\x89MCAP0\r\n"
Compression = Literal["none", "zstd", "lz4"]
_MESSAGE_HEADER = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log, publish time
_MESSAGE_FIXED_BYTES = 22  # channel 2 + sequence 4 + log time 8 + publish time 8
_CHUNK_HEAD = struct.Struct("<BQQQQI")  # opcode, length, start, end, uncompressed size, uncompressed CRC
_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, length, channel, byte length of the (time, offset) pairs


def _compressor(compression: Compression) -> tuple[str, Callable[[bytes], bytes] | None]:
    if compression == "none":
        return "", None
    if compression == "zstd":
        import zstandard

        return "zstd", zstandard.ZstdCompressor().compress
    if compression == "lz4":
        import lz4.frame

        return "lz4", lz4.frame.compress
    raise ValueError(f"compression: must be 'none', 'zstd' or 'lz4', not {compression!r}")


class McapFile:
    """Write an MCAP file to ``stream`` (a binary file opened for writing), chunk by chunk.

    Chunks close only when :meth:`close_chunk` is called (the caller decides when: size, period,
    crash safety); :meth:`finish` closes the last one and writes the summary. Times are ns.
    """

    def __init__(self, stream: BinaryIO, *, compression: Compression = "none") -> None:
        self._stream = stream
        self._compression, self._compress = _compressor(compression)
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk = bytearray()
        self._index: dict[int, array] = {}  # channel -> interleaved (log time, offset in chunk)
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._offset = 0  # bytes written to the stream so far
        self._finished = False

    # -- records outside chunks ------------------------------------------------------------------
    def _write(self, data: bytes | bytearray) -> None:
        self._stream.write(data)
        self._offset += len(data)

    def _write_record(self, record: McapRecord) -> int:
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._write(data)
        return len(data)

    def start(self, profile: str, library: str) -> None:
        """Magic and header."""
        self._write(MCAP_MAGIC)
        self._write_record(Header(profile=profile, library=library))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Write a schema record; returns its id (1, 2, ...)."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._write_record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]) -> int:
        """Write a channel record; returns its id (1, 2, ...)."""
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=dict(metadata),
        )
        self._channels.append(channel)
        self._index[channel.id] = array("Q")
        self._counts[channel.id] = 0
        self._write_record(channel)
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a metadata record now (before the open chunk, as ``mcap.writer.Writer`` does)."""
        offset = self._offset
        length = self._write_record(Metadata(name=name, metadata=dict(data)))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))

    # -- messages --------------------------------------------------------------------------------
    def add_message(
        self, channel_id: int, log_time: int, data: bytes | memoryview, publish_time: int, sequence: int
    ) -> None:
        """Append one message to the open chunk (``sequence`` must fit 32 bits, times 64)."""
        chunk = self._chunk
        index = self._index[channel_id]
        index.append(log_time)
        index.append(len(chunk))
        chunk += _MESSAGE_HEADER.pack(
            Opcode.MESSAGE, _MESSAGE_FIXED_BYTES + len(data), channel_id, sequence, log_time, publish_time
        )
        chunk += data

    @property
    def chunk_bytes(self) -> int:
        """Bytes of message records in the open chunk."""
        return len(self._chunk)

    def message_counts(self) -> dict[int, int]:
        """Messages added so far per channel id (the open chunk included)."""
        return {cid: n + len(self._index[cid]) // 2 for cid, n in self._counts.items()}

    @property
    def time_range_ns(self) -> tuple[int, int] | None:
        """``(first, last)`` log time of the closed chunks; None before the first closes."""
        return None if self._start_ns is None else (self._start_ns, self._end_ns)

    def close_chunk(self) -> bool:
        """Write the open chunk and its message indexes; False when it held no message."""
        indexes = {cid: idx for cid, idx in self._index.items() if idx}
        if not indexes:
            return False
        records = bytes(self._chunk)
        start = min(min(idx[0::2]) for idx in indexes.values())
        end = max(max(idx[0::2]) for idx in indexes.values())
        payload = records if self._compress is None else self._compress(records)
        name = self._compression.encode()
        body_length = 8 + 8 + 8 + 4 + 4 + len(name) + 8 + len(payload)
        chunk_offset = self._offset
        self._write(
            _CHUNK_HEAD.pack(Opcode.CHUNK, body_length, start, end, len(records), zlib.crc32(records))
            + struct.pack("<I", len(name))
            + name
            + struct.pack("<Q", len(payload))
        )
        self._write(payload)
        chunk_length = self._offset - chunk_offset
        index_offsets: dict[int, int] = {}
        index_start = self._offset
        for cid, idx in indexes.items():
            index_offsets[cid] = self._offset
            if sys.byteorder != "little":
                idx.byteswap()
            pairs = idx.tobytes()
            self._write(_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(pairs), cid, len(pairs)) + pairs)
            self._counts[cid] += len(idx) // 2
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=start,
                message_end_time=end,
                chunk_start_offset=chunk_offset,
                chunk_length=chunk_length,
                message_index_offsets=index_offsets,
                message_index_length=self._offset - index_start,
                compression=self._compression,
                compressed_size=len(payload),
                uncompressed_size=len(records),
            )
        )
        self._start_ns = start if self._start_ns is None else min(self._start_ns, start)
        self._end_ns = max(self._end_ns, end)
        self._chunk = bytearray()
        self._index = {cid: array("Q") for cid in self._index}
        return True

    # -- summary ---------------------------------------------------------------------------------
    def finish(self) -> None:
        """Close the last chunk; write data end, the summary and the footer (the stream stays open)."""
        if self._finished:
            raise ValueError("finish: the MCAP file is finished already")
        self.close_chunk()
        self._write_record(DataEnd(data_section_crc=0))
        summary_start = self._offset
        builder = RecordBuilder()
        offsets: list[SummaryOffset] = []
        statistics = Statistics(
            message_count=sum(self._counts.values()),
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=0,
            metadata_count=len(self._metadata_indexes),
            chunk_count=len(self._chunk_indexes),
            message_start_time=self._start_ns or 0,
            message_end_time=self._end_ns,
            channel_message_counts={cid: n for cid, n in self._counts.items() if n},
        )
        groups: list[tuple[Opcode, list]] = [
            (Opcode.SCHEMA, list(self._schemas)),
            (Opcode.CHANNEL, list(self._channels)),
            (Opcode.STATISTICS, [statistics]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        for opcode, records in groups:
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(opcode, summary_start + group_start, builder.count - group_start))
        summary_offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        # The footer's CRC covers the summary and the footer's fields up to the CRC itself.
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start),
                         zlib.crc32(summary))
        self._write(summary)
        self._write_record(Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
                                  summary_crc=crc))
        self._write(MCAP_MAGIC)
        self._finished = True
