"""Exceptions of ``maglev_control.robust``. Each subclasses the builtin it refines.

Bad input raises one of these; a numerical outcome (non-convergence, an infeasible
gamma) is returned as a result with ``success`` and ``message`` instead.
"""

from __future__ import annotations


class RobustError(Exception):
    """Base of every error raised by ``maglev_control.robust``."""


class BlockStructureError(RobustError, ValueError):
    """A block-structure specification is malformed or does not fit a matrix.

    ``token`` names the offending part of the specification (or argument).
    """

    def __init__(self, token: str, message: str) -> None:
        self.token = token
        super().__init__(f"{token}: {message}")


class DimensionError(RobustError, ValueError):
    """An array or system argument has the wrong shape or non-finite entries.

    ``argument`` names the offending argument.
    """

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class OptionError(RobustError, ValueError):
    """An option dataclass was given a value outside its documented range."""

    def __init__(self, option: str, message: str) -> None:
        self.option = option
        super().__init__(f"{option}: {message}")


class SynthesisInputError(RobustError, ValueError):
    """A generalized plant violates an assumption of H-infinity synthesis.

    ``check`` names the failed assumption (``"D12 rank"``, ``"imaginary-axis zeros"``, ...).
    """

    def __init__(self, check: str, message: str) -> None:
        self.check = check
        super().__init__(f"{check}: {message}")


class ControllerFileError(RobustError, ValueError):
    """A controller file is malformed, inconsistent, non-finite or not stabilising.

    ``field`` names the offending field of the file (``"A"``, ``"metadata.sample"``...).
    """

    def __init__(self, field: str, message: str, *, path: str | None = None) -> None:
        self.field = field
        self.path = path
        where = f" in {path}" if path else ""
        super().__init__(f"{field}{where}: {message}")


class UnknownNameError(RobustError, KeyError):
    """No problem or synthesis method is registered under the given name."""

    def __str__(self) -> str:  # KeyError quotes its argument; we want the sentence
        return str(self.args[0]) if self.args else ""
