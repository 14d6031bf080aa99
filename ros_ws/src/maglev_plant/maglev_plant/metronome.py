"""A thread that keeps a realtime plant's time and hands each due sample to the executor (ROS-free).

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

__all__ = ["SPIN_S", "Metronome"]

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
