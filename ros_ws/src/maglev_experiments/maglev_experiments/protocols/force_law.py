"""The force-law test (Hata 1998 5.1.1): the drop-off current of the body held at fixed gaps.

Hata puts a celluloid shim of known thickness between the magnet and the ball, attracts the ball
against it, lowers the coil current slowly and notes the current at which the ball falls: there the
magnetic force equals the weight, ``k (I* / (X + x0))^2 = M g``, so the drop-off currents over
several shims give ``k`` and ``x0`` (eq. 5.2). Here the shim is the plant's fixture (the plant
node's ``fixture_gap_m`` and ``fixture_travel_m`` parameters) and the drop-off is the plant's
``FIXTURE_RELEASED`` event, with the coil current of that sample on ``coil_current``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

from maglev_experiments.protocols.base import (
    Excitation,
    ParameterChange,
    Protocol,
    ProtocolError,
    per_item,
    piecewise_average,
    require_finite,
    require_gaps,
)

#: The law the controller runs during an identification test: a fixed command (its ``command``
#: setting, 0 by default: the coil is off), so the protocol's actuator offset is the whole input.
OPEN_LOOP = "open_loop"


def open_loop_changes(time_s: float = 0.0) -> list[ParameterChange]:
    """The controller's switch to ``open_loop`` with command 0 (whatever command it was left with)."""
    return [ParameterChange(time_s, "controller", f"{OPEN_LOOP}.command", 0.0),
            ParameterChange(time_s, "controller", "controller", OPEN_LOOP)]


class ForceLawSegment(NamedTuple):
    """One gap of a force-law run: ``[start_s, end_s)`` in protocol time, the shim at ``shim_gap_m``.

    The body is clamped at the shim from ``start_s`` and let go against it at ``start_s + hold_s``
    (the protocol's), from where the voltage ramps down: the drop-off lies in
    ``[start_s + hold_s, end_s)``.
    """

    start_s: float
    end_s: float
    shim_gap_m: float


@dataclass(frozen=True)
class ForceLawProtocol(Protocol):
    """Drop-off tests at the gaps ``gaps_m``, one segment each, in the order given.

    Per gap ``g`` (segment start ``t``): the plant's fixture clamps the body at ``g``
    (``fixture_gap_m = g`` then ``fixture_travel_m = 0``: seated at rest, it cannot move) while the
    coil voltage is ``start_voltage_v`` for ``hold_s`` and the current settles; at ``t + hold_s`` the
    clamp opens (``fixture_travel_m``: the body lies against the shim, the floor that catches it is
    that far below); then the voltage falls at ``ramp_rate_v_s`` to ``end_voltage_v`` and stays there
    for ``tail_s``. The body lets go of the shim on the way down (``FIXTURE_RELEASED``) and lands on
    the floor; the next segment's clamp seats it on its own shim, whatever the current was, so the
    gaps may come in any order, and repeat (Hata measured each of his 18 gaps ten times).

    At ``t = 0`` the controller switches to the ``open_loop`` law (command 0, the coil off), so the
    actuator offset this protocol sends is the whole coil voltage; its first sample's command is
    still the running law's (it went out before the run). The controller is left in ``open_loop``
    and the body on the last fixture: switch them back (``maglev param set``) before levitating again.

    Each sample holds the schedule's exact average over it (the ramp's value at the sample's middle).
    The current follows the voltage with the coil's lag ``L / R`` (35 ms on ``ball_hata``): ``hold_s``
    should be a few of it, and the current changes by ``ramp_rate_v_s / (R rate_hz)`` a sample (0.4 mA
    at the defaults, 1 kHz: 0.14 % of the 3 mm drop-off current), which bounds how far the current
    of the release sample can be from the drop-off current.

    The defaults suit ``ball_hata`` (``hata1998``: contact at 2.5 mm; Table 5.1.1's k, x0 and M = 1.04 kg
    give the drop-off currents 0.303 A at 3 mm and 1.719 A at 8.8 mm; R = 24.8 ohm, +-50 V): 46 V
    (1.855 A) holds the body at every default gap, the ramp to 0 V takes 4.6 s a gap.
    :meth:`for_drop_off_currents` makes a shorter run from expected drop-off currents.

    Parameters
    ----------
    gaps_m : tuple of float
        Shim gaps, m (each in ``(0, 0.05)``; the plant refuses one outside its contact..drop range).
    start_voltage_v : float or tuple of float
        Coil voltage while the body is clamped, V (> 0): one for every gap, or one per gap.
    end_voltage_v : float or tuple of float
        Voltage the ramp ends at, V (>= 0, below the start voltage): one, or one per gap.
    ramp_rate_v_s : float
        How fast the voltage falls, V/s (> 0).
    hold_s : float
        Time at the start voltage with the body clamped, s (> 0).
    tail_s : float
        Time at the end voltage after the ramp, s (>= 0): the current catches up with the voltage.
    fixture_travel_m : float
        How far below the shim the fixture's floor is, m (> 0).
    """

    name: ClassVar[str] = "force_law"
    gaps_m: tuple[float, ...] = (3.0e-3, 4.0e-3, 5.0e-3, 6.0e-3, 7.0e-3, 8.0e-3, 8.8e-3)
    start_voltage_v: float | tuple[float, ...] = 46.0
    end_voltage_v: float | tuple[float, ...] = 0.0
    ramp_rate_v_s: float = 10.0
    hold_s: float = 0.2
    tail_s: float = 0.1
    fixture_travel_m: float = 1.0e-3

    def __post_init__(self) -> None:
        gaps = require_gaps("gaps_m", self.gaps_m)
        starts = per_item("start_voltage_v", self.start_voltage_v, len(gaps))
        ends = per_item("end_voltage_v", self.end_voltage_v, len(gaps), nonnegative=True)
        for i, (v0, v1) in enumerate(zip(starts, ends, strict=True)):
            if v1 >= v0:
                field = "end_voltage_v" if not isinstance(self.end_voltage_v, tuple) else f"end_voltage_v[{i}]"
                raise ProtocolError(field, f"{v1!r} V must be below the start voltage {v0!r} V of gap {i}")
        require_finite("ramp_rate_v_s", self.ramp_rate_v_s, positive=True)
        require_finite("hold_s", self.hold_s, positive=True)
        require_finite("tail_s", self.tail_s, nonnegative=True)
        require_finite("fixture_travel_m", self.fixture_travel_m, positive=True)
        # The schedule: per gap a hold, a ramp and a tail piece, each linear ([start, end), v0 -> v1).
        segments: list[ForceLawSegment] = []
        pieces: list[tuple[float, float, float, float]] = []
        t = 0.0
        for gap_m, v0, v1 in zip(gaps, starts, ends, strict=True):
            ramp_s = (v0 - v1) / self.ramp_rate_v_s
            t_ramp, t_tail = t + self.hold_s, t + self.hold_s + ramp_s
            end = t_tail + self.tail_s
            pieces += [(t, t_ramp, v0, v0), (t_ramp, t_tail, v0, v1)]
            if self.tail_s > 0:
                pieces.append((t_tail, end, v1, v1))
            segments.append(ForceLawSegment(t, end, gap_m))
            t = end
        # Derived attributes of a frozen dataclass, declared here so that they are not fields.
        self._segments: tuple[ForceLawSegment, ...]
        self._pieces: tuple[tuple[float, float, float, float], ...]
        self._starts: tuple[float, ...]
        self._ends: tuple[float, ...]
        object.__setattr__(self, "_segments", tuple(segments))
        object.__setattr__(self, "_pieces", tuple(pieces))
        object.__setattr__(self, "_starts", tuple(p[0] for p in pieces))
        object.__setattr__(self, "_ends", tuple(p[1] for p in pieces))

    @classmethod
    def for_drop_off_currents(cls, gaps_m: Sequence[float], drop_off_currents_a: Sequence[float], *,
                              resistance_ohm: float, start_margin: float = 1.2, end_margin: float = 0.8,
                              **fields: object) -> ForceLawProtocol:
        """A run whose ramps span the expected drop-off currents (a nominal model's, or a first run's).

        Gap ``i`` starts at ``start_margin I*_i R`` and ramps to ``end_margin I*_i R`` (Ohm's law at
        rest: the coil's resistance ``resistance_ohm`` is all a steady current sees); ``fields`` are
        the protocol's other fields. E.g. ``ball_hata``: ``I* = (g + x0) sqrt(M g0 / k)``.
        """
        gaps = tuple(float(g) for g in gaps_m)
        currents = tuple(float(i) for i in drop_off_currents_a)
        if len(currents) != len(gaps):
            raise ProtocolError("drop_off_currents_a", f"needs one current per gap ({len(gaps)}), not {len(currents)}")
        for i, current in enumerate(currents):
            require_finite(f"drop_off_currents_a[{i}]", current, positive=True)
        require_finite("resistance_ohm", resistance_ohm, positive=True)
        require_finite("start_margin", start_margin, positive=True)
        require_finite("end_margin", end_margin, nonnegative=True)
        if not end_margin < 1.0 < start_margin:
            raise ProtocolError("start_margin", f"the ramp must pass the drop-off: end_margin {end_margin!r} < 1 "
                                f"< start_margin {start_margin!r}")
        return cls(gaps_m=gaps, start_voltage_v=tuple(start_margin * i * resistance_ohm for i in currents),
                   end_voltage_v=tuple(end_margin * i * resistance_ohm for i in currents),
                   **fields)  # type: ignore[arg-type]

    @property
    def total_duration_s(self) -> float:
        return self._segments[-1].end_s

    def segments(self) -> tuple[ForceLawSegment, ...]:
        """``(start_s, end_s, shim_gap_m)`` of each gap, in the order run (see :class:`ForceLawSegment`)."""
        return self._segments

    def voltage_v(self, time_s: float) -> float:
        """The scheduled coil voltage at ``time_s``, V (for reference; the loop uses ``excitation``)."""
        for t0, t1, v0, v1 in self._pieces:
            if t0 <= time_s < t1:
                return v0 + (v1 - v0) * (time_s - t0) / (t1 - t0)
        return 0.0

    def _integral(self, i: int, lo_s: float, hi_s: float) -> float:
        t0, t1, v0, v1 = self._pieces[i]
        slope = (v1 - v0) / (t1 - t0)
        return (hi_s - lo_s) * (v0 + slope * (0.5 * (lo_s + hi_s) - t0))

    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        value = piecewise_average(self._starts, self._ends, self._integral, time_s, dt_s)
        return Excitation(actuator_offset=value)

    def parameter_changes(self) -> list[ParameterChange]:
        changes = open_loop_changes()
        for seg in self._segments:
            changes += [
                ParameterChange(seg.start_s, "plant", "fixture_gap_m", seg.shim_gap_m),  # seated at rest
                ParameterChange(seg.start_s, "plant", "fixture_travel_m", 0.0),  # and clamped there
                ParameterChange(seg.start_s + self.hold_s, "plant", "fixture_travel_m", float(self.fixture_travel_m)),
            ]
        return changes

