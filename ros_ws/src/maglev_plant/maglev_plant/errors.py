"""Exceptions of maglev_plant. Each subclasses the builtin it refines."""

from __future__ import annotations


class MaglevPlantError(Exception):
    """Base of every error raised by maglev_plant."""


class ParameterError(MaglevPlantError, ValueError):
    """A model parameter (or parameter file field) is missing, non-finite or out of range.

    ``field`` names the offending parameter so a user can find it in the file.
    """

    def __init__(self, field: str, message: str, *, source: str | None = None) -> None:
        self.field = field
        self.message = message
        self.source = source
        where = f" in {source}" if source else ""
        super().__init__(f"{field}{where}: {message}")


class ModelDimensionError(MaglevPlantError, ValueError):
    """An array handed to a model has the wrong shape or non-finite entries."""


class UnknownModelError(MaglevPlantError, KeyError):
    """No plant model or parameter set is registered under the given name."""

    def __str__(self) -> str:  # KeyError quotes its argument; we want the sentence
        return str(self.args[0]) if self.args else ""


class ModelArgumentError(MaglevPlantError, ValueError):
    """A scalar argument handed to a model method is out of range (an equilibrium gap
    outside ``(contact_gap_m, drop_gap_m)``, a non-positive ``dt_s``, a non-finite force).

    ``argument`` names the offending argument.
    """

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class WireFormatError(MaglevPlantError, ValueError):
    """A CDR buffer or a value does not fit the wire format of ``msgtype``; ``field`` is its dotted name."""

    def __init__(self, msgtype: str, field: str | None, message: str) -> None:
        self.msgtype = msgtype
        self.field = field
        super().__init__(f"{msgtype}.{field}: {message}" if field else f"{msgtype}: {message}")


class UnsupportedFieldError(MaglevPlantError, TypeError):
    """The message type has a field the CDR codec cannot serialize (fixed arrays, bounded types, ...)."""
