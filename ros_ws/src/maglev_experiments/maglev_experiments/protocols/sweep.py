"""Stepped-sine sweep of the voice-coil force, up, down or both (Inoue 3 and 6.2)."""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Literal

from maglev_experiments.protocols.base import (
    NO_EXCITATION,
    Excitation,
    Protocol,
    ProtocolError,
    overlap,
    require_choice,
    require_finite,
    require_whole,
)
from maglev_experiments.protocols.harmonic import DEFAULT_AMPLITUDE_N, cos_integral

if TYPE_CHECKING:
    from maglev_experiments.bags.metadata import SweepStep

Direction = Literal["up", "down"]  # as ``maglev_experiments.bags.metadata.Direction``

#: More steps than this is a unit mistake (e.g. step_hz in mHz), not an experiment.
MAX_STEPS = 10_000
_GRID_TOL = 1e-9  # relative slack when deciding whether to_hz is on the frequency grid


@dataclass(frozen=True)
class SweepStepPlan:
    """One scheduled dwell: ``[t_start_s, t_measure_s)`` settles, ``[t_measure_s, t_end_s)`` is measured.

    Times are protocol time in s (0 at the start of the experiment).
    """

    index: int
    freq_hz: float
    direction: Direction
    t_start_s: float
    t_measure_s: float
    t_end_s: float

    @property
    def period_s(self) -> float:
        """Forcing period T = 1 / f, s."""
        return 1.0 / self.freq_hz


@dataclass(frozen=True)
class SweepProtocol(Protocol):
    """Stepped sine ``f0 cos(w_i (t - t_start_i))`` on the voice coil, one frequency per step.

    The frequencies are ``from_hz + i step_hz`` up to ``to_hz`` (included when on the grid, never
    passed). ``direction`` is ``"up"`` (``step_hz > 0``), ``"down"`` (``step_hz < 0``) or ``"both"``:
    down from ``from_hz`` to ``to_hz`` then back up over the same frequencies (``to_hz`` is run in
    both legs), as in Inoue's main experiment (the branch coming from high frequency first, then
    the low branch), so ``step_hz < 0`` and ``from_hz > to_hz`` for ``"both"`` too.

    Step ``i`` lasts ``settle_periods + measure_periods`` whole periods of its frequency. Its phase
    is zero at its own start, so the force is ``f0`` at every step boundary on both sides (the
    previous step ends on a whole period, ``cos(2 pi N) = 1``) and its slope is zero there:
    frequency changes never make the force jump. The plant state carries over between steps (this
    protocol only schedules the force). Before the first step, ``initial_settle_s`` of zero force
    lets the levitation settle; the first step then switches ``f0`` on, so its settle dwell also
    absorbs that onset. Each sample holds the exact sample average of the force (see
    :class:`~maglev_experiments.protocols.harmonic.HarmonicProtocol`), including samples that
    straddle a step boundary (each step integrates to zero over its whole periods).

    Parameters
    ----------
    from_hz, to_hz : float
        First and last frequency of the (first) leg, Hz (> 0).
    step_hz : float
        Signed frequency increment, Hz: > 0 for ``"up"``, < 0 for ``"down"`` and ``"both"``.
    direction : str
        ``"up"``, ``"down"`` or ``"both"`` (down then up).
    amplitude_n : float
        Force amplitude f0, N (>= 0); default Inoue's 0.98 N (Fig. 3).
    settle_periods : int
        Forcing periods at each step before the measured dwell (>= 0).
    measure_periods : int
        Forcing periods of the measured dwell (>= 1).
    initial_settle_s : float
        Zero-force time before the first step, s (>= 0).
    """

    name: ClassVar[str] = "sweep"
    from_hz: float
    to_hz: float
    step_hz: float
    direction: str = "both"
    amplitude_n: float = DEFAULT_AMPLITUDE_N
    settle_periods: int = 50
    measure_periods: int = 20
    initial_settle_s: float = 0.0

    def __post_init__(self) -> None:
        require_finite("from_hz", self.from_hz, positive=True)
        require_finite("to_hz", self.to_hz, positive=True)
        require_finite("step_hz", self.step_hz)
        require_choice("direction", self.direction, ("up", "down", "both"))
        require_finite("amplitude_n", self.amplitude_n, nonnegative=True)
        require_whole("settle_periods", self.settle_periods, minimum=0)
        require_whole("measure_periods", self.measure_periods, minimum=1)
        require_finite("initial_settle_s", self.initial_settle_s, nonnegative=True)
        rising = self.direction == "up"
        if (self.step_hz > 0) != rising or self.step_hz == 0:
            sign = "> 0" if rising else "< 0"
            leg = "" if self.direction != "both" else " ('both' starts with the down leg)"
            raise ProtocolError("step_hz", f"must be {sign} for direction {self.direction!r}{leg}, "
                                f"got {self.step_hz!r}")
        if (self.to_hz - self.from_hz) * self.step_hz < 0:
            side = "above" if rising else "below"
            raise ProtocolError("to_hz", f"must be {side} from_hz = {self.from_hz} for {self.direction!r}")
        intervals = math.floor((self.to_hz - self.from_hz) / self.step_hz * (1 + _GRID_TOL) + _GRID_TOL)
        if intervals + 1 > MAX_STEPS:
            raise ProtocolError("step_hz", f"gives {intervals + 1} steps per leg; at most {MAX_STEPS}")
        grid = [round(self.from_hz + i * self.step_hz, 9) for i in range(intervals + 1)]
        legs: list[tuple[Direction, list[float]]]
        if self.direction == "both":
            legs = [("down", grid), ("up", grid[::-1])]
        else:
            legs = [("up" if rising else "down", grid)]
        plans: list[SweepStepPlan] = []
        t_s = float(self.initial_settle_s)
        for direction, freqs in legs:
            for freq_hz in freqs:
                t_measure_s = t_s + self.settle_periods / freq_hz
                t_end_s = t_s + (self.settle_periods + self.measure_periods) / freq_hz
                plans.append(SweepStepPlan(len(plans), freq_hz, direction, t_s, t_measure_s, t_end_s))
                t_s = t_end_s
        # Derived attributes of a frozen dataclass, declared here so that they are not fields.
        self._plans: tuple[SweepStepPlan, ...]
        self._starts: list[float]
        self._omegas: list[float]
        self._total_s: float
        object.__setattr__(self, "_plans", tuple(plans))
        object.__setattr__(self, "_starts", [p.t_start_s for p in plans])
        object.__setattr__(self, "_omegas", [2.0 * math.pi * p.freq_hz for p in plans])
        object.__setattr__(self, "_total_s", t_s)

    @property
    def total_duration_s(self) -> float:
        return self._total_s

    def steps(self) -> list[SweepStepPlan]:
        """Every step in the order it runs."""
        return list(self._plans)

    def step_at(self, time_s: float) -> SweepStepPlan | None:
        """The step running at ``time_s`` (``None`` during ``initial_settle_s`` and after the end)."""
        i = bisect_right(self._starts, time_s) - 1
        return self._plans[i] if 0 <= i and time_s < self._total_s else None

    def forcing_frequency_hz(self, time_s: float) -> float:
        step = self.step_at(time_s)
        return 0.0 if step is None else step.freq_hz

    def sweep_steps(self, offset_ns: int = 0) -> list[SweepStep]:
        """The steps as bag metadata, in integer ns plus ``offset_ns`` (the stamp at protocol time 0)."""
        from maglev_experiments.bags.metadata import SweepStep  # lazy: the bags package imports rosbags/mcap

        def ns(t_s: float) -> int:
            return offset_ns + round(t_s * 1e9)

        return [SweepStep(p.freq_hz, p.direction, ns(p.t_start_s), ns(p.t_measure_s), ns(p.t_end_s))
                for p in self._plans]

    def force_n(self, time_s: float) -> float:
        """The continuous force at ``time_s``, N (reference; the loop uses ``excitation``)."""
        i = bisect_right(self._starts, time_s) - 1
        if i < 0 or time_s >= self._total_s:
            return 0.0
        return self.amplitude_n * math.cos(self._omegas[i] * (time_s - self._starts[i]))

    def _piece(self, i: int, time_s: float, dt_s: float) -> float:
        """Integral of step ``i``'s force over its part of the sample, N s."""
        if i < 0:
            return 0.0
        plan = self._plans[i]
        lo_s, hi_s = overlap(time_s, dt_s, plan.t_start_s, plan.t_end_s)
        return cos_integral(self.amplitude_n, self._omegas[i], plan.t_start_s, lo_s, hi_s)

    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        end_s = time_s + dt_s
        if end_s <= self._plans[0].t_start_s or time_s >= self._total_s:
            return NO_EXCITATION
        # Steps are contiguous and each integrates to zero, so only the steps holding the two
        # ends of the sample contribute (bisect: O(log n_steps) in C, no Python loop).
        first = bisect_right(self._starts, time_s) - 1
        last = bisect_left(self._starts, end_s) - 1
        impulse = self._piece(first, time_s, dt_s)
        if last != first:
            impulse += self._piece(last, time_s, dt_s)
        return Excitation(force_n=impulse / dt_s)
