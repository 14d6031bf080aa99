"""Impulse on the voice coil (Inoue Fig. 11) or on every actuator input (Hasegawa 6.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from maglev_experiments.protocols.base import (
    NO_EXCITATION,
    Excitation,
    Protocol,
    ProtocolError,
    require_choice,
    require_finite,
    require_whole,
)


@dataclass(frozen=True)
class ImpulseProtocol(Protocol):
    """A rectangular pulse of area ``impulse`` lasting ``pulse_s`` from ``at_s``
    (repeated ``count`` times every ``period_s``).

    ``target = "voice_coil"``: ``impulse`` is a force impulse in N s.
    ``target = "actuators"``: ``impulse`` is the pulse area on every actuator input
    (A s or V s, the command's unit). The pulse is held over whole samples, its
    height chosen so the delivered area is exactly ``impulse``: pulse ``i`` covers the
    ``round(pulse_s / dt_s)`` (at least one) samples from ``round((at_s + i period_s) / dt_s)``.
    """

    name: ClassVar[str] = "impulse"
    impulse: float = 0.002
    pulse_s: float = 0.002
    at_s: float = 0.1
    duration_s: float = 1.0
    target: str = "voice_coil"
    count: int = 1
    period_s: float = 0.0

    def __post_init__(self) -> None:
        require_finite("impulse", self.impulse)
        require_finite("pulse_s", self.pulse_s, positive=True)
        require_finite("at_s", self.at_s, nonnegative=True)
        require_finite("duration_s", self.duration_s, positive=True)
        require_choice("target", self.target, ("voice_coil", "actuators"))
        require_whole("count", self.count, minimum=1)
        require_finite("period_s", self.period_s, nonnegative=True)
        if self.count > 1 and self.period_s < self.pulse_s:
            raise ProtocolError("period_s", "must be at least pulse_s when count > 1")
        if self.at_s + (self.count - 1) * self.period_s + self.pulse_s > self.duration_s:
            raise ProtocolError("duration_s", "must cover every pulse (at_s + (count-1) period_s + pulse_s)")

    @property
    def total_duration_s(self) -> float:
        return self.duration_s

    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        n_samples = max(1, round(self.pulse_s / dt_s))
        k = round(time_s / dt_s)
        # Only the pulse nearest in continuous time (or a neighbour, after rounding) can hold sample k.
        guess = 0 if self.count == 1 else math.floor((time_s - self.at_s) / self.period_s)
        hit = False
        for i in (guess - 1, guess, guess + 1):
            if 0 <= i < self.count:
                first = round((self.at_s + i * self.period_s) / dt_s)
                hit = hit or first <= k < first + n_samples
        if not hit:
            return NO_EXCITATION
        height = self.impulse / (n_samples * dt_s)
        if self.target == "voice_coil":
            return Excitation(force_n=height)
        return Excitation(actuator_offset=height)
