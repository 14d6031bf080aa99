"""A crash-safe rosbag2 writer: one MCAP file (``ros2`` profile) plus ``metadata.yaml``.

Why not ``rosbags.rosbag2.Writer``: its MCAP storage closes a chunk only when it passes 1 MiB and
never flushes the file, so after a SIGKILL up to a MiB plus the file buffer is lost, and chunk
size is not configurable. Here chunks are closed and the file flushed when a chunk reaches
``chunk_size_bytes`` or ``flush_period_ns`` of message time has passed, so a killed recording keeps
every complete chunk. Custom data is also written as MCAP metadata records as soon as it is set,
so :func:`~maglev_experiments.bags.repair.repair_bag` recovers it. The MCAP records come from
:class:`~.mcap_file.McapFile` (the recorder's per-message path: see there why not mcap's writer).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import BinaryIO, Literal

from rosbags.interfaces import Qos

from .errors import BagFormatError, RecorderStateError
from .manifest import RosbagVersion, TopicEntry, build_manifest, manifest_yaml, qos_to_yaml, write_manifest
from .mcap_file import McapFile

MCAP_PROFILE = "ros2"
CUSTOM_DATA_RECORD = "rosbag2_custom_data"  # our crash-safe copy of custom_data, latest value wins


@dataclass(frozen=True)
class WriterOptions:
    """How a :class:`BagWriter` trades crash safety for throughput.

    Attributes
    ----------
    chunk_size_bytes : int
        Close the current chunk (and flush) once its records exceed this many bytes.
    flush_period_ns : int
        Also close and flush once this much publish (receive) time, ns, passed since the last flush
        (log time when no publish time is given); 0 disables.
    compression : {"none", "zstd", "lz4"}
        Chunk compression.
    fsync : bool
        ``os.fsync`` after each flush (survives power loss, not only SIGKILL; slower).
    version : {8, 9}
        rosbag2 metadata version.
    """

    chunk_size_bytes: int = 256 * 1024
    flush_period_ns: int = 500_000_000
    compression: Literal["none", "zstd", "lz4"] = "none"
    fsync: bool = False
    version: RosbagVersion = 9

    def __post_init__(self) -> None:
        if not (isinstance(self.chunk_size_bytes, int) and self.chunk_size_bytes >= 1024):
            raise ValueError(f"chunk_size_bytes: must be an int >= 1024, not {self.chunk_size_bytes!r}")
        if not (isinstance(self.flush_period_ns, int) and self.flush_period_ns >= 0):
            raise ValueError(f"flush_period_ns: must be an int >= 0, not {self.flush_period_ns!r}")
        if self.compression not in ("none", "zstd", "lz4"):
            raise ValueError(f"compression: must be 'none', 'zstd' or 'lz4', not {self.compression!r}")
        if self.version not in (8, 9):
            raise ValueError(f"version: rosbag2 metadata version must be 8 or 9, not {self.version!r}")


@dataclass
class _Channel:
    entry: TopicEntry
    channel_id: int


class BagWriter:
    """Write a rosbag2 directory ``path`` holding ``<name>_0.mcap`` and ``metadata.yaml``.

    Use as a context manager, or call :meth:`open` / :meth:`close`. Message data must be CDR
    (what ``rclpy.serialization.serialize_message`` or rosbags' ``serialize_cdr`` return).
    """

    def __init__(self, path: Path | str, options: WriterOptions | None = None) -> None:
        self.path = Path(path)
        self.options = options or WriterOptions()
        self.mcap_path = self.path / f"{self.path.name}_0.mcap"
        self._file: BinaryIO | None = None
        self._mcap: McapFile | None = None
        self._closed = False
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, _Channel] = {}
        self._custom: dict[str, str] = {}
        self._closed_counts: dict[int, int] = {}
        self._last_flush_ns: int | None = None
        self._chunk_limit = self.options.chunk_size_bytes
        self._period_ns = self.options.flush_period_ns
        self.flush_count = 0

    # -- state -------------------------------------------------------------------------------
    def _require_open(self) -> McapFile:
        if self._mcap is None:
            raise RecorderStateError(f"bag {self.path} is {'closed' if self._closed else 'not open'}")
        return self._mcap

    def open(self) -> BagWriter:
        """Create the directory and the MCAP file (refuses an existing path)."""
        if self._mcap is not None or self._closed:
            raise RecorderStateError(f"bag {self.path} was already opened")
        if self.path.exists():
            raise BagFormatError(self.path, "exists already; a bag is never overwritten")
        self.path.mkdir(parents=True)
        self._file = self.mcap_path.open("xb")
        self._mcap = McapFile(self._file, compression=self.options.compression)
        from maglev_experiments import __version__

        self._mcap.start(profile=MCAP_PROFILE, library=f"maglev_experiments {__version__}")
        self._flush_file()
        return self

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if self._mcap is not None:
            self.close()

    # -- content -----------------------------------------------------------------------------
    def add_topic(
        self,
        topic: str,
        msgtype: str,
        *,
        msgdef: str,
        type_hash: str,
        offered_qos_profiles: Sequence[Qos] = (),
    ) -> str:
        """Register ``topic`` of ``msgtype`` with its ros2msg definition and RIHS01 hash."""
        mcap = self._require_open()
        if topic in self._channels:
            known = self._channels[topic].entry.msgtype
            if known != msgtype:
                raise ValueError(f"topic: {topic!r} is registered as {known}, not {msgtype}")
            return topic
        if msgtype not in self._schemas:
            self._schemas[msgtype] = mcap.register_schema(msgtype, "ros2msg", msgdef.encode("utf-8"))
        meta = {
            "offered_qos_profiles": qos_to_yaml(offered_qos_profiles, 9),
            "topic_type_hash": type_hash,
        }
        cid = mcap.register_channel(topic, "cdr", self._schemas[msgtype], meta)
        entry = TopicEntry(topic, msgtype, 0, type_hash, tuple(offered_qos_profiles))
        self._channels[topic] = _Channel(entry, cid)
        return topic

    def has_topic(self, topic: str) -> bool:
        """Whether ``topic`` was registered."""
        return topic in self._channels

    def write(
        self,
        topic: str,
        data: bytes | memoryview,
        log_time_ns: int,
        *,
        publish_time_ns: int | None = None,
        sequence: int = 0,
    ) -> None:
        """Append one serialized message; ``sequence`` (publisher's counter) is stored modulo 2**32.

        This is the recorder's per-message path: nothing here that a chunk close can do instead."""
        mcap = self._mcap or self._require_open()
        try:
            channel_id = self._channels[topic].channel_id
        except KeyError:
            raise ValueError(f"topic: {topic!r} was not registered with add_topic") from None
        log_time_ns = int(log_time_ns)
        # (the flush period runs on publish time: a crash loses at most that much wall time of a
        # recording whose log time is the plant's, however fast the plant runs)
        publish_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        mcap.add_message(channel_id, log_time_ns, data, publish_ns, int(sequence) & 0xFFFFFFFF)
        last = self._last_flush_ns
        if last is None:
            self._last_flush_ns = publish_ns
        elif mcap.chunk_bytes >= self._chunk_limit or (
            self._period_ns and publish_ns - last >= self._period_ns
        ):
            self.flush()
            self._last_flush_ns = publish_ns

    def set_custom_data(self, key: str, value: str) -> None:
        """Set a rosbag2 ``custom_data`` entry (also written to the MCAP file at once)."""
        mcap = self._require_open()
        if not isinstance(key, str) or not isinstance(value, str):
            raise TypeError(f"custom_data {key!r}: key and value must be str")
        self._custom[key] = value
        mcap.add_metadata(CUSTOM_DATA_RECORD, {key: value})
        self._flush_file()

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic so far."""
        counts = self._mcap.message_counts() if self._mcap is not None else self._closed_counts
        return {t: counts.get(c.channel_id, 0) for t, c in self._channels.items()}

    # -- durability --------------------------------------------------------------------------
    def _flush_file(self) -> None:
        assert self._file is not None
        self._file.flush()
        if self.options.fsync:
            os.fsync(self._file.fileno())

    def flush(self) -> None:
        """Close the current chunk and flush the file: everything written so far survives a SIGKILL."""
        if self._require_open().close_chunk():
            self.flush_count += 1
        self._flush_file()

    def close(self) -> dict:
        """Finish the MCAP summary, write ``metadata.yaml``; returns the manifest mapping."""
        mcap = self._require_open()
        mcap.close_chunk()  # so that the counts and the time range are final
        counts = self._closed_counts = mcap.message_counts()
        start_ns, end_ns = mcap.time_range_ns or (2**63 - 1, 0)
        info = build_manifest(
            version=self.options.version,
            relative_file=self.mcap_path.name,
            topics=[replace(c.entry, message_count=counts[c.channel_id]) for c in self._channels.values()],
            start_ns=start_ns,
            end_ns=end_ns,
            custom_data=self._custom,
        )
        mcap.add_metadata("rosbag2", {"serialized_metadata": manifest_yaml(info)})
        mcap.finish()
        self._flush_file()
        assert self._file is not None
        self._file.close()
        self._file = None
        self._mcap = None
        self._closed = True
        write_manifest(self.path, info)
        return info
