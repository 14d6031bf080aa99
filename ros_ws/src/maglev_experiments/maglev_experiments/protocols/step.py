"""Step disturbances (Hata 8.2: on the amplifier input voltage) and set-point changes (Hata Table 8.2.1)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from maglev_experiments.protocols.base import (
    MAX_GAP_M,
    NO_EXCITATION,
    Excitation,
    ParameterChange,
    Protocol,
    ProtocolError,
    overlap,
    require_choice,
    require_finite,
    require_gaps,
)

#: A set-point above this is taken for a unit mistake (mm given as m).
MAX_SETPOINT_GAP_M = MAX_GAP_M


@dataclass(frozen=True)
class StepProtocol(Protocol):
    """A constant ``amplitude`` added from ``at_s`` for ``hold_s`` (0: to the end of the run).

    ``target = "actuators"``: added to every actuator input, in the command's unit (``unit_hint``
    records which, e.g. ``"V"`` for Hata's voltage-driven amplifier or ``"A"``).
    ``target = "voice_coil"``: a voice-coil force in N (``unit_hint`` empty or ``"N"``).

    Each sample holds the step's average over ``[t, t + dt)``, so the delivered area is exactly
    ``amplitude x hold`` at any sample rate; when ``at_s`` falls on a sample instant (the usual case)
    the step is clean: zero before that sample, ``amplitude`` from it on.

    Parameters
    ----------
    amplitude : float
        Step height (command unit or N; any sign).
    target : str
        ``"actuators"`` or ``"voice_coil"``.
    unit_hint : str
        The unit of ``amplitude`` for people and metadata (not used in the computation).
    at_s : float
        Step time, s (>= 0, before ``duration_s``).
    hold_s : float
        Time the step is held, s (>= 0; 0 = until the end).
    duration_s : float
        Total plant time, s.
    """

    name: ClassVar[str] = "step"
    amplitude: float
    target: str = "actuators"
    unit_hint: str = ""
    at_s: float = 0.5
    hold_s: float = 0.0
    duration_s: float = 3.0

    def __post_init__(self) -> None:
        require_finite("amplitude", self.amplitude)
        require_choice("target", self.target, ("actuators", "voice_coil"))
        if not isinstance(self.unit_hint, str):
            raise ProtocolError("unit_hint", f"must be a string such as 'V' or 'A', got {self.unit_hint!r}")
        if self.target == "voice_coil" and self.unit_hint not in ("", "N"):
            raise ProtocolError("unit_hint", f"a voice-coil step is a force in N, not {self.unit_hint!r}")
        require_finite("at_s", self.at_s, nonnegative=True)
        require_finite("hold_s", self.hold_s, nonnegative=True)
        require_finite("duration_s", self.duration_s, positive=True)
        if self.at_s >= self.duration_s:
            raise ProtocolError("at_s", f"must be before duration_s = {self.duration_s!r}")
        if self.at_s + self.hold_s > self.duration_s:
            raise ProtocolError("hold_s", f"at_s + hold_s must not pass duration_s = {self.duration_s!r}")
        end_s = self.duration_s if self.hold_s == 0 else self.at_s + self.hold_s
        # Derived attributes of a frozen dataclass, declared here so that they are not fields.
        self._end_s: float
        object.__setattr__(self, "_end_s", float(end_s))

    @property
    def total_duration_s(self) -> float:
        return self.duration_s

    @property
    def end_s(self) -> float:
        """Time the step is released, s (``duration_s`` when held to the end)."""
        return self._end_s

    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        lo_s, hi_s = overlap(time_s, dt_s, self.at_s, self._end_s)
        if hi_s <= lo_s:
            return NO_EXCITATION
        whole = lo_s == time_s and hi_s == time_s + dt_s
        value = self.amplitude if whole else self.amplitude * ((hi_s - lo_s) / dt_s)
        return Excitation(force_n=value) if self.target == "voice_coil" else Excitation(actuator_offset=value)


@dataclass(frozen=True)
class SetpointProtocol(Protocol):
    """Set-point changes with no excitation: at ``change_times_s[i]`` the gap set-point becomes
    ``setpoint_gaps_m[i]`` (e.g. Hata Table 8.2.1: 4.10 mm and 5.90 mm from 5.00 mm).

    Each is a :class:`~.base.ParameterChange` of the controller's ``setpoint_gap_m``
    (:meth:`parameter_changes`), first used for the command of its sample; ``excitation`` is always zero.

    Parameters
    ----------
    setpoint_gaps_m : tuple of float, shape (n,)
        New set-points, m (0 < gap < ``MAX_SETPOINT_GAP_M``).
    change_times_s : tuple of float, shape (n,)
        When each applies, s (strictly increasing, >= 0, before ``duration_s``).
    duration_s : float
        Total plant time, s.
    """

    name: ClassVar[str] = "setpoint"
    setpoint_gaps_m: tuple[float, ...]
    change_times_s: tuple[float, ...]
    duration_s: float = 3.0

    def __post_init__(self) -> None:
        gaps = require_gaps("setpoint_gaps_m", self.setpoint_gaps_m, maximum_m=MAX_SETPOINT_GAP_M)
        times = self.change_times_s
        if not isinstance(times, tuple) or not times:
            raise ProtocolError("change_times_s", f"must be a non-empty tuple of numbers, got {times!r}")
        if len(gaps) != len(times):
            message = f"needs one time per set-point: {len(gaps)}, not {len(times)}"
            raise ProtocolError("change_times_s", message)
        require_finite("duration_s", self.duration_s, positive=True)
        previous = -math.inf
        for i, time_s in enumerate(self.change_times_s):
            require_finite(f"change_times_s[{i}]", time_s, nonnegative=True)
            if time_s <= previous:
                raise ProtocolError(f"change_times_s[{i}]", "must be later than the previous change")
            if time_s >= self.duration_s:
                raise ProtocolError(f"change_times_s[{i}]", f"must be before duration_s = {self.duration_s}")
            previous = time_s

    @property
    def total_duration_s(self) -> float:
        return self.duration_s

    def parameter_changes(self) -> list[ParameterChange]:
        return [ParameterChange(float(t), "controller", "setpoint_gap_m", float(g))
                for t, g in zip(self.change_times_s, self.setpoint_gaps_m, strict=True)]

    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        return NO_EXCITATION
