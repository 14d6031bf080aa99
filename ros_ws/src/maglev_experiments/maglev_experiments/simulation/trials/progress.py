"""Progress reporting: a callback ``(done, total, result)`` called once per completed trial."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

from maglev_experiments.simulation.trials.run import TrialResult

__all__ = ["ProgressBar", "ProgressCallback"]

ProgressCallback = Callable[[int, int, TrialResult], None]


class ProgressBar:
    """A one-line bar on ``stream`` (stderr): ``[#####-----] 12/40 ok 11 fail 1 3.2 s``.

    Parameters
    ----------
    width : int
        Characters of the bar.
    stream : file, optional
        Where to write; default ``sys.stderr``.
    """

    def __init__(self, width: int = 30, stream: TextIO | None = None) -> None:
        self.width = width
        self.stream = stream
        self._ok = 0
        self._started = time.perf_counter()

    def __call__(self, done: int, total: int, result: TrialResult) -> None:
        stream = self.stream or sys.stderr
        if done == 1:
            self._ok = 0
            self._started = time.perf_counter()
        self._ok += bool(result.success)
        filled = round(self.width * done / max(total, 1))
        line = (f"[{'#' * filled}{'-' * (self.width - filled)}] {done}/{total} ok {self._ok} "
                f"fail {done - self._ok} {time.perf_counter() - self._started:.1f} s")
        if _is_terminal(stream):
            stream.write("\r" + line + ("\n" if done == total else ""))
        elif done == total or 10 * done // max(total, 1) != 10 * (done - 1) // max(total, 1):
            stream.write(line + "\n")  # a log file gets a line per tenth, not a carriage-return soup
        else:
            return
        stream.flush()


def _is_terminal(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
