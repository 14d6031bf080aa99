"""Progress of long runs on stderr: one library (tqdm), one bar, one policy for every command.

Why tqdm (not rich): it has no dependencies and imports in 0.12-0.15 s here (rich: three
dependencies for a console model the CLI does not use), draws only when its stream is a terminal
unless told otherwise, and takes float totals (seconds of plant time) as well as counts.

The policy says whether bars draw: ``None`` (the default) when stderr is a terminal, ``False``
(``--json``: a script reads the output) never, ``True`` (``--progress``) even into a file. The CLI
sets it once per command with :func:`progress_policy`; cores that draw a default bar (the trial
runner) follow it, so a silent command stays silent all the way down.

The ETA is honest in two ways: it comes from the mean rate since the bar's first update (tqdm's
``smoothing=0``; trials finish in bursts from a pool, and a bar created at the first update does
not count the time spent bringing a graph up), and it is shown only once that rate was measured
over ``MIN_ETA_WALL_S`` of wall time and ``MIN_ETA_FRACTION`` of the work. Work of unknown size
(``total=None``: continuation points) shows counts and a rate, never an ETA.
"""

from __future__ import annotations

import contextlib
import functools
import sys
import time
from collections.abc import Callable, Iterator
from typing import IO, Any

__all__ = [
    "MIN_ETA_FRACTION", "MIN_ETA_WALL_S", "ProgressLine", "continuation_bar", "continuation_progress", "iteration_bar",
    "iteration_progress",
    "progress_enabled", "progress_policy",
]

#: An ETA is shown only once the rate was measured over this much wall time (s) ...
MIN_ETA_WALL_S = 1.0
#: ... and over this fraction of the work, so a start-up pause or one early update never makes one.
MIN_ETA_FRACTION = 0.02

_policy: list[bool | None] = [None]


@contextlib.contextmanager
def progress_policy(enabled: bool | None) -> Iterator[None]:
    """Within the block, bars draw per ``enabled`` (None: when stderr is a terminal)."""
    _policy.append(enabled)
    try:
        yield
    finally:
        _policy.pop()


def progress_enabled(stream: IO[str] | None = None) -> bool:
    """Whether a bar on ``stream`` (stderr) draws under the current policy."""
    policy = _policy[-1]
    if policy is not None:
        return policy
    target = stream if stream is not None else sys.stderr
    try:
        return bool(target.isatty())
    except (AttributeError, ValueError):  # closed or not a real file
        return False


@functools.cache
def _bar_class() -> Any:
    """tqdm with the ETA rule of this module (an ``{eta}`` field for the bar format); imported on the
    first bar that draws, so a command that shows none (``--json``, a pipe) does not pay for it."""
    from tqdm import tqdm

    class Bar(tqdm):  # (tqdm ships no type information: mypy.ini)
        monitor_interval = 0  # no monitor thread: updates come from the work itself

        @property
        def format_dict(self) -> dict[str, Any]:
            d: dict[str, Any] = super().format_dict
            done = d["n"] - d["initial"]
            total = d["total"]
            measured = (total is not None and d["elapsed"] >= MIN_ETA_WALL_S and done > 0
                        and done >= MIN_ETA_FRACTION * total)
            d["eta"] = (f"  ETA {tqdm.format_interval((total - d['n']) * d['elapsed'] / done)}"
                        if measured else "")
            return d

    return Bar


_SIZED = "{desc} |{bar:30}| {percentage:5.1f} %{eta}{postfix}"
_UNSIZED = "{desc}: {n_fmt}{unit} [{elapsed}, {rate_fmt}]{postfix}"


class ProgressLine:
    """One progress bar on ``stream`` (stderr), redrawn in place and ended by :meth:`finish`.

    ``update(label, done, total)`` moves it (any unit; ``total=None`` when the size of the work is
    not known); a new ``total`` starts a new bar (the next stage of a command). ``enabled``
    overrides the policy; ``clock`` (s) is injectable for tests.
    """

    def __init__(self, stream: IO[str] | None = None, *, enabled: bool | None = None,
                 clock: Callable[[], float] = time.monotonic, min_interval_s: float = 0.2,
                 unit: str = "") -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = progress_enabled(self.stream) if enabled is None else enabled
        self.clock = clock
        self.min_interval_s = min_interval_s
        self.unit = unit
        self._bar: Any = None  # a tqdm bar while one is open

    def update(self, label: str, done: float, total: float | None, *, postfix: str = "") -> None:
        """Show ``done`` of ``total`` with ``label`` in front and ``postfix`` after the bar."""
        if not self.enabled:
            return
        bar = self._bar
        if bar is None or bar.total != total:
            self._close()
            bar = self._bar = self._open(label, done, total)
        bar.set_description_str(label, refresh=False)
        bar.set_postfix_str(postfix, refresh=False)
        if done > bar.n:
            bar.update(done - bar.n)  # redraws at most once per min_interval_s

    def finish(self, summary: str | None = None) -> None:
        """End the bar (left as it stands), then write ``summary`` (what ran) on a line of its own."""
        self._close()
        if self.enabled and summary is not None:
            self.stream.write(summary + "\n")
            self.stream.flush()

    def __enter__(self) -> ProgressLine:
        return self

    def __exit__(self, *exc: object) -> None:
        self._close()

    def _open(self, label: str, done: float, total: float | None) -> Any:
        bar = _bar_class()(total=total, initial=done, desc=label, file=self.stream, disable=False,
                   mininterval=self.min_interval_s, miniters=0, smoothing=0, delay=0, dynamic_ncols=True,
                   unit=" " + (self.unit or "steps"), bar_format=_SIZED if total is not None else _UNSIZED)
        # tqdm reads time through this attribute: the injected clock, started at the first update
        bar._time = self.clock
        bar.start_t = bar.last_print_t = self.clock()
        return bar

    def _close(self) -> None:
        if self._bar is not None:
            self._bar.close()  # draws the last state once more (an update may have been throttled)
            self._bar = None


def iteration_progress(line: ProgressLine, label: str) -> Callable[[Any, int], None]:
    """A D-K / D,G-K ``callback(record, max_iter)`` on ``line``:
    ``D-K |######----| 60.0 %, iteration 3/5, peak mu 1.021, gamma 1.31`` (max_iter bounds the
    work: an iteration that stops early ends the bar sooner than its ETA said)."""

    def show(record: Any, max_iter: int) -> None:
        line.update(label, record.iteration, max_iter, postfix=(
            f"iteration {record.iteration}/{max_iter}, peak mu {record.peak_mu:.4g}, gamma {record.gamma:.4g}"))

    return show


def continuation_progress(line: ProgressLine, label: str, unit: str = "Hz") -> Callable[[int, Any], None]:
    """A continuation ``callback(period, point)`` on ``line``: ``response curve 2T at 13.9012 Hz: 41 points``
    (a branch's length is not known in advance: a count and a rate, no ETA)."""
    points = 0

    def show(period: int, point: Any) -> None:
        nonlocal points
        points += 1
        line.update(f"{label} {period}T at {point.lam:.6g} {unit}", points, None)

    return show


@contextlib.contextmanager
def iteration_bar(label: str) -> Iterator[Callable[[Any, int], None]]:
    """A bar of its own for one synthesis:
    ``with iteration_bar("dk") as callback: dk_iteration(problem, callback=callback)``."""
    with ProgressLine(unit="iterations") as line:
        yield iteration_progress(line, label)


@contextlib.contextmanager
def continuation_bar(label: str, unit: str = "Hz") -> Iterator[Callable[[int, Any], None]]:
    """A bar of its own for one continuation (see :func:`continuation_progress`)."""
    with ProgressLine(unit="points") as line:
        yield continuation_progress(line, label, unit)
