"""A thread that keeps a realtime plant's time and computes each sample when it is due, and the
pacing built on it (ROS-free: the lock and the work come in as arguments).

Why the samples are computed on a thread of their own, not on the executor's: handing a tick to
an ``EventsExecutor`` costs more than the sample. An executor timer's callback started 124 us after
its nominal time at the median (187 us at the 99th percentile, at 5 kHz) and cost 65-118 us of CPU
a tick with nothing in it; a task posted from a thread (``Executor.create_task``) started 38 us
late at the median and cost 36 us of CPU a tick more than calling the same function on the thread
(44.5 against 8.6 us a tick, empty work, 5 kHz, ``getrusage``). On its own thread, with the
kernel's timer slack set to 1 us (``prctl(PR_SET_TIMERSLACK)``, Linux, per thread), a timed wait
wakes 8 us after the due time at the median (26 us at the 99th percentile), with no spinning.

What keeps it safe beside the executor: the thread computes each sample holding ``lock`` (the
process's :attr:`~maglev_plant.local_delivery.LocalDelivery.sample_lock`); an executor callback that
hands something to a sample in several steps (a controller's law switch) takes the same lock, so it
lands between two samples, never in one. Everything else a sample reads is replaced whole by one
assignment (the held command, the held force), which the GIL makes atomic.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

from maglev_plant.realtime import RealtimeReport, RealtimeSchedule

__all__ = ["SPIN_S", "TIMER_SLACK_NS", "Metronome", "RealtimePacer", "set_timer_slack"]

#: The timer slack asked for on the metronome's thread, ns (the kernel's default is 50 us: a timed
#: wait then wakes up to 50 us late, a quarter of a 5 kHz period).
TIMER_SLACK_NS = 1000
#: Where the slack cannot be set (not Linux), the last stretch before a due time is waited out by
#: yielding (``time.sleep(0)``) instead, s.
SPIN_S = 100e-6
_PR_SET_TIMERSLACK = 29


def set_timer_slack(slack_ns: int) -> bool:
    """Set the calling thread's timer slack (Linux ``prctl``); False where that is not possible."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        return int(libc.prctl(_PR_SET_TIMERSLACK, ctypes.c_ulong(slack_ns), 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


class Metronome:
    """Calls ``tick()`` from a thread of its own at each time ``next_due_s()`` names, holding ``lock``.

    Parameters
    ----------
    next_due_s : callable () -> float
        The due time (monotonic clock, s) of the next sample not yet computed; asked after each tick.
    tick : callable () -> None
        Computes the samples due (called with ``lock`` held). An exception from it ends the thread
        (:attr:`error` keeps it): the caller's tick reports its own failures first.
    lock : context manager
        Held while ``tick()`` runs (a ``threading.RLock``, so the tick may take it again).
    name : str
        The thread's name (``threading.enumerate`` shows it).
    """

    def __init__(self, next_due_s: Callable[[], float], tick: Callable[[], None], *, lock: Any,
                 name: str = "maglev-metronome") -> None:
        self._next_due_s = next_due_s
        self._tick = tick
        self._lock = lock
        self._stop = threading.Event()
        self.ticks = 0
        #: Whether the thread got its fine timer slack (None until it runs).
        self.precise_timer: bool | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout_s: float = 1.0) -> bool:
        """End the thread; True once it has ended (within ``timeout_s``, s). From the thread itself
        (a tick that finds the run over) it only asks: the thread ends after that tick."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout_s)
        return not self._thread.is_alive() or self._thread is threading.current_thread()

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    def _run(self) -> None:
        self.precise_timer = set_timer_slack(TIMER_SLACK_NS)
        spin_s = 0.0 if self.precise_timer else SPIN_S
        stop, lock, monotonic = self._stop, self._lock, time.monotonic
        while not stop.is_set():
            due_s = self._next_due_s()
            wait_s = due_s - monotonic()
            if wait_s > spin_s and stop.wait(wait_s - spin_s):
                return
            while monotonic() < due_s:
                time.sleep(0)  # (only without the fine slack: yields the GIL meanwhile)
            with lock:
                if stop.is_set():
                    return
                try:
                    self._tick()
                except BaseException as exc:  # (kept for whoever stops the thread; nothing to pace any more)
                    self.error = exc
                    return
            self.ticks += 1


class RealtimePacer:
    """A realtime plant's pacing: its :class:`~maglev_plant.realtime.RealtimeSchedule`, its
    :class:`Metronome`, and the tick that computes the samples due (on the metronome's thread).

    Parameters
    ----------
    rate_hz : float
        Sample rate, Hz.
    advance : callable () -> None
        Computes and publishes one sample.
    finished : callable () -> bool
        True once the plant stopped advancing: the metronome then ends.
    behind : callable (str) -> None
        Told why, at most once a second while samples are late.
    failed : callable (BaseException) -> None
        Told when ``advance`` (or ``behind``) raised: the run ends there (the metronome stops).
    """

    def __init__(self, rate_hz: float, *, advance: Callable[[], None], finished: Callable[[], bool],
                 behind: Callable[[str], None], failed: Callable[[BaseException], None]) -> None:
        self.rate_hz = float(rate_hz)
        self._advance = advance
        self._finished = finished
        self._behind = behind
        self._failed = failed
        self.schedule: RealtimeSchedule | None = None  # None until started
        self.metronome: Metronome | None = None
        self._lock: Any = None

    def start(self, lock: Any, name: str) -> None:
        """Start the clock now (sample 1 due one period later) and the thread that computes the
        samples, each holding ``lock``."""
        self._lock = lock
        schedule = self.schedule = RealtimeSchedule(self.rate_hz, time.monotonic() + 1.0 / self.rate_hz)
        self.metronome = Metronome(lambda: schedule.due_time_s(schedule.next_index), self.tick, lock=lock,
                                   name=name)
        self.metronome.start()

    def stop(self) -> None:
        """End the thread (before the nodes it publishes through are destroyed)."""
        if self.metronome is not None:
            self.metronome.stop()

    def report(self) -> RealtimeReport:
        """The accounting so far (all zero before the start); from any thread (it holds the lock the
        samples are computed under)."""
        if self.schedule is None:
            return RealtimeReport(0, 0, 0.0, self.rate_hz, 0.0, True)
        with self._lock:
            return self.schedule.report(time.monotonic())

    def tick(self) -> None:
        """One tick of the metronome: every sample due by now. Whatever raises in it (a sample, the
        behind-schedule report) ends the pacing through ``failed``: never a thread gone silently."""
        schedule, metronome = self.schedule, self.metronome
        if schedule is None or metronome is None:
            return
        try:
            self._compute_due(schedule, metronome)
        except Exception as exc:
            metronome.stop()
            self._failed(exc)

    def _compute_due(self, schedule: RealtimeSchedule, metronome: Metronome) -> None:
        if self._finished():
            metronome.stop()
            return
        now = time.monotonic()
        for _ in range(schedule.due(now)):
            if self._finished():
                metronome.stop()
                return
            schedule.record(time.monotonic())
            self._advance()
        if schedule.warning_due(now):
            report = schedule.report(now)
            what = "cannot hold" if not report.holds_rate else "is behind at"
            self._behind(f"realtime {what} {schedule.rate_hz:g} Hz: {report.achieved_rate_hz:.0f} samples/s "
                         f"over the last second, {report.overruns} of {report.samples} samples late by more "
                         f"than a period (worst {report.max_lateness_s * 1e3:.1f} ms)")
