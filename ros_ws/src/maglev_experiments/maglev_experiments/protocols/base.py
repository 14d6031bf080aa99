"""The protocol contract and its validation helpers."""

from __future__ import annotations

import abc
import math
from bisect import bisect_right
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import ClassVar, Literal, get_args

#: An event edge closer than this fraction of a sample to a sample instant is taken to be on it,
#: so ``k * dt_s`` rounding never leaves a 1e-15 sliver of force in the neighbouring sample.
SNAP_FRACTION = 1e-6
#: A gap above this is taken for a unit mistake (mm given as m); every rig here levitates at ~5 mm.
MAX_GAP_M = 0.05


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


def require_gaps(field: str, values: object, *, maximum_m: float = MAX_GAP_M) -> tuple[float, ...]:
    """``values`` as a non-empty tuple of gaps in m, each in ``(0, maximum_m)``; ProtocolError naming
    ``field`` (or ``field[i]``) otherwise (a gap above ``maximum_m`` is taken for mm given as m)."""
    if not isinstance(values, tuple) or not values:
        raise ProtocolError(field, f"must be a non-empty list of gaps in m, got {values!r}")
    for i, gap_m in enumerate(values):
        require_finite(f"{field}[{i}]", gap_m, positive=True)
        if gap_m >= maximum_m:
            raise ProtocolError(f"{field}[{i}]", f"{gap_m!r} m is not a levitation gap (< {maximum_m} m); "
                                "gaps are in metres")
    return tuple(float(v) for v in values)


def per_item(field: str, value: object, count: int, *, nonnegative: bool = False) -> tuple[float, ...]:
    """``value`` (one number, or a tuple of ``count``) as ``count`` finite numbers (> 0, or >= 0 with
    ``nonnegative``); ProtocolError naming ``field`` or ``field[i]``."""
    if isinstance(value, tuple):
        if len(value) != count:
            raise ProtocolError(field, f"needs one value or {count} (one per item), not {len(value)}")
        for i, v in enumerate(value):
            require_finite(f"{field}[{i}]", v, positive=not nonnegative, nonnegative=nonnegative)
        return tuple(float(v) for v in value)
    require_finite(field, value, positive=not nonnegative, nonnegative=nonnegative)  # type: ignore[arg-type]
    return (float(value),) * count  # type: ignore[arg-type]


def piecewise_average(starts_s: Sequence[float], ends_s: Sequence[float],
                      integral: Callable[[int, float, float], float], time_s: float, dt_s: float) -> float:
    """``(1 / dt) integral_t^{t+dt} f``, ``f`` given piece by piece: piece ``i`` spans
    ``[starts_s[i], ends_s[i])`` (sorted, not overlapping) and ``integral(i, lo, hi)`` is its integral
    over ``[lo, hi]`` inside it; 0 outside every piece. Edges are snapped as :func:`overlap` does."""
    total = 0.0
    i = bisect_right(ends_s, time_s)
    while i < len(starts_s) and starts_s[i] < time_s + dt_s:
        lo_s, hi_s = overlap(time_s, dt_s, starts_s[i], ends_s[i])
        if hi_s > lo_s:
            total += integral(i, lo_s, hi_s)
        i += 1
    return total / dt_s


#: The rig nodes a protocol can change parameters of (found by the rig query, ``rig/info.py``).
NodeRole = Literal["plant", "controller"]
#: The order the changes of one held sample are sent in (``ParameterChange.node``).
NODE_ORDER: tuple[NodeRole, ...] = get_args(NodeRole)
ParameterValue = float | int | str | bool


@dataclass(frozen=True)
class ParameterChange:
    """Set parameter ``name`` of the rig's ``node`` to ``value`` at protocol time ``time_s``.

    The change takes effect at sample ``k``, the first with ``k dt >= time_s`` (the rule of every
    protocol event, :func:`~maglev_experiments.protocols.experiment_run.first_sample_at`), and acts on
    that sample's held input, the interval ``[k dt, (k + 1) dt)``: a controller parameter is used for
    command ``k`` (computed from gap sample ``k``), a plant parameter for the integration from sample
    ``k`` to ``k + 1`` (gap sample ``k + 1`` is the first to show it). How the experiment node gets
    that exactly in lock-step: :mod:`maglev_experiments.protocols.experiment_session`.

    ``value`` has the parameter's own ROS type: a double parameter takes ``0.0``, not ``0``.
    """

    time_s: float
    node: NodeRole
    name: str
    value: ParameterValue

    def __post_init__(self) -> None:
        require_finite("time_s", self.time_s, nonnegative=True)
        require_choice("node", self.node, NODE_ORDER)
        if not isinstance(self.name, str) or not self.name:
            raise ProtocolError("name", f"must be a parameter name, not {self.name!r}")
        if not isinstance(self.value, (float, int, str, bool)):
            raise ProtocolError("value", f"must be a float, int, str or bool, not {type(self.value).__name__}")
        if isinstance(self.value, float) and not math.isfinite(self.value):
            raise ProtocolError("value", f"must be finite, got {self.value!r}")

    def to_dict(self) -> dict[str, object]:
        """JSON object of the change."""
        return {"time_s": self.time_s, "node": self.node, "name": self.name, "value": self.value}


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

    def parameter_changes(self) -> list[ParameterChange]:
        """Parameter changes on the rig's nodes, in time order; none by default.

        A set point, a law, a fixture or a series resistor is a parameter of a node, changed at
        events, not a per-sample input, so it is not part of :class:`Excitation`. Changes of one node
        at one time are sent together, in the order listed.
        """
        return []

    def forcing_frequency_hz(self, time_s: float) -> float:
        """The frequency of the excitation at ``time_s``, Hz; 0 when it has none (progress feedback
        and the feedback amplitude's window)."""
        return 0.0

    def check_rate(self, rate_hz: float) -> None:  # noqa: B027  (a hook: most protocols check nothing)
        """Raise ProtocolError naming the field the sample rate ``rate_hz`` cannot carry (a frequency
        at or above Nyquist); the experiment calls it at the run's start, where the rate is known.
        Nothing to check by default."""

    def describe(self) -> dict[str, object]:
        """JSON-able description (protocol name and parameters) for bag metadata.

        ``protocol_from_dict(d.pop("protocol"), d)`` rebuilds an equal protocol.
        """
        from dataclasses import asdict

        return {"protocol": self.name, **asdict(self)}
