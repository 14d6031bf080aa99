"""The protocol contract and its validation helpers."""

from __future__ import annotations

import abc
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import ClassVar

#: An event edge closer than this fraction of a sample to a sample instant is taken to be on it,
#: so ``k * dt_s`` rounding never leaves a 1e-15 sliver of force in the neighbouring sample.
SNAP_FRACTION = 1e-6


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


def require_whole(field: str, value: int, *, minimum: int) -> None:
    """Raise ProtocolError naming ``field`` unless ``value`` is an ``int`` (not bool) >= ``minimum``."""
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise ProtocolError(field, f"must be a whole number >= {minimum}, got {value!r}")


def require_choice(field: str, value: str, choices: Iterable[str]) -> None:
    """Raise ProtocolError naming ``field`` unless ``value`` is one of ``choices``."""
    allowed = tuple(choices)
    if value not in allowed:
        raise ProtocolError(field, f"must be one of {', '.join(map(repr, allowed))}, not {value!r}")


def overlap(time_s: float, dt_s: float, lo_s: float, hi_s: float) -> tuple[float, float]:
    """The part of the sample ``[time_s, time_s + dt_s)`` inside ``[lo_s, hi_s)``, in s.

    Edges within ``SNAP_FRACTION * dt_s`` of a sample instant are moved onto it. Returns
    ``(start, end)`` with ``end <= start`` when the intersection is empty.
    """
    end_s = time_s + dt_s
    tol = SNAP_FRACTION * dt_s
    if abs(lo_s - time_s) < tol:
        lo_s = time_s
    elif abs(lo_s - end_s) < tol:
        lo_s = end_s
    if abs(hi_s - time_s) < tol:
        hi_s = time_s
    elif abs(hi_s - end_s) < tol:
        hi_s = end_s
    return max(time_s, lo_s), min(end_s, hi_s)


@dataclass(frozen=True)
class Excitation:
    """Held over one sample period: voice-coil force (N) and actuator-input offset (A or V)."""

    force_n: float = 0.0
    actuator_offset: float = 0.0


#: The excitation of every quiet sample (shared: ``Excitation`` is immutable).
NO_EXCITATION = Excitation()


@dataclass(frozen=True)
class Protocol(abc.ABC):
    """An excitation schedule over ``total_duration_s`` of plant time.

    Implementers give ``name``, ``total_duration_s`` and ``excitation``; ``excitation`` is called
    once per sample, so it must be pure and O(1) (precompute schedules in ``__post_init__``).
    """

    name: ClassVar[str]

    @property
    @abc.abstractmethod
    def total_duration_s(self) -> float:
        """Plant time the experiment needs, s."""

    @abc.abstractmethod
    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        """Excitation held over the sample period ``[time_s, time_s + dt_s)``."""

    def setpoint_changes(self) -> list[tuple[float, float]]:
        """``(time_s, gap_m)`` set-point changes to apply through the controller; none by default.

        A set-point is a controller parameter, changed at events, not a per-sample input, so it is
        not part of :class:`Excitation`.
        """
        return []

    def describe(self) -> dict[str, object]:
        """JSON-able description (protocol name and parameters) for bag metadata.

        ``protocol_from_dict(d.pop("protocol"), d)`` rebuilds an equal protocol.
        """
        from dataclasses import asdict

        return {"protocol": self.name, **asdict(self)}
