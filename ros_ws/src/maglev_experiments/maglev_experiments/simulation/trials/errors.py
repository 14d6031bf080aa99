"""Exceptions of ``maglev_experiments.simulation.trials``; each subclasses the builtin it refines.

Bad input (a spec field, a scheduler, a trial count) raises one of these. A trial whose body
touches the magnet, drops or never settles is not an exception: it is a
:class:`~maglev_experiments.simulation.trials.run.TrialResult` with ``success = False`` and its ``failure``.
"""

from __future__ import annotations

__all__ = ["SchedulerError", "TrialSpecError", "TrialsError"]


class TrialsError(Exception):
    """Base of every error raised by the Monte-Carlo trial machinery."""


class TrialSpecError(TrialsError, ValueError):
    """A field of a trial spec (or an argument of ``run_trials``) is invalid; ``field`` names it."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class SchedulerError(TrialsError, ValueError):
    """The scheduler argument names no known scheduler, or the scheduler cannot run."""
