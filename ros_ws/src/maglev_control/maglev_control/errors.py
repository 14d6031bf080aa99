"""Exceptions of maglev_control. Each subclasses the builtin it refines and names what was wrong."""

from __future__ import annotations


class MaglevControlError(Exception):
    """Base of every error raised by maglev_control."""


class UnknownLawError(MaglevControlError, KeyError):
    """No control law is registered under ``name``; ``known`` lists the registered names."""

    def __init__(self, name: str, known: list[str]) -> None:
        self.name = name
        self.known = known
        super().__init__(f"unknown control law {name!r}; known laws: {', '.join(known) or '(none)'}")

    def __reduce__(self) -> tuple:  # picklable: a trial's error crosses from a worker process
        return type(self), (self.name, self.known)

    def __str__(self) -> str:  # KeyError quotes its argument; we want the sentence
        return str(self.args[0])


class LawRegistrationError(MaglevControlError, TypeError):
    """A class handed to ``register_law`` is not a valid law or its name is taken."""


class SettingsError(MaglevControlError, ValueError):
    """A law setting is unknown, of the wrong type, non-finite or out of its range.

    ``field`` names the setting so the node can report it with the parameter name.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")

    def __reduce__(self) -> tuple:  # picklable: a trial's error crosses from a worker process
        return type(self), (self.field, self.message)


class ControllerDimensionError(MaglevControlError, ValueError):
    """A controller matrix or vector has the wrong shape or non-finite entries; ``name`` names it."""

    def __init__(self, name: str, message: str) -> None:
        self.name = name
        self.message = message
        super().__init__(f"{name}: {message}")

    def __reduce__(self) -> tuple:
        return type(self), (self.name, self.message)


class LawDesignError(MaglevControlError, ValueError):
    """A law cannot be designed for this plant (wrong structure, unstabilisable, Riccati failure)."""


class MeasurementError(MaglevControlError, ValueError):
    """A measurement or command handed to the runtime has the wrong length or non-finite entries."""


class ControllerRejected(MaglevControlError, ValueError):  # noqa: N818 - the name is the contract
    """The node must not accept this controller; nothing was changed.

    ``reason`` is a one-line human-readable cause (it goes into ``SetParametersResult.reason``);
    ``field`` names the setting or matrix at fault when there is one.
    """

    def __init__(self, reason: str, *, field: str | None = None) -> None:
        self.reason = reason
        self.field = field
        super().__init__(reason)

    def __reduce__(self) -> tuple:
        return _rejected, (self.reason, self.field)


def _rejected(reason: str, field: str | None) -> ControllerRejected:
    return ControllerRejected(reason, field=field)
