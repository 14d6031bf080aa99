"""Where trials run: in this process, on a local process pool, or on a Dask cluster.

Every scheduler runs chunks of trial indices with :func:`~maglev_experiments.simulation.trials.run.run_chunk`
and yields the results as chunks complete; :func:`run_trials` reports progress per trial and orders
the results by index. A trial's conditions come from ``(seed, index)`` only, so every scheduler
returns the same results. A new scheduler is a :class:`Scheduler` subclass with
:func:`register_scheduler`.

Worker processes are started with ``spawn`` (or ``forkserver``), never ``fork``: numba and Dask
start threads, and forking a threaded process is unsafe. Each worker compiles the trial loop once,
on its first trial (:attr:`TrialResult.compiled_loop`).
"""

from __future__ import annotations

import abc
import math
import multiprocessing
import os
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, ClassVar, Literal

from maglev_experiments.simulation.trials.errors import SchedulerError, TrialSpecError
from maglev_experiments.simulation.trials.progress import ProgressBar, ProgressCallback
from maglev_experiments.simulation.trials.run import TrialResult, run_chunk, run_trial
from maglev_experiments.simulation.trials.spec import TrialSpec
from maglev_experiments.simulation.trials.summary import TrialSet

__all__ = ["DaskScheduler", "LocalPoolScheduler", "Scheduler", "SerialScheduler", "get_scheduler",
           "register_scheduler", "run_trials"]

#: Chunks per worker: enough for load balance and per-trial-ish progress, few enough to amortise IPC.
CHUNKS_PER_WORKER = 4


def chunked(indices: Sequence[int], n_chunks: int) -> list[list[int]]:
    """Split ``indices`` into at most ``n_chunks`` contiguous chunks of near-equal size."""
    size = max(1, math.ceil(len(indices) / max(1, n_chunks)))
    return [list(indices[i: i + size]) for i in range(0, len(indices), size)]


class Scheduler(abc.ABC):
    """Runs trials of a spec; implementers give ``name`` and :meth:`results`."""

    name: ClassVar[str]

    @abc.abstractmethod
    def results(self, spec: TrialSpec, indices: Sequence[int]) -> Iterator[TrialResult]:
        """Yield the result of every trial in ``indices``, in any order, as they complete."""

    def describe(self) -> str:
        """Short text for the trial set (e.g. ``local(2, spawn)``)."""
        return self.name

    def __enter__(self) -> Scheduler:
        """Hold what the scheduler needs across ``run_trials`` calls (a pool); nothing by default."""
        return self

    def __exit__(self, *exc: object) -> None:
        return None


_SCHEDULERS: dict[str, Callable[..., Scheduler]] = {}


def register_scheduler(cls: type[Scheduler]) -> type[Scheduler]:
    """Class decorator: register ``cls`` under ``cls.name``."""
    _SCHEDULERS[cls.name] = cls
    return cls


@register_scheduler
class SerialScheduler(Scheduler):
    """One trial after the other in this process (the reference)."""

    name: ClassVar[str] = "serial"

    def __init__(self, workers: int | None = None) -> None:
        del workers  # one process

    def results(self, spec: TrialSpec, indices: Sequence[int]) -> Iterator[TrialResult]:
        for i in indices:
            yield run_trial(spec, i)


@register_scheduler
class LocalPoolScheduler(Scheduler):
    """A :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes (default: CPUs).

    Used as a context manager (``with LocalPoolScheduler(2) as pool: run_trials(..., scheduler=pool)``)
    the pool stays open across calls; otherwise each ``run_trials`` starts and stops its own.

    Parameters
    ----------
    workers : int, optional
    start_method : {"spawn", "forkserver"}
        ``"forkserver"`` preloads the trial modules in the fork server, so workers start without
        importing them; each still compiles the trial loop once.
    """

    name: ClassVar[str] = "local"

    def __init__(self, workers: int | None = None,
                 start_method: Literal["spawn", "forkserver"] = "spawn") -> None:
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise TrialSpecError("workers", f"must be a whole number >= 1 or None, not {workers!r}")
        if start_method not in ("spawn", "forkserver"):
            raise TrialSpecError("start_method", f"must be 'spawn' or 'forkserver', not {start_method!r}")
        self.workers = workers or os.cpu_count() or 1
        self.start_method = start_method
        self._pool: ProcessPoolExecutor | None = None

    def describe(self) -> str:
        return f"local({self.workers}, {self.start_method})"

    def __enter__(self) -> LocalPoolScheduler:
        """Keep one pool open across ``run_trials`` calls (start-up and compiling paid once)."""
        if self._pool is None:
            self._pool = self._new_pool(self.workers)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def _new_pool(self, workers: int) -> ProcessPoolExecutor:
        context = multiprocessing.get_context(self.start_method)
        if self.start_method == "forkserver":
            # Workers fork from a server that has imported the trial modules (numpy, scipy, numba,
            # the models): no import per worker. Only takes effect if the server is not running yet.
            context.set_forkserver_preload([run_chunk.__module__])
        return ProcessPoolExecutor(max_workers=workers, mp_context=context)

    def results(self, spec: TrialSpec, indices: Sequence[int]) -> Iterator[TrialResult]:
        chunks = chunked(indices, self.workers * CHUNKS_PER_WORKER)
        pool = self._pool or self._new_pool(min(self.workers, len(chunks)))
        pending = {pool.submit(run_chunk, spec, chunk) for chunk in chunks}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield from future.result()
        finally:
            for future in pending:
                future.cancel()
            if pool is not self._pool:
                pool.shutdown(wait=True, cancel_futures=True)


class DaskScheduler(Scheduler):
    """A Dask cluster: ``distributed.Client(address)``, or a ``Client`` passed in (left open).

    Parameters
    ----------
    client : str or distributed.Client
        Scheduler address (``"tcp://host:8786"``) or a connected client.
    """

    name: ClassVar[str] = "dask"

    def __init__(self, client: Any) -> None:
        self.client = client

    def describe(self) -> str:
        address = self.client if isinstance(self.client, str) else getattr(self.client, "scheduler", None)
        return f"dask({getattr(address, 'address', address)})"

    def results(self, spec: TrialSpec, indices: Sequence[int]) -> Iterator[TrialResult]:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise SchedulerError("scheduler: Dask needs the 'distributed' package") from None
        own = isinstance(self.client, str)
        try:
            client = Client(self.client) if own else self.client
        except OSError as exc:
            raise SchedulerError(f"scheduler: cannot connect to Dask at {self.client!r}: {exc}") from None
        try:
            threads = sum(client.nthreads().values()) or 1
            chunks = chunked(indices, threads * CHUNKS_PER_WORKER)
            futures = client.map(run_chunk, [spec] * len(chunks), chunks, pure=False)
            for future in as_completed(futures):
                yield from future.result()
        finally:
            if own:
                client.close()


def get_scheduler(scheduler: str | Scheduler | Any, workers: int | None = None) -> Scheduler:
    """Resolve ``"serial"``, ``"local"``, a Dask address, a ``distributed.Client`` or a Scheduler."""
    if isinstance(scheduler, Scheduler):
        return scheduler
    if isinstance(scheduler, str):
        if scheduler in _SCHEDULERS:
            return _SCHEDULERS[scheduler](workers)
        if "://" in scheduler or ":" in scheduler:
            return DaskScheduler(scheduler)
        known = sorted(_SCHEDULERS)
        raise SchedulerError(f"scheduler: {scheduler!r} is neither one of {known} nor a Dask address")
    try:
        from distributed import Client
    except ImportError:
        pass  # no Dask installed: not a distributed.Client either
    else:
        if isinstance(scheduler, Client):
            return DaskScheduler(scheduler)
    raise SchedulerError(f"scheduler: cannot run trials on a {type(scheduler).__name__}")


def run_trials(
    spec: TrialSpec,
    n: int,
    *,
    scheduler: str | Scheduler | Any = "local",
    workers: int | None = None,
    progress: ProgressCallback | None = None,
    start: int = 0,
) -> TrialSet:
    """Run trials ``start .. start + n - 1`` of ``spec``.

    Parameters
    ----------
    spec : TrialSpec
    n : int
        Number of trials (>= 1).
    scheduler : {"serial", "local"}, str, distributed.Client or Scheduler
        ``"local"``: a process pool of ``workers``; a string with ``:`` is a Dask scheduler address.
    workers : int, optional
        Processes of the local pool (default: CPUs); ignored by the other schedulers.
    progress : callable, optional
        ``progress(done, total, result)`` after every trial; default: a one-line bar on stderr
        (:class:`ProgressBar`, drawn per the progress policy: on a terminal, or when asked). Pass
        ``lambda *a: None`` for silence.
    start : int
        First trial index (to extend a campaign).

    Returns
    -------
    TrialSet
        Results ordered by index; identical for every scheduler.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise TrialSpecError("n", f"must be a whole number >= 1, not {n!r}")
    if isinstance(start, bool) or not isinstance(start, int) or start < 0:
        raise TrialSpecError("start", f"must be a whole number >= 0, not {start!r}")
    if not isinstance(spec, TrialSpec):
        raise TrialSpecError("spec", f"must be a TrialSpec, not {type(spec).__name__}")
    chosen = get_scheduler(scheduler, workers)
    report = progress if progress is not None else ProgressBar()
    started = time.perf_counter()
    results: list[TrialResult] = []
    for result in chosen.results(spec, range(start, start + n)):
        results.append(result)
        report(len(results), n, result)
    results.sort(key=lambda r: r.index)
    return TrialSet(spec, tuple(results), chosen.describe(), time.perf_counter() - started)
