"""Play a bag back, ROS-free: its messages as ``(log_time_ns, topic, CDR bytes)`` in log-time order,
``/clock`` generated from the log times when the bag has none, and the wall-clock schedule that
paces them (``rate`` times the recorded speed). The ROS side (``maglev_experiments.nodes.player``)
only publishes what this yields when the schedule says.

Recorded speed is the speed of the log times: plant time in a bag recorded with
``maglev.log_time = plant`` (:mod:`.recorder`), so a lock-step run that went at twice real time
plays at real time; receive (wall) time in bags recorded before that key existed, which then play
at the speed they were recorded at and republish their own ``/clock``.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from mcap.reader import make_reader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import parse_qos

from .errors import BagFormatError, TopicSelectionError
from .metadata import KEY_LOG_TIME
from .repair import find_mcap_file, mcap_is_complete
from .writer import CUSTOM_DATA_RECORD

CLOCK_TOPIC = "/clock"
CLOCK_MSGTYPE = "rosgraph_msgs/msg/Clock"
#: History depth a player's publisher keeps when the bag does not say (DDS discovery carries no
#: depth): deep enough that a reliable subscriber a little behind is re-sent what it missed.
PLAYER_DEPTH = 1000
_CLOCK_HEAD = b"\x00\x01\x00\x00"  # little-endian CDR encapsulation
_TIME = struct.Struct("<iI")


class PlaybackMessage(NamedTuple):
    """One message to publish: its log time (ns), topic and serialized CDR bytes."""

    log_time_ns: int
    topic: str
    data: bytes


@dataclass(frozen=True)
class PlaybackTopic:
    """A topic to play: name, ``pkg/msg/Name`` type, the QoS its recorded publishers offered and
    the ros2msg definition the bag embeds (empty for a generated ``/clock``)."""

    name: str
    msgtype: str
    offered_qos_profiles: tuple[Qos, ...] = ()
    definition: str = ""

    @property
    def qos(self) -> Qos:
        """The QoS to offer on playback (see :func:`playback_qos`)."""
        return playback_qos(self.offered_qos_profiles)


def playback_qos(offered: Sequence[Qos]) -> Qos:
    """One QoS that every recorded publisher's subscribers accept, as rosbag2's player adapts them:
    reliable only if every publisher was, transient-local only if every publisher was (else
    best-effort, volatile); keep-last with the deepest recorded depth, or :data:`PLAYER_DEPTH` when
    none is known; deadline, lifespan and liveliness left to the defaults. No record (a bag from
    before QoS was recorded): reliable, volatile."""
    reliable = all(q.reliability == QosReliability.RELIABLE for q in offered)
    transient = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offered)
    depth = max((q.depth for q in offered if q.history == QosHistory.KEEP_LAST and q.depth > 0), default=0)
    zero = QosTime(0, 0)
    return Qos(
        QosHistory.KEEP_LAST,
        depth or PLAYER_DEPTH,
        QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        QosDurability.TRANSIENT_LOCAL if transient else QosDurability.VOLATILE,
        zero,
        zero,
        QosLiveliness.SYSTEM_DEFAULT,
        zero,
        False,
    )


def clock_cdr(time_ns: int) -> bytes:
    """A serialized ``rosgraph_msgs/Clock`` at ``time_ns``."""
    sec, nanosec = divmod(int(time_ns), 1_000_000_000)
    return _CLOCK_HEAD + _TIME.pack(sec, nanosec)


def with_clock(messages: Iterable[PlaybackMessage], *, period_ns: int = 0) -> Iterator[PlaybackMessage]:
    """``messages`` with a ``/clock`` message at the log time before the first message of each new
    log time, at most one per ``period_ns`` of log time (0: at every new log time)."""
    last: int | None = None
    for msg in messages:
        t = msg.log_time_ns
        if last is None or (t > last and t - last >= period_ns):
            last = t
            yield PlaybackMessage(t, CLOCK_TOPIC, clock_cdr(t))
        yield msg


@dataclass(frozen=True)
class PlaybackSchedule:
    """When a message is due on the wall clock: ``start_wall_ns + (log_time_ns - start_log_ns) / rate``."""

    start_log_ns: int
    start_wall_ns: int
    rate: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"rate: must be a positive finite speed factor, not {self.rate!r}")

    def due_wall_ns(self, log_time_ns: int) -> int:
        """Wall time (ns, the clock of ``start_wall_ns``) at which the message logged at ``log_time_ns`` is due."""
        return self.start_wall_ns + round((log_time_ns - self.start_log_ns) / self.rate)

    def wall_span_ns(self, log_span_ns: int) -> int:
        """Wall time a log-time span takes at this rate, ns."""
        return round(log_span_ns / self.rate)


class BagPlayback:
    """A finished (or repaired) bag opened for playback.

    Parameters
    ----------
    bag_dir : Path or str
        rosbag2 directory with one MCAP file.
    topics : sequence of str, optional
        Play only these (default: every topic); an unknown name raises :class:`TopicSelectionError`.
    clock : bool
        Play ``/clock``: the bag's own, or generated from the log times (:func:`with_clock`) if it
        has none.
    clock_period_ns : int
        Generated ``/clock``: at most one per this much log time (0: at every new log time).
    """

    def __init__(self, bag_dir: Path | str, *, topics: Sequence[str] | None = None, clock: bool = True,
                 clock_period_ns: int = 0) -> None:
        self.path = Path(bag_dir)
        self.mcap_path = find_mcap_file(self.path)
        if not mcap_is_complete(self.mcap_path):
            raise BagFormatError(self.path, "is not finished (a crashed recording? run `maglev bag repair DIR`)")
        if clock_period_ns < 0:
            raise ValueError(f"clock_period_ns: must be >= 0, not {clock_period_ns!r}")
        with self.mcap_path.open("rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            custom: dict[str, str] = {}
            for record in reader.iter_metadata():
                if record.name == CUSTOM_DATA_RECORD:
                    custom.update(record.metadata)
        if summary is None:
            raise BagFormatError(self.mcap_path, "has no summary (run `maglev bag repair DIR`)")
        recorded: dict[str, PlaybackTopic] = {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            qos = tuple(parse_qos(channel.metadata.get("offered_qos_profiles", "")))
            recorded[channel.topic] = PlaybackTopic(channel.topic, schema.name if schema else "", qos,
                                                    schema.data.decode("utf-8", "replace") if schema else "")
        if topics is not None:
            unknown = sorted(set(topics) - recorded.keys())
            if unknown:
                raise TopicSelectionError("topics", f"{', '.join(unknown)} not in {self.path} "
                                          f"(it has {', '.join(sorted(recorded))})")
        chosen = set(recorded) if topics is None else set(topics)
        self.generates_clock = clock and CLOCK_TOPIC not in recorded
        if clock:
            chosen.add(CLOCK_TOPIC)
        else:
            chosen.discard(CLOCK_TOPIC)
        self._played = sorted(chosen & recorded.keys())
        self.topics: dict[str, PlaybackTopic] = {t: recorded[t] for t in self._played}
        if self.generates_clock:
            self.topics[CLOCK_TOPIC] = PlaybackTopic(CLOCK_TOPIC, CLOCK_MSGTYPE, ())
        self.clock_period_ns = int(clock_period_ns)
        #: The clock of the log times: "plant" or "receive" (absent key: a bag from before it, receive).
        self.log_time = custom.get(KEY_LOG_TIME, "receive")
        stats = summary.statistics
        counts = stats.channel_message_counts if stats else {}
        self.message_count = sum(n for cid, n in counts.items() if summary.channels[cid].topic in self._played)
        self.start_ns = stats.message_start_time if stats else 0
        self.end_ns = stats.message_end_time if stats else 0

    def messages(self) -> Iterator[PlaybackMessage]:
        """The chosen topics' messages in log-time order (ties in recorded order), ``/clock`` included."""
        def recorded() -> Iterator[PlaybackMessage]:
            if not self._played:
                return
            with self.mcap_path.open("rb") as f:
                for _, channel, message in make_reader(f).iter_messages(topics=self._played, log_time_order=True):
                    yield PlaybackMessage(message.log_time, channel.topic, message.data)

        if self.generates_clock:
            return with_clock(recorded(), period_ns=self.clock_period_ns)
        return recorded()


__all__ = [
    "CLOCK_MSGTYPE", "CLOCK_TOPIC", "PLAYER_DEPTH", "BagPlayback", "PlaybackMessage",
    "PlaybackSchedule", "PlaybackTopic", "clock_cdr", "playback_qos", "with_clock",
]  # fmt: skip
