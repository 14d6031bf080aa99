"""ROS-free core of the recorder node: serialized messages in, a crash-safe rosbag2 bag out.

The rclpy node subscribes raw (``raw=True``) to every topic and hands each callback's bytes to the
topic's :meth:`BagRecorder.inbox` (or calls :meth:`BagRecorder.receive`); nothing is deserialized.
Types come from a typestore (standard ROS 2 types plus ``maglev_interfaces``) so each topic's full
message definition and RIHS01 hash are embedded and any MCAP/rosbags reader decodes the bag
without this workspace.

Log time (``log_time="plant"``, what the recorder node uses): each message's MCAP ``log_time`` is
the plant time of the message and ``publish_time`` its wall-clock receive time. A topic registered
with ``plant_stamp_of`` (messages stamped by the plant: per-sample data, plant events, ``/clock``)
is logged at its own stamp; any other message at the latest plant time recorded before it, which
is what rosbag2's recorder with ``use_sim_time`` writes (receive time on ``/clock``). Own stamps
rather than the latest ``/clock`` because they are exact whatever the path: a sample's messages all
log at the sample's time even when ``/clock`` is decimated, off, or comes through DDS while the
samples come in-process. Messages before the first plant time are held and logged at it (they came
before the plant's first sample); a recording that hears no plant time in its first
:data:`EARLY_LIMIT` messages falls back to receive time for all of them. Custom data
``maglev.log_time`` says which clock a bag's log times are on (absent: receive time, as every bag
recorded before this key existed). ``log_time="receive"``: the times given are the log times.
"""

from __future__ import annotations

import struct
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from rosbags.interfaces import Qos
from rosbags.typesys.store import Typestore

from .accounting import CountCheck, TopicAccount, accounting_to_json, check_counts
from .errors import RecorderStateError
from .metadata import (
    KEY_ACCOUNTING,
    KEY_EXPERIMENT,
    KEY_LOG_TIME,
    KEY_SWEEP_STEPS,
    ExperimentMetadata,
    SweepStep,
    sweep_steps_to_json,
)
from .typestore import maglev_typestore, message_definition
from .writer import BagWriter, WriterOptions

#: Messages an inbox queues before they are written (about 70 samples of the rig's 7 topics).
INBOX_BATCH = 512
#: Messages held before the first plant time is known; past it the bag logs receive time.
EARLY_LIMIT = 20_000
LogTime = Literal["plant", "receive"]
#: builtin_interfaces/Time (int32 sec, uint32 nanosec), read at offset 4 by :func:`leading_stamp_ns`.
LEADING_STAMP = struct.Struct("<iI")


def leading_stamp_ns(data: bytes | memoryview) -> int:
    """The ``builtin_interfaces/Time`` a serialized message starts with, ns: ``header.stamp`` of a
    message whose first field is its header, ``clock`` of ``rosgraph_msgs/Clock`` (after the 4-byte
    little-endian CDR encapsulation header, aligned as it is)."""
    sec, nanosec = LEADING_STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


def normalize_msgtype(msgtype: str) -> str:
    """``pkg/Name`` or ``pkg/msg/Name`` -> ``pkg/msg/Name`` (the form bags store)."""
    parts = msgtype.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and all(parts):
        return msgtype.strip()
    raise ValueError(f"msgtype: {msgtype!r} is not 'pkg/msg/Name'")


@dataclass(frozen=True)
class _Slot:
    """What the writing side needs of a topic."""

    topic: str
    account: TopicAccount
    sequence_of: Callable[[bytes], int] | None
    plant_stamp_of: Callable[[bytes | memoryview], int] | None = None


@dataclass(frozen=True)
class _Deferred:
    """A topic whose channel is written with its first message (its publishers' QoS known by then)."""

    msgtype: str
    msgdef: str
    type_hash: str
    offered_qos_of: Callable[[], Sequence[Qos]]


@dataclass(frozen=True)
class RecordingReport:
    """What a closed recording holds: per-topic accounting and the check against the bag."""

    path: Path
    accounts: dict[str, TopicAccount]
    check: CountCheck
    flushes: int


class BagRecorder:
    """Record serialized messages into a rosbag2 (MCAP) bag at ``path``.

    Parameters
    ----------
    path : Path or str
        Bag directory to create.
    typestore : Typestore, optional
        Source of message definitions; default :func:`~.typestore.maglev_typestore`.
    options : WriterOptions, optional
        Chunking / flushing / compression.
    experiment : ExperimentMetadata, optional
        Stored at open as custom data ``maglev.experiment``.
    log_time : {"receive", "plant"}
        Which clock MCAP ``log_time`` is on (see the module docstring); ``"plant"`` keeps the
        receive time as ``publish_time``.
    """

    def __init__(
        self,
        path: Path | str,
        *,
        typestore: Typestore | None = None,
        options: WriterOptions | None = None,
        experiment: ExperimentMetadata | None = None,
        log_time: LogTime = "receive",
    ) -> None:
        if log_time not in ("plant", "receive"):
            raise ValueError(f"log_time: must be 'plant' or 'receive', not {log_time!r}")
        self._writer = BagWriter(path, options)
        self.log_time: LogTime = log_time
        self._plant_ns: int | None = None  # latest plant time recorded (log_time "plant")
        self._early: list[tuple[_Slot, bytes | memoryview, int, int | None]] = []  # before the first plant time
        self._slots: dict[str, _Slot] = {}
        self._deferred: dict[str, _Deferred] = {}
        self._store = typestore
        self._experiment = experiment
        self._accounts: dict[str, TopicAccount] = {}
        self._sweep: list[SweepStep] = []
        self._flushes_seen = 0
        self._report: RecordingReport | None = None
        self._lock = threading.RLock()  # executor threads may deliver callbacks concurrently
        self._queued: list[tuple[_Slot, bytes, int]] = []  # inbox messages not yet written, in arrival order

    @property
    def path(self) -> Path:
        """Bag directory."""
        return self._writer.path

    def open(self) -> BagRecorder:
        """Create the bag; writes the experiment metadata if given."""
        if self._store is None:
            self._store = maglev_typestore()
        self._writer.open()
        if self.log_time == "receive":
            self._writer.set_custom_data(KEY_LOG_TIME, "receive")
        if self._experiment is not None:
            self.set_experiment(self._experiment)
        return self

    def __enter__(self) -> BagRecorder:
        return self.open()

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if self._report is None:
            self.close()

    def set_experiment(self, experiment: ExperimentMetadata) -> None:
        """Store (or replace) the experiment metadata."""
        self._experiment = experiment
        self._writer.set_custom_data(KEY_EXPERIMENT, experiment.to_json())

    def add_sweep_step(self, step: SweepStep) -> None:
        """Append a sweep step to custom data ``maglev.sweep_steps`` (written at once)."""
        self._sweep.append(step)
        self._writer.set_custom_data(KEY_SWEEP_STEPS, sweep_steps_to_json(self._sweep))

    def set_custom_data(self, key: str, value: str) -> None:
        """Any other rosbag2 custom-data entry (keys ``maglev.*`` are reserved for this module)."""
        if key.startswith("maglev."):
            raise ValueError(f"key: {key!r} is reserved; use set_experiment / add_sweep_step")
        self._writer.set_custom_data(key, value)

    def add_topic(
        self,
        topic: str,
        msgtype: str,
        *,
        offered_qos_profiles: Sequence[Qos] = (),
        offered_qos_of: Callable[[], Sequence[Qos]] | None = None,
        plant_stamp_of: Callable[[bytes | memoryview], int] | None = None,
        msgdef: str | None = None,
        type_hash: str | None = None,
    ) -> None:
        """Register a topic before its first message (to record its QoS; otherwise optional).

        ``offered_qos_of``: asked for the publishers' QoS when the topic's first message is written
        (or at close if none came), and the channel written then; otherwise the channel is written
        now with ``offered_qos_profiles``. ``plant_stamp_of``: reads the plant time (ns) from a
        message's bytes (log time ``"plant"``: the message logs at it, e.g. :func:`leading_stamp_ns`).
        ``msgdef``/``type_hash`` override the typestore for types it does not know.
        """
        mtype = normalize_msgtype(msgtype)
        if topic in self._slots:
            return
        if msgdef is None or type_hash is None:
            assert self._store is not None, "open() first"
            msgdef, type_hash = message_definition(self._store, mtype)
        if offered_qos_of is None:
            self._writer.add_topic(
                topic, mtype, msgdef=msgdef, type_hash=type_hash, offered_qos_profiles=offered_qos_profiles
            )
        else:
            self._deferred[topic] = _Deferred(mtype, msgdef, type_hash, offered_qos_of)
        account = self._accounts.setdefault(topic, TopicAccount())
        self._slots[topic] = _Slot(topic, account, None, plant_stamp_of)

    def _register_deferred(self, topic: str) -> None:
        d = self._deferred.pop(topic)
        self._writer.add_topic(topic, d.msgtype, msgdef=d.msgdef, type_hash=d.type_hash,
                               offered_qos_profiles=tuple(d.offered_qos_of()))

    def receive(
        self,
        topic: str,
        msgtype: str,
        data: bytes | memoryview,
        receive_time_ns: int,
        sequence: int | None = None,
    ) -> None:
        """Record one serialized message received at ``receive_time_ns`` (publisher ``sequence`` if known)."""
        with self._lock:
            self._require_recording()
            self._write_queued()  # what the inboxes hold came first
            if topic not in self._slots:
                self.add_topic(topic, msgtype)
            self._write_one(self._slots[topic], data, receive_time_ns, sequence)

    def inbox(
        self, topic: str, msgtype: str, *, sequence_of: Callable[[bytes], int] | None = None
    ) -> Callable[[bytes], None]:
        """A listener for ``topic``: call it with each message's bytes as it arrives.

        Each call stamps the message with its receive time and queues it; queued messages are
        written in arrival order once :data:`INBOX_BATCH` are waiting, and before any
        :meth:`receive`, :meth:`accounts`, :meth:`flush` or :meth:`close`. Why: a listener called
        inside a publishing rig's sample must cost that sample as little as possible, and writing
        a batch at once costs a third of writing each message in between the rig's own work
        (bench_recording). A SIGKILL loses the queue with the open chunk, as before.
        ``sequence_of`` reads the publisher's sequence from the bytes (``None``: not known).
        """
        self.add_topic(topic, msgtype)
        slot = _Slot(topic, self._accounts[topic], sequence_of, self._slots[topic].plant_stamp_of)
        queued, now, write = self._queued, time.time_ns, self._write_queued

        def listener(data: bytes) -> None:
            queued.append((slot, data, now()))
            if len(queued) >= INBOX_BATCH:
                write()

        return listener

    def _require_recording(self) -> None:
        if self._report is not None:
            raise RecorderStateError(f"recorder for {self.path} is closed")

    def _write_queued(self) -> None:
        with self._lock:
            queued = self._queued
            n = len(queued)
            batch = queued[:n]
            del queued[:n]  # only what was taken: a listener on another thread may be appending
            if self._report is not None:
                return  # arrived after close: not part of the recording
            for slot, data, receive_time_ns in batch:
                sequence = None
                if slot.sequence_of is not None:
                    try:
                        sequence = slot.sequence_of(data)
                    except ValueError:  # a malformed message is recorded as it came, its sequence unknown
                        pass
                self._write_one(slot, data, receive_time_ns, sequence)

    def _write_one(self, slot: _Slot, data: bytes | memoryview, receive_time_ns: int, sequence: int | None) -> None:
        if self.log_time == "receive":
            self._write_at(slot, data, receive_time_ns, receive_time_ns, sequence)
            return
        log_time_ns: int | None
        if slot.plant_stamp_of is not None:
            try:
                log_time_ns = slot.plant_stamp_of(data)
            except (ValueError, struct.error):  # a malformed message logs at the latest plant time
                log_time_ns = self._plant_ns
            else:
                self._plant_time_heard(log_time_ns)
        else:
            log_time_ns = self._plant_ns
        if log_time_ns is None:
            self._hold_early(slot, data, receive_time_ns, sequence)
        else:
            self._write_at(slot, data, log_time_ns, receive_time_ns, sequence)

    def _plant_time_heard(self, plant_ns: int) -> None:
        if self._plant_ns is None:
            self._plant_ns = plant_ns
            self._writer.set_custom_data(KEY_LOG_TIME, "plant")
            early, self._early = self._early, []
            for slot, data, receive_time_ns, sequence in early:
                self._write_at(slot, data, plant_ns, receive_time_ns, sequence)
        elif plant_ns > self._plant_ns:
            self._plant_ns = plant_ns

    def _hold_early(self, slot: _Slot, data: bytes | memoryview, receive_time_ns: int, sequence: int | None) -> None:
        self._early.append((slot, data, receive_time_ns, sequence))
        if len(self._early) >= EARLY_LIMIT:
            self._fall_back_to_receive_time()

    def _fall_back_to_receive_time(self) -> None:
        """No plant time came: the bag logs receive time throughout (one clock per bag)."""
        self.log_time = "receive"
        self._writer.set_custom_data(KEY_LOG_TIME, "receive")
        early, self._early = self._early, []
        for slot, data, receive_time_ns, sequence in early:
            self._write_at(slot, data, receive_time_ns, receive_time_ns, sequence)

    def _write_at(
        self, slot: _Slot, data: bytes | memoryview, log_time_ns: int, receive_time_ns: int, sequence: int | None
    ) -> None:
        account, topic = slot.account, slot.topic
        if self._deferred and topic in self._deferred:
            self._register_deferred(topic)
        account.note(sequence)
        self._writer.write(topic, data, log_time_ns, publish_time_ns=receive_time_ns,
                           sequence=0 if sequence is None else sequence)
        account.written += 1
        if self._writer.flush_count != self._flushes_seen:  # a chunk just became durable: so does the tally
            self._flushes_seen = self._writer.flush_count
            self._writer.set_custom_data(KEY_ACCOUNTING, accounting_to_json(self._accounts))

    def accounts(self) -> dict[str, TopicAccount]:
        """Per-topic counters so far (a copy)."""
        self._write_queued()
        return {t: TopicAccount(**a.__dict__) for t, a in self._accounts.items()}

    def flush(self) -> None:
        """Make everything received so far durable (chunk closed, file flushed, tally stored)."""
        with self._lock:
            self._write_queued()
            self._writer.flush()
            self._flushes_seen = self._writer.flush_count
            self._writer.set_custom_data(KEY_ACCOUNTING, accounting_to_json(self._accounts))

    def close(self) -> RecordingReport:
        """Store the final accounting, close the bag and check its counts."""
        with self._lock:
            if self._report is not None:
                return self._report
            self._write_queued()
            if self._early:  # no plant time in the whole recording
                self._fall_back_to_receive_time()
            for topic in list(self._deferred):  # subscribed, never heard: listed with its publishers' QoS
                self._register_deferred(topic)
            self._writer.set_custom_data(KEY_ACCOUNTING, accounting_to_json(self._accounts))
            info = self._writer.close()
            bag_counts = {
                t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]
            }
            self._report = RecordingReport(
                self.path, self.accounts(), check_counts(self._accounts, bag_counts), self._writer.flush_count
            )
            return self._report
