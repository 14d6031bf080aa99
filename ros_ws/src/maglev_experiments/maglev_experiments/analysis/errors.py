"""Exceptions of ``maglev_experiments.analysis``. Each subclasses the builtin it refines."""

from __future__ import annotations


class AnalysisError(Exception):
    """Base of every error raised by ``maglev_experiments.analysis``."""


class AnalysisInputError(AnalysisError, ValueError):
    """An argument or signal is unusable; ``argument`` names it."""

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        super().__init__(f"{argument}: {message}")
