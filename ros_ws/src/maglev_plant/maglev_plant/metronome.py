"""A thread that keeps a realtime plant's time and hands each due sample to the executor, and the
pacing built on it (ROS-free: the executor comes in as a ``post`` function).

Why not an executor timer: here an ``EventsExecutor`` timer's callback started 124 us after its
nominal time at the median (187 us at the 99th percentile, at 5 kHz), and the timer cost 65-118 us
of CPU a tick with nothing in its callback (``bench/bench_realtime.py``'s bare timer, measured with
``getrusage``): at 5 kHz a third of a core for the clock alone. A thread that sleeps until each
due time and then posts one task to the executor (``Executor.create_task``, thread-safe) had that
task running 38 us after the due time at the median (88 us at the 99th percentile), and the
computation stays on the executor's thread with every other callback of the graph: a controller
switched by a parameter while it levitates is never mid-sample on another thread.

:class:`Metronome` asks ``next_due_s()`` (monotonic s) for the next due time, sleeps until
``lead_s`` before it (``threading.Event.wait``: the GIL is free meanwhile, the last ``SPIN_S`` by
yielding rather than by the kernel's timer slack), and calls ``post()``. It posts again only
once the posted tick has run (:meth:`taken`, called at its end, when the next due time is known):
a stalled executor gets one task, not a queue of them, and the tick it runs computes every sample
due by then.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from maglev_plant.realtime import RealtimeReport, RealtimeSchedule

__all__ = ["SPIN_S", "Metronome", "RealtimePacer"]

#: The last stretch before a post is waited out by yielding (``time.sleep(0)``) instead of a timed
#: wait, whose wake-up comes up to the kernel's timer slack (50 us) late; s.
SPIN_S = 100e-6


class Metronome:
    """Calls ``post()`` from a thread of its own ``lead_s`` before each time ``next_due_s()`` names.

    Parameters
    ----------
    next_due_s : callable () -> float
        The due time (monotonic clock, s) of the next sample not yet computed; read from the
        metronome's thread (a float the executor's thread updates: atomic under the GIL).
    post : callable () -> object
        Hands one tick to the executor (what it returns is not used); an exception from it (the
        executor shut down) ends the thread.
    lead_s : float
        How long before the due time to post (the task's dispatch latency), s, >= 0.
    name : str
        The thread's name (``ps -L`` and ``threading.enumerate`` show it).
    """

    def __init__(self, next_due_s: Callable[[], float], post: Callable[[], object], *, lead_s: float,
                 name: str = "maglev-metronome") -> None:
        if not (lead_s >= 0.0 and lead_s < float("inf")):
            raise ValueError(f"lead_s: must be a finite time >= 0, not {lead_s!r}")
        self._next_due_s = next_due_s
        self._post = post
        self.lead_s = float(lead_s)
        self._stop = threading.Event()
        self._taken = threading.Event()
        self._taken.set()
        self.posts = 0
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def taken(self) -> None:
        """The posted tick has run: the next one may be posted (call it last in the tick, in a
        ``finally``, so ``next_due_s()`` already names the sample after those it computed)."""
        self._taken.set()

    def stop(self, timeout_s: float = 1.0) -> bool:
        """End the thread; True once it has ended (within ``timeout_s``, s)."""
        self._stop.set()
        self._taken.set()  # (wakes a thread waiting for a tick that will never be taken)
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout_s)
        return not self._thread.is_alive()

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    def _run(self) -> None:
        stop, taken = self._stop, self._taken
        while not stop.is_set():
            taken.wait()  # one tick in the executor at a time
            if stop.is_set():
                return
            post_at = self._next_due_s() - self.lead_s
            wait = post_at - time.monotonic()
            if wait > SPIN_S and stop.wait(wait - SPIN_S):
                return
            while time.monotonic() < post_at:
                time.sleep(0)  # (yields the GIL to the executor's thread)
            taken.clear()
            try:
                self._post()
            except Exception:  # the executor is gone: nothing to pace any more
                return
            self.posts += 1


class RealtimePacer:
    """A realtime plant's pacing: its :class:`~maglev_plant.realtime.RealtimeSchedule`, its
    :class:`Metronome`, and the tick that computes the samples due (on the executor's thread).

    Parameters
    ----------
    rate_hz, lead_s : float
        Sample rate (Hz) and how early each tick is posted (s, >= 0).
    advance : callable () -> None
        Computes and publishes one sample.
    finished : callable () -> bool
        True once the plant stopped advancing: the metronome then ends.
    behind : callable (str) -> None
        Told why, at most once a second while samples are late.
    """

    def __init__(self, rate_hz: float, lead_s: float, *, advance: Callable[[], None],
                 finished: Callable[[], bool], behind: Callable[[str], None]) -> None:
        self.rate_hz = float(rate_hz)
        self.lead_s = float(lead_s)
        self._advance = advance
        self._finished = finished
        self._behind = behind
        self.schedule: RealtimeSchedule | None = None  # None until started
        self.metronome: Metronome | None = None

    def start(self, post: Callable[[Callable[[], None]], object], name: str) -> None:
        """Start the clock now (sample 1 due one period later); ``post(tick)`` hands a tick to the
        executor (``Executor.create_task``)."""
        schedule = self.schedule = RealtimeSchedule(self.rate_hz, time.monotonic() + 1.0 / self.rate_hz)
        self.metronome = Metronome(lambda: schedule.due_time_s(schedule.next_index), lambda: post(self.tick),
                                   lead_s=self.lead_s, name=name)
        self.metronome.start()

    def stop(self) -> None:
        if self.metronome is not None:
            self.metronome.stop()

    def report(self) -> RealtimeReport:
        """The accounting so far (all zero before the start)."""
        if self.schedule is None:
            return RealtimeReport(0, 0, 0.0, self.rate_hz, 0.0, True)
        return self.schedule.report(time.monotonic())

    def tick(self) -> None:
        """One tick of the metronome: every sample due by now."""
        schedule, metronome = self.schedule, self.metronome
        if schedule is None or metronome is None:
            return
        try:
            if self._finished():
                metronome.stop(timeout_s=0.0)
                return
            now = time.monotonic()
            wait_s = schedule.due_time_s(schedule.next_index) - now
            if 0.0 < wait_s <= self.lead_s:  # the tick came early by design: wait for the due time
                while time.monotonic() < now + wait_s:
                    pass
                now = time.monotonic()
            for _ in range(schedule.due(now)):
                if self._finished():
                    return
                schedule.record(time.monotonic())
                self._advance()
            if schedule.warning_due(now):
                report = schedule.report(now)
                what = "cannot hold" if not report.holds_rate else "is behind at"
                self._behind(f"realtime {what} {schedule.rate_hz:g} Hz: {report.achieved_rate_hz:.0f} samples/s "
                             f"over the last second, {report.overruns} of {report.samples} samples late by more "
                             f"than a period (worst {report.max_lateness_s * 1e3:.1f} ms)")
        finally:
            metronome.taken()
