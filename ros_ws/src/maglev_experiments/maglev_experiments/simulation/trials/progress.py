"""Progress of a trial run: a callback ``(done, total, result)`` called once per completed trial."""

from __future__ import annotations

from collections.abc import Callable
from typing import IO

from maglev_experiments.progress import ProgressLine
from maglev_experiments.simulation.trials.run import TrialResult

__all__ = ["ProgressBar", "ProgressCallback"]

ProgressCallback = Callable[[int, int, TrialResult], None]


class ProgressBar:
    """The trials on one :class:`~maglev_experiments.progress.ProgressLine`:
    ``trials |#####-----| 30.0 %  ETA 00:12, 12/40 ok 11 fail 1``; ended when the last one is in.

    Parameters
    ----------
    label : str
        Words in front of the bar.
    stream : file, optional
        Where to write; default ``sys.stderr``. Whether it draws follows the progress policy
        (:func:`maglev_experiments.progress.progress_policy`) unless ``enabled`` says.
    """

    def __init__(self, label: str = "trials", stream: IO[str] | None = None, *,
                 enabled: bool | None = None) -> None:
        self.label = label
        self.line = ProgressLine(stream, enabled=enabled, unit="trials")
        self._ok = 0

    def __call__(self, done: int, total: int, result: TrialResult) -> None:
        if done == 1:
            self._ok = 0
        self._ok += bool(result.success)
        self.line.update(self.label, done, total, postfix=f"{done}/{total} ok {self._ok} fail {done - self._ok}")
        if done >= total:
            self.line.finish()
