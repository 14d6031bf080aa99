"""Realtime pacing of a plant, honest about time (ROS-free).

Sample ``k`` of a realtime run is due at ``t0 + k / rate_hz`` on the monotonic clock. Each tick
(:mod:`maglev_plant.metronome`) asks :meth:`RealtimeSchedule.due` how many samples are due now and computes them all
(plant time stays wall time; the held command is what a real DSP that overran would apply).
Each sample records its lateness: the time between its due time and the moment its
computation started. A sample later than one period is an *overrun*. When the schedule is behind
(an overrun in the last second) it asks for a warning at most once a second
(:meth:`warning_due`), and it tells a rate this machine cannot hold from a transient stall: more
than half the samples of the last second overran.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

#: Warnings while behind: at most one per this many seconds.
WARN_PERIOD_S = 1.0
#: Samples computed in one tick at most: the metronome lets go of the sample lock between bursts, so
#: a plant far behind still lets a law switch, its diagnostics and a stop in between.
MAX_BURST = 200


@dataclass(frozen=True)
class RealtimeReport:
    """What a realtime run did: ``samples`` computed, ``overruns`` (late by more than a period),
    ``max_lateness_s`` (largest lateness of any sample), ``achieved_rate_hz`` over the last
    second, ``rate_hz`` asked for, ``holds_rate`` (False when the machine cannot keep up)."""

    samples: int
    overruns: int
    max_lateness_s: float
    rate_hz: float
    achieved_rate_hz: float
    holds_rate: bool

    def to_dict(self) -> dict[str, float | int | bool]:
        return {
            "samples": self.samples,
            "overruns": self.overruns,
            "max_lateness_s": self.max_lateness_s,
            "rate_hz": self.rate_hz,
            "achieved_rate_hz": self.achieved_rate_hz,
            "holds_rate": self.holds_rate,
        }


class RealtimeSchedule:
    """Sample deadlines at ``rate_hz`` from ``start_s`` (monotonic clock, s) and their accounting.

    ``start_s`` is the due time of sample ``first_index`` (normally the next sample after the one
    published at start).
    """

    def __init__(self, rate_hz: float, start_s: float, first_index: int = 1) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"rate_hz: must be a positive finite number of samples per second, not {rate_hz!r}")
        self.rate_hz = float(rate_hz)
        self.period_s = 1.0 / self.rate_hz
        self.start_s = float(start_s)
        self.first_index = int(first_index)
        self.next_index = int(first_index)
        self.samples = 0
        self.overruns = 0
        self.max_lateness_s = 0.0
        self._recent: deque[tuple[float, bool]] = deque()  # (computed at, overran) over the last second
        # Overruns among ``_recent``, kept as samples come and go: `behind` is asked every timer tick,
        # and counting a second of samples each time (5,000 at 5 kHz) cost most of a 5 kHz period.
        self._recent_overruns = 0
        self._last_warning_s = -math.inf

    def due_time_s(self, index: int) -> float:
        """When sample ``index`` is due (monotonic clock, s)."""
        return self.start_s + (index - self.first_index) * self.period_s

    def due(self, now_s: float) -> int:
        """How many samples are due at ``now_s`` and not computed yet (at most :data:`MAX_BURST`)."""
        behind = math.floor((now_s - self.start_s) * self.rate_hz + 1e-9) - (self.next_index - self.first_index) + 1
        return max(0, min(int(behind), MAX_BURST))

    def record(self, started_s: float) -> float:
        """Account the next sample, whose computation started at ``started_s``; its lateness (s)."""
        lateness = max(0.0, started_s - self.due_time_s(self.next_index))
        overran = lateness > self.period_s * (1.0 + 1e-9)  # (a sample exactly one period late is not)
        self.next_index += 1
        self.samples += 1
        self.overruns += overran
        self.max_lateness_s = max(self.max_lateness_s, lateness)
        self._recent.append((started_s, overran))
        self._recent_overruns += overran
        while self._recent[0][0] < started_s - 1.0:
            self._recent_overruns -= self._recent.popleft()[1]
        return lateness

    @property
    def behind(self) -> bool:
        """An overrun among the samples of the last second."""
        return self._recent_overruns > 0

    @property
    def holds_rate(self) -> bool:
        """False when more than half the samples of the last second overran (a sustained shortfall)."""
        return self._recent_overruns * 2 <= len(self._recent)

    def achieved_rate_hz(self, now_s: float) -> float:
        """Samples computed in the last second (or since the start, if shorter), per second."""
        span = min(1.0, max(now_s - self.start_s, self.period_s))
        return sum(1 for t, _ in self._recent if t >= now_s - span) / span

    def warning_due(self, now_s: float) -> bool:
        """True (and the clock restarts) when behind and no warning was asked for in the last second."""
        if not self.behind or now_s - self._last_warning_s < WARN_PERIOD_S:
            return False
        self._last_warning_s = now_s
        return True

    def report(self, now_s: float) -> RealtimeReport:
        return RealtimeReport(self.samples, self.overruns, self.max_lateness_s, self.rate_hz,
                              self.achieved_rate_hz(now_s), self.holds_rate)
