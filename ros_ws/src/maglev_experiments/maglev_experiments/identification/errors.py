"""Exceptions of ``maglev_experiments.identification``. Each subclasses the builtin it refines.

Bad input raises (an argument, a field, a topic of a recording); a numerical outcome (a fit that did
not converge, a segment in which the body never let go) is a result with ``success`` and
``message``, never an exception.
"""

from __future__ import annotations

__all__ = ["IdentificationError", "IdentificationInputError", "RecordingError"]


class IdentificationError(Exception):
    """Base of every error raised by ``maglev_experiments.identification``."""


class IdentificationInputError(IdentificationError, ValueError):
    """An argument is unusable (shape, finiteness, range, too few points); ``argument`` names it."""

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class RecordingError(IdentificationError, ValueError):
    """A recording cannot be used for identification; ``field`` names the topic or metadata field."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")
