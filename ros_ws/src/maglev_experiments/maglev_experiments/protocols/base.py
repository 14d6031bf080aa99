"""The protocol contract and its validation helpers."""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import ClassVar


class ProtocolError(ValueError):
    """A protocol parameter is missing or out of range; ``field`` names it."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


def require_finite(field: str, value: float, *, positive: bool = False, nonnegative: bool = False) -> None:
    """Raise ProtocolError naming ``field`` unless ``value`` is finite (and positive/non-negative)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ProtocolError(field, f"must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ProtocolError(field, f"must be > 0, got {value!r}")
    if nonnegative and value < 0:
        raise ProtocolError(field, f"must be >= 0, got {value!r}")


@dataclass(frozen=True)
class Excitation:
    """Held over one sample period: voice-coil force (N) and actuator-input offset (A or V)."""

    force_n: float = 0.0
    actuator_offset: float = 0.0


@dataclass(frozen=True)
class Protocol(abc.ABC):
    """An excitation schedule over ``total_duration_s`` of plant time."""

    name: ClassVar[str]

    @property
    @abc.abstractmethod
    def total_duration_s(self) -> float:
        """Plant time the experiment needs, s."""

    @abc.abstractmethod
    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        """Excitation held over the sample period ``[time_s, time_s + dt_s)``."""

    def describe(self) -> dict[str, object]:
        """JSON-able description (protocol name and parameters) for bag metadata."""
        from dataclasses import asdict

        return {"protocol": self.name, **asdict(self)}
