"""Rebuild a crashed bag: keep every complete record of the MCAP file, write a new summary and
footer, and rebuild ``metadata.yaml`` (topics, counts, custom data) from what was recovered.

A recording killed with SIGKILL leaves an MCAP file without summary or footer and no
``metadata.yaml``; its last chunk may be cut. Records are read in file order; reading stops at
the first record that is cut or whose chunk fails its CRC. The original file is kept beside the
repaired one as ``<name>.mcap.orig``.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Any, BinaryIO

import yaml
from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import parse_qos

from .accounting import accounting_from_json, check_counts
from .errors import BagFormatError
from .manifest import METADATA_FILE, TopicEntry, build_manifest, manifest_yaml, read_manifest, write_manifest
from .metadata import KEY_ACCOUNTING
from .writer import CUSTOM_DATA_RECORD, MCAP_PROFILE

MAGIC = b"\x89MCAP0\r\n"
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_METADATA, _OP_DATA_END, _OP_FOOTER = (
    3,
    4,
    5,
    6,
    12,
    15,
    2,
)


def find_mcap_file(bag_dir: Path) -> Path:
    """The bag's MCAP file: from ``metadata.yaml`` if present, else the only ``*.mcap`` in the directory."""
    bag_dir = Path(bag_dir)
    if not bag_dir.is_dir():
        raise BagFormatError(bag_dir, "is not a bag directory")
    if (bag_dir / METADATA_FILE).is_file():
        files = read_manifest(bag_dir).get("relative_file_paths") or []
        if len(files) == 1 and (bag_dir / files[0]).is_file():
            return bag_dir / files[0]
    found = sorted(bag_dir.glob("*.mcap"))
    if len(found) != 1:
        raise BagFormatError(bag_dir, f"expected exactly one .mcap file, found {len(found)}")
    return found[0]


def mcap_is_complete(path: Path) -> bool:
    """True when the file starts and ends with the MCAP magic and has a footer record."""
    size = path.stat().st_size
    if size < 2 * len(MAGIC) + 29:
        return False
    with path.open("rb") as f:
        head = f.read(len(MAGIC))
        f.seek(size - 37)
        tail = f.read(37)
    return head == MAGIC and tail[-8:] == MAGIC and tail[0] == _OP_FOOTER


def _records(f: BinaryIO, size: int) -> Iterator[tuple[int, bytes, int]]:
    """Top-level ``(opcode, body, end offset)`` until the data section ends or a record is cut."""
    pos = f.tell()
    while pos + 9 <= size:
        head = f.read(9)
        opcode, length = head[0], struct.unpack_from("<Q", head, 1)[0]
        if pos + 9 + length > size:
            return
        body = f.read(length)
        pos += 9 + length
        yield opcode, body, pos
        if opcode in (_OP_DATA_END, _OP_FOOTER):
            return


@dataclass
class RepairReport:
    """Outcome of :func:`repair_bag`.

    ``recovered`` maps topic -> messages kept; ``dropped_bytes`` counts the cut tail; ``accounting``
    compares the recorder's last durable tally with what was recovered (``None`` when absent).
    """

    path: Path
    repaired: bool
    message: str
    recovered: dict[str, int] = field(default_factory=dict)
    dropped_bytes: int = 0
    backup: Path | None = None
    accounting: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return {
            "path": str(self.path),
            "repaired": self.repaired,
            "message": self.message,
            "recovered": dict(self.recovered),
            "message_count": sum(self.recovered.values()),
            "dropped_bytes": self.dropped_bytes,
            "backup": None if self.backup is None else str(self.backup),
            "accounting": self.accounting,
        }


class _Rewriter:
    """Copies schemas, channels, messages and custom data into a new MCAP file."""

    def __init__(self, out: BinaryIO) -> None:
        self.writer = McapWriter(out, compression=CompressionType.NONE)
        self.writer.start(profile=MCAP_PROFILE, library="maglev_experiments bag repair")
        self.schema_ids: dict[int, int] = {}
        self.schema_names: dict[int, str] = {}
        self.channels: dict[int, tuple[int, Channel]] = {}
        self.counts: dict[int, int] = {}
        self.custom: dict[str, str] = {}
        self.start_ns = 2**63 - 1
        self.end_ns = 0

    def add(self, rec: object) -> None:
        if isinstance(rec, Schema) and rec.id not in self.schema_ids:
            self.schema_ids[rec.id] = self.writer.register_schema(rec.name, rec.encoding, rec.data)
            self.schema_names[rec.id] = rec.name
        elif isinstance(rec, Channel) and rec.id not in self.channels:
            new_id = self.writer.register_channel(
                rec.topic, rec.message_encoding, self.schema_ids.get(rec.schema_id, 0), dict(rec.metadata)
            )
            self.channels[rec.id] = (new_id, rec)
            self.counts[rec.id] = 0
        elif isinstance(rec, Message) and rec.channel_id in self.channels:
            self.writer.add_message(
                self.channels[rec.channel_id][0], rec.log_time, rec.data, rec.publish_time, rec.sequence
            )
            self.counts[rec.channel_id] += 1
            self.start_ns = min(self.start_ns, rec.log_time)
            self.end_ns = max(self.end_ns, rec.log_time)
        elif isinstance(rec, Metadata) and rec.name == CUSTOM_DATA_RECORD:
            self.custom.update(rec.metadata)

    def topics(self) -> list[TopicEntry]:
        out = []
        for old_id, (_, chan) in self.channels.items():
            qos_text = chan.metadata.get("offered_qos_profiles", "")
            qos: tuple[Qos, ...] = tuple(parse_qos(yaml.safe_load(qos_text) or [])) if qos_text else ()
            out.append(
                TopicEntry(
                    name=chan.topic,
                    msgtype=self.schema_names.get(chan.schema_id, ""),
                    message_count=self.counts[old_id],
                    type_description_hash=chan.metadata.get("topic_type_hash", ""),
                    offered_qos_profiles=qos,
                    serialization_format=chan.message_encoding,
                )
            )
        return out


def _parse(opcode: int, body: bytes) -> list[object]:
    stream = ReadDataStream(BytesIO(body))
    if opcode == _OP_CHUNK:
        return list(breakup_chunk(Chunk.read(stream), validate_crc=True))
    if opcode == _OP_SCHEMA:
        return [Schema.read(stream)]
    if opcode == _OP_CHANNEL:
        return [Channel.read(stream)]
    if opcode == _OP_MESSAGE:
        return [Message.read(stream, len(body))]
    if opcode == _OP_METADATA:
        return [Metadata.read(stream)]
    return []


def repair_bag(bag_dir: Path | str, *, force: bool = False) -> RepairReport:
    """Rebuild the MCAP summary and ``metadata.yaml`` of the bag in ``bag_dir``.

    Parameters
    ----------
    bag_dir : Path or str
        The bag directory.
    force : bool
        Rewrite even a bag that looks intact (complete MCAP and a manifest).

    Returns
    -------
    RepairReport
        ``repaired`` is False when nothing needed doing.

    Raises
    ------
    BagFormatError
        Not a bag directory, no single MCAP file, or the file does not start as MCAP.
    """
    bag_dir = Path(bag_dir)
    src = find_mcap_file(bag_dir)
    if not force and mcap_is_complete(src) and (bag_dir / METADATA_FILE).is_file():
        return RepairReport(bag_dir, False, "intact: complete MCAP file and metadata.yaml")
    size = src.stat().st_size
    tmp = src.with_name(src.name + ".repairing")
    good_end = len(MAGIC)
    with src.open("rb") as f, tmp.open("wb") as out:
        if f.read(len(MAGIC)) != MAGIC:
            raise BagFormatError(src, "does not start with the MCAP magic")
        rewriter = _Rewriter(out)
        for opcode, body, end in _records(f, size):
            try:
                parsed = _parse(opcode, body)
            except Exception:  # a cut or corrupt record (CRC, short read): stop at the last good one
                break
            for rec in parsed:
                rewriter.add(rec)
            good_end = end
        topics = rewriter.topics()
        info = build_manifest(
            version=9,
            relative_file=src.name,
            topics=topics,
            start_ns=rewriter.start_ns,
            end_ns=rewriter.end_ns,
            custom_data=rewriter.custom,
        )
        for key, value in rewriter.custom.items():
            rewriter.writer.add_metadata(CUSTOM_DATA_RECORD, {key: value})
        rewriter.writer.add_metadata("rosbag2", {"serialized_metadata": manifest_yaml(info)})
        rewriter.writer.finish()
    backup = src.with_name(src.name + ".orig")
    src.replace(backup)
    tmp.replace(src)
    write_manifest(bag_dir, info)
    recovered = {t.name: t.message_count for t in topics}
    accounting = None
    if KEY_ACCOUNTING in rewriter.custom:
        accounts = accounting_from_json(json.loads(rewriter.custom[KEY_ACCOUNTING]))
        check = check_counts(accounts, recovered)
        accounting = {
            "last_durable_tally": {t: a.written for t, a in accounts.items()},
            "recovered_at_least_tally": all(recovered.get(t, 0) >= a.written for t, a in accounts.items()),
            "lost_before_crash": check.lost,
        }
    return RepairReport(
        bag_dir,
        True,
        f"recovered {sum(recovered.values())} messages; "
        f"dropped {size - good_end} bytes of cut or unreadable tail",
        recovered,
        size - good_end,
        backup,
        accounting,
    )
