"""Send a bag's messages when they are due, ROS-free: the one pacing loop of ``maglev bag play``
(which publishes onto the domain) and ``maglev view --bag`` (which sends to Foxglove clients).

:func:`play_paced` walks :meth:`BagPlayback.messages` once (or until stopped, with ``loop``), waits
for each message's due time (:class:`PlaybackSchedule`) on a ``threading.Event`` that a stop
request sets, so it stops within one wait, and hands the message to ``send``. Its clock is the
steady wall clock: playing a bag is what makes the sim time.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .playback import BagPlayback, PlaybackMessage, PlaybackSchedule

__all__ = ["EARLY_SLACK_NS", "PlayOptions", "PlayReport", "play_paced"]

#: A message less than this early is sent at once (waiting costs more than it saves), ns.
EARLY_SLACK_NS = 200_000


@dataclass(frozen=True)
class PlayOptions:
    """How to play: ``rate`` (speed factor, > 0), ``loop`` (until stopped), ``wait_for_subscribers``
    (before the first message, wait until every played topic has that many subscribers, up to
    ``wait_timeout_s``; 0: do not wait; a player that has no subscribers ignores it)."""

    rate: float = 1.0
    loop: bool = False
    wait_for_subscribers: int = 0
    wait_timeout_s: float = 10.0

    def __post_init__(self) -> None:
        PlaybackSchedule(0, 0, self.rate)  # (checks the rate)
        if self.wait_for_subscribers < 0:
            raise ValueError(f"wait_for_subscribers: must be >= 0, not {self.wait_for_subscribers!r}")
        if not self.wait_timeout_s >= 0:
            raise ValueError(f"wait_timeout_s: must be >= 0 s, not {self.wait_timeout_s!r}")


@dataclass
class PlayReport:
    """What a playback did. Times: ``duration_s`` of log time played, ``wall_s`` from the first
    message's due time to the last message sent, ``scheduled_wall_s`` what the schedule gave
    that span (``duration_s / rate``), ``late_max_s`` the latest any message went out after its due
    time; ``achieved_rate = duration_s / wall_s``; ``unpublished``: messages ``send`` refused."""

    path: str
    rate: float
    messages: int = 0
    topics: dict[str, int] = field(default_factory=dict)
    unpublished: int = 0
    loops: int = 0
    duration_s: float = 0.0
    wall_s: float = 0.0
    scheduled_wall_s: float = 0.0
    late_max_s: float = 0.0
    log_time: str = ""
    generated_clock: bool = False
    stopped: bool = False
    subscribers_matched: bool = True

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form, with ``achieved_rate`` (None when no time passed)."""
        out = dict(self.__dict__)
        out["achieved_rate"] = self.duration_s / self.wall_s if self.wall_s > 0 else None
        return out


def play_paced(playback: BagPlayback, options: PlayOptions, stop: threading.Event,
               send: Callable[[PlaybackMessage], bool], report: PlayReport | None = None) -> PlayReport:
    """Hand every message of ``playback`` to ``send`` at its due time (once, or until ``stop`` with
    ``loop``); ``send`` returns False for a message it could not send. ``report``: one to fill
    (default: a new one)."""
    pb = playback
    if report is None:
        report = PlayReport(str(pb.path), options.rate)
    report.log_time, report.generated_clock = pb.log_time, pb.generates_clock
    counts = dict.fromkeys(pb.topics, 0)
    first_due: int | None = None
    last_sent = 0
    played_ns = 0
    while not stop.is_set():
        schedule: PlaybackSchedule | None = None
        first_log = last_log = 0
        for msg in pb.messages():
            if schedule is None:
                schedule = PlaybackSchedule(msg.log_time_ns, time.monotonic_ns(), options.rate)
                first_log = msg.log_time_ns
                first_due = schedule.start_wall_ns if first_due is None else first_due
            due = schedule.due_wall_ns(msg.log_time_ns)
            early_ns = due - time.monotonic_ns()
            if early_ns > EARLY_SLACK_NS and stop.wait(early_ns * 1e-9):
                break
            if stop.is_set():
                break
            if not send(msg):
                report.unpublished += 1
            last_sent = time.monotonic_ns()
            report.late_max_s = max(report.late_max_s, (last_sent - due) * 1e-9)
            counts[msg.topic] += 1
            report.messages += 1
            last_log = max(last_log, msg.log_time_ns)
        else:
            report.loops += 1
        played_ns += last_log - first_log
        if not options.loop or schedule is None:
            break
    report.stopped = stop.is_set()
    report.topics = {t: n for t, n in counts.items() if n}
    report.duration_s = played_ns * 1e-9
    report.scheduled_wall_s = report.duration_s / options.rate
    report.wall_s = 0.0 if first_due is None else (last_sent - first_due) * 1e-9
    return report
