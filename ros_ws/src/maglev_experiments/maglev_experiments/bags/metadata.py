"""Experiment metadata carried in a bag's rosbag2 ``custom_data`` (string values, JSON inside).

Keys (all under the ``maglev.`` prefix so other tools' custom data is left alone):

- ``maglev.experiment``: :class:`ExperimentMetadata` as a JSON object;
- ``maglev.sweep_steps``: a JSON list of :class:`SweepStep` objects;
- ``maglev.accounting``: the recorder's message accounting (see :mod:`.accounting`);
- ``maglev.log_time``: ``"plant"`` or ``"receive"``, the clock of the MCAP log times
  (:mod:`.recorder`; absent in bags recorded before it: receive time, wall clock).

Times are nanoseconds on the clock of the recorded message stamps (simulation time when the
graph runs on ``/clock``), so they compare directly with ``header.stamp``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

from .errors import MetadataError

KEY_EXPERIMENT = "maglev.experiment"
KEY_SWEEP_STEPS = "maglev.sweep_steps"
KEY_ACCOUNTING = "maglev.accounting"
KEY_LOG_TIME = "maglev.log_time"

Direction = Literal["up", "down"]
DIRECTIONS: tuple[str, ...] = ("up", "down")


@dataclass(frozen=True)
class SweepStep:
    """One dwell of a stepped-sine sweep.

    The forcing is on from ``t_start_ns``; ``[t_start_ns, t_measure_ns)`` is the settle dwell
    (transient, not analysed) and ``[t_measure_ns, t_end_ns)`` the measured dwell.
    """

    freq_hz: float
    direction: Direction
    t_start_ns: int
    t_measure_ns: int
    t_end_ns: int

    def __post_init__(self) -> None:
        if not (math.isfinite(self.freq_hz) and self.freq_hz > 0):
            raise MetadataError("freq_hz", f"must be a positive finite frequency in Hz, not {self.freq_hz!r}")
        if self.direction not in DIRECTIONS:
            raise MetadataError("direction", f"must be 'up' or 'down', not {self.direction!r}")
        for name in ("t_start_ns", "t_measure_ns", "t_end_ns"):
            if not isinstance(getattr(self, name), int):
                raise MetadataError(name, f"must be an integer number of ns, not {getattr(self, name)!r}")
        if not self.t_start_ns <= self.t_measure_ns < self.t_end_ns:
            raise MetadataError(
                "t_measure_ns",
                f"need t_start_ns <= t_measure_ns < t_end_ns, got {self.t_start_ns}, "
                f"{self.t_measure_ns}, {self.t_end_ns}",
            )

    @property
    def period_s(self) -> float:
        """Forcing period T = 1/f in s."""
        return 1.0 / self.freq_hz

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SweepStep:
        """Build from a JSON object; a missing key raises :class:`MetadataError` naming it."""
        try:
            return cls(
                freq_hz=float(data["freq_hz"]),
                direction=data["direction"],
                t_start_ns=int(data["t_start_ns"]),
                t_measure_ns=int(data["t_measure_ns"]),
                t_end_ns=int(data["t_end_ns"]),
            )
        except KeyError as exc:
            raise MetadataError(str(exc.args[0]), "missing from a sweep step") from None


@dataclass(frozen=True)
class ExperimentMetadata:
    """What an analysis needs to know about a run, without guessing.

    Attributes
    ----------
    protocol : str
        ``"sweep"``, ``"harmonic"``, ``"impulse"``, ``"step"`` or another protocol name.
    protocol_params : dict
        Protocol parameters with units in their names (``freq_hz``, ``force_amplitude_n``,
        ``setpoint_gap_m``, ``event_time_ns``, ...).
    model, param_set : str
        Plant model and parameter set names.
    controller : str
        Control law name; ``gains`` its gains with units in their names.
    sample_rate_hz : float
        Control/sample rate in Hz.
    software_version : str
        Version of this toolkit that recorded the bag.
    extra : dict
        Anything else (JSON-able).
    """

    protocol: str
    sample_rate_hz: float
    software_version: str
    protocol_params: dict[str, Any] = field(default_factory=dict)
    model: str = ""
    param_set: str = ""
    controller: str = ""
    gains: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.protocol:
            raise MetadataError("protocol", "must be a non-empty protocol name")
        if not (math.isfinite(self.sample_rate_hz) and self.sample_rate_hz > 0):
            raise MetadataError("sample_rate_hz", f"must be positive and finite, not {self.sample_rate_hz!r}")
        for name in ("protocol_params", "gains", "extra"):
            try:
                json.dumps(getattr(self, name))
            except (TypeError, ValueError) as exc:
                raise MetadataError(name, f"must be JSON-serialisable: {exc}") from None

    def to_json(self) -> str:
        """JSON text (sorted keys)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> ExperimentMetadata:
        """Parse :meth:`to_json` output; unknown keys go to ``extra``."""
        data = _loads(text, KEY_EXPERIMENT)
        known = {f for f in cls.__dataclass_fields__}
        for key in ("protocol", "sample_rate_hz", "software_version"):
            if key not in data:
                raise MetadataError(f"{KEY_EXPERIMENT}.{key}", "missing")
        kwargs = {k: v for k, v in data.items() if k in known}
        unknown = {k: v for k, v in data.items() if k not in known}
        if unknown:
            kwargs["extra"] = {**kwargs.get("extra", {}), **unknown}
        kwargs["sample_rate_hz"] = float(kwargs["sample_rate_hz"])
        return cls(**kwargs)


def _loads(text: str, key: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise MetadataError(key, f"is not valid JSON: {exc}") from None


def sweep_steps_to_json(steps: Sequence[SweepStep]) -> str:
    """JSON list of the steps, in the order given (the order they were run)."""
    return json.dumps([asdict(s) for s in steps])


def sweep_steps_from_json(text: str) -> tuple[SweepStep, ...]:
    """Inverse of :func:`sweep_steps_to_json`."""
    data = _loads(text, KEY_SWEEP_STEPS)
    if not isinstance(data, list):
        raise MetadataError(KEY_SWEEP_STEPS, "must be a JSON list of steps")
    return tuple(SweepStep.from_dict(item) for item in data)


@dataclass(frozen=True)
class BagMetadata:
    """The maglev part of a bag's custom data, parsed. Absent parts are ``None`` / empty."""

    experiment: ExperimentMetadata | None
    sweep_steps: tuple[SweepStep, ...]
    accounting: dict[str, Any] | None
    custom_data: dict[str, str]


def parse_custom_data(custom_data: Mapping[str, str] | None) -> BagMetadata:
    """Parse the ``maglev.*`` keys of a bag's ``custom_data``."""
    data = dict(custom_data or {})
    experiment = ExperimentMetadata.from_json(data[KEY_EXPERIMENT]) if KEY_EXPERIMENT in data else None
    steps = sweep_steps_from_json(data[KEY_SWEEP_STEPS]) if KEY_SWEEP_STEPS in data else ()
    accounting = _loads(data[KEY_ACCOUNTING], KEY_ACCOUNTING) if KEY_ACCOUNTING in data else None
    return BagMetadata(experiment, steps, accounting, data)
