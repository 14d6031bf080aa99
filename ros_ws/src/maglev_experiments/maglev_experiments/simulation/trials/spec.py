"""What a Monte-Carlo campaign runs: the closed loop, the impulse, the settling band, the randomisation.

A :class:`TrialSpec` is frozen, validated on creation (every error names its field) and
JSON-serialisable (:meth:`TrialSpec.to_dict` / :meth:`TrialSpec.from_dict`). It is generic over
any registered plant model (``maglev_plant.models.load_model``) and control law
(``maglev_control.get_law``); the plate of Hasegawa et al. (2006) is one more model name.

Hasegawa et al. 2006, Sec. 6.3: an impulse on every control current, then the success rate
(steady levitation without contact or drop) and the settling time into a band around the 5 mm gap.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from maglev_experiments.simulation.trials.errors import TrialSpecError

__all__ = ["MAX_RESISTANCE_DRIFT", "ImpulseSpec", "Randomisation", "TrialSpec"]

#: Largest coil-resistance drift a spec may ask for (fraction of the nominal resistance): +-5 %.
MAX_RESISTANCE_DRIFT = 0.05

Pairs = tuple[tuple[str, Any], ...]


def _finite(name: str, value: object, *, positive: bool = False, nonnegative: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TrialSpecError(name, f"must be a finite number, not {value!r}")
    if positive and value <= 0:
        raise TrialSpecError(name, f"must be > 0, not {value!r}")
    if nonnegative and value < 0:
        raise TrialSpecError(name, f"must be >= 0, not {value!r}")


def _pairs(name: str, value: Mapping[str, Any] | Pairs) -> Pairs:
    """A mapping (or pairs) as sorted ``(key, value)`` pairs: immutable, picklable, hashable. A value is a
    number, a string, or a sequence of numbers (a parameter list such as ``mode_x_index``, kept as a tuple)."""
    items = value.items() if isinstance(value, Mapping) else value
    try:
        pairs = tuple(sorted((str(k), tuple(v) if isinstance(v, (list, tuple)) else v) for k, v in items))
    except (TypeError, ValueError):
        raise TrialSpecError(name, f"must be a mapping of names to values, not {value!r}") from None
    for key, item in pairs:
        scalars = item if isinstance(item, tuple) else (item,)
        if not scalars or not all(isinstance(v, (int, float, str, bool)) for v in scalars):
            raise TrialSpecError(f"{name}.{key}", f"must be a number, a string or a list of numbers, not {item!r}")
    return pairs


@dataclass(frozen=True)
class ImpulseSpec:
    """A rectangular pulse of area ``impulse`` lasting ``pulse_s`` from ``at_s``.

    Attributes
    ----------
    impulse : float
        Pulse area: on every actuator input (A s or V s, the command's unit) for
        ``target = "actuators"`` (Hasegawa 6.3), a force impulse (N s) for ``"voice_coil"``.
    pulse_s : float
        Pulse length, s.
    at_s : float
        Nominal start, s (the trial's jitter delays it by less than one sample).
    target : {"actuators", "voice_coil"}
    """

    impulse: float
    pulse_s: float = 0.002
    at_s: float = 0.1
    target: Literal["actuators", "voice_coil"] = "actuators"

    def __post_init__(self) -> None:
        _finite("impulse.impulse", self.impulse)
        _finite("impulse.pulse_s", self.pulse_s, positive=True)
        _finite("impulse.at_s", self.at_s, nonnegative=True)
        if self.target not in ("actuators", "voice_coil"):
            raise TrialSpecError("impulse.target",
                                 f"must be 'actuators' or 'voice_coil', not {self.target!r}")


@dataclass(frozen=True)
class Randomisation:
    """Per-trial random conditions; every one is off (0) by default.

    Attributes
    ----------
    sensor_noise_std_m : float
        Standard deviation of white Gaussian noise added to every measured gap (after the ADC), m.
    initial_gap_offset_m : float
        Half-width of the uniform initial offset of every gap from its set point, m.
    impulse_jitter_samples : float
        The impulse starts ``U[0, impulse_jitter_samples)`` sample periods after ``at_s``; in [0, 1].
        A sub-sample start spreads the pulse area over the samples it overlaps (area preserved).
    resistance_drift : float
        Half-width of the uniform relative drift of the coil resistance, in [0, 0.05].
    resistance_field : str or None
        The model parameter holding the coil resistance (e.g. ``"resistance_ohm"``); needed when
        ``resistance_drift > 0``.
    rest_gap_jitter_m : float
        Lift-off trials (``TrialSpec.start = "rest"``): half-width of the uniform variation of the
        supports' gap (the model's ``drop_gap_m``) from trial to trial, m; 0 otherwise.
    """

    sensor_noise_std_m: float = 0.0
    initial_gap_offset_m: float = 0.0
    impulse_jitter_samples: float = 0.0
    resistance_drift: float = 0.0
    resistance_field: str | None = None
    rest_gap_jitter_m: float = 0.0

    def __post_init__(self) -> None:
        _finite("randomisation.rest_gap_jitter_m", self.rest_gap_jitter_m, nonnegative=True)
        _finite("randomisation.sensor_noise_std_m", self.sensor_noise_std_m, nonnegative=True)
        _finite("randomisation.initial_gap_offset_m", self.initial_gap_offset_m, nonnegative=True)
        _finite("randomisation.impulse_jitter_samples", self.impulse_jitter_samples, nonnegative=True)
        if self.impulse_jitter_samples > 1.0:
            raise TrialSpecError("randomisation.impulse_jitter_samples",
                                 f"must be at most 1 (one sample), not {self.impulse_jitter_samples!r}")
        _finite("randomisation.resistance_drift", self.resistance_drift, nonnegative=True)
        if self.resistance_drift > MAX_RESISTANCE_DRIFT:
            raise TrialSpecError("randomisation.resistance_drift",
                                 f"must be at most {MAX_RESISTANCE_DRIFT} (+-5 %), "
                                 f"not {self.resistance_drift!r}")
        if self.resistance_field is not None and not (isinstance(self.resistance_field, str)
                                                      and self.resistance_field):
            raise TrialSpecError("randomisation.resistance_field", "must be a parameter name or None")
        if self.resistance_drift > 0 and self.resistance_field is None:
            raise TrialSpecError("randomisation.resistance_field",
                                 "must name the model's coil-resistance parameter when resistance_drift > 0")


@dataclass(frozen=True)
class TrialSpec:
    """One Monte-Carlo campaign: trial ``i`` draws its conditions from ``default_rng([seed, i])``.

    Attributes
    ----------
    model : str
        Registered plant model (``"ball_hata"``, ``"ball_inoue"``, ``"plate_hasegawa"``, ...).
    law : str
        Registered control law (``"pd"``, ``"lqr"``, ``"mu"``, ...), designed once on the nominal model.
    rate_hz : float
        Sample rate of the loop, Hz.
    duration_s : float
        Plant time of one trial, s.
    impulse : ImpulseSpec
    band_m : float
        Settling band half-width around every set-point gap, m.
    success_criterion : {"setpoint", "steady"}
        A success ends inside ``band_m`` of the set point for good (``"setpoint"``: Hasegawa's "steady
        state = every gap 5 mm") or merely steady (``"steady"``: no contact or drop and every gap inside
        ``band_m`` of its own final value); every result reports both (``steady``, ``final_offset_m``).
    hold_s : float
        A trial has settled when every gap stays in the band from the settling time to the end and
        that stretch lasts at least ``hold_s``; the last ``hold_s`` also gives ``final_rms_m``.
    parameter_set : str or None
        The model's parameter set (name or YAML path); ``None``: its default.
    overrides : mapping
        Model parameter overrides ``{field: value}`` (given as a dict, stored as sorted pairs).
    law_settings : mapping
        Settings of the law (stored as sorted pairs).
    controller_file : str or None
        A controller file for the file laws (``hinf``, ``mu``): the ``controller_file`` setting.
    design_overrides : mapping or None
        Overrides of the model the law is designed on (``None``: ``overrides``): a design for one
        plant flown on another, e.g. ``{"thickness_m": 3e-4}`` with ``overrides={"thickness_m": 1.8e-4}``.
    design_parameter_set : str or None
        The parameter set the law is designed on (``None``: ``parameter_set``): a design on the
        paper's model flown on a richer rig model, e.g. ``"hasegawa2006"`` with
        ``parameter_set="hasegawa2006_rig"`` (the overrides of the design are then ``design_overrides``,
        or ``overrides`` when that is None).
    bias : {"levitated", "design"}
        Operating point of a law designed on another plant: ``"levitated"`` re-centres it on the
        simulated plant's equilibrium (its bias voltages), ``"design"`` keeps the design plant's.
    start : {"setpoint", "rest"}
        Where a trial starts: at the set point (moved by ``randomisation.initial_gap_offset_m``), or
        at rest on the supports with the coils off (``"rest"``, Hasegawa 6.3: a trial is a
        levitation; the supports are the catcher, at the model's ``drop_gap_m``, which
        ``overrides`` may set), so the law first lifts the body and the impulse comes after.
    randomisation : Randomisation
    seed : int
        Non-negative campaign seed.
    """

    model: str
    law: str
    rate_hz: float
    duration_s: float
    impulse: ImpulseSpec
    band_m: float
    hold_s: float = 0.2
    parameter_set: str | None = None
    # The three groups of settings are given as a mapping (or pairs) and stored as sorted pairs.
    overrides: Pairs | Mapping[str, Any] = field(default=())
    law_settings: Pairs | Mapping[str, Any] = field(default=())
    controller_file: str | None = None
    design_overrides: Pairs | Mapping[str, Any] | None = None
    design_parameter_set: str | None = None
    bias: str = "levitated"
    success_criterion: str = "setpoint"
    start: str = "setpoint"
    randomisation: Randomisation = field(default_factory=Randomisation)
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "overrides", _pairs("overrides", self.overrides))
        if self.design_overrides is not None:
            object.__setattr__(self, "design_overrides", _pairs("design_overrides", self.design_overrides))
        if self.success_criterion not in ("setpoint", "steady"):
            raise TrialSpecError("success_criterion",
                                 f"must be 'setpoint' or 'steady', not {self.success_criterion!r}")
        if self.start not in ("setpoint", "rest"):
            raise TrialSpecError("start", f"must be 'setpoint' or 'rest', not {self.start!r}")
        if self.bias not in ("levitated", "design"):
            raise TrialSpecError("bias", f"must be 'levitated' or 'design', not {self.bias!r}")
        object.__setattr__(self, "law_settings", _pairs("law_settings", self.law_settings))
        if not isinstance(self.impulse, ImpulseSpec):
            raise TrialSpecError("impulse", f"must be an ImpulseSpec, not {type(self.impulse).__name__}")
        if not isinstance(self.randomisation, Randomisation):
            raise TrialSpecError("randomisation",
                                 f"must be a Randomisation, not {type(self.randomisation).__name__}")
        if self.start == "rest" and self.randomisation.initial_gap_offset_m > 0:
            raise TrialSpecError("randomisation.initial_gap_offset_m",
                                 "must be 0 when start = 'rest' (the body starts on its supports)")
        if self.start == "setpoint" and self.randomisation.rest_gap_jitter_m > 0:
            raise TrialSpecError("randomisation.rest_gap_jitter_m", "applies to start = 'rest' only")
        _finite("rate_hz", self.rate_hz, positive=True)
        _finite("duration_s", self.duration_s, positive=True)
        _finite("band_m", self.band_m, positive=True)
        _finite("hold_s", self.hold_s, positive=True)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise TrialSpecError("seed", f"must be a whole number >= 0, not {self.seed!r}")
        dt_s = 1.0 / self.rate_hz
        latest_end_s = self.impulse.at_s + dt_s + self.impulse.pulse_s
        if latest_end_s + self.hold_s > self.duration_s:
            raise TrialSpecError(
                "duration_s",
                f"{self.duration_s} s must cover the impulse (+ one sample of jitter) and hold_s: "
                f">= {latest_end_s + self.hold_s:.6g} s",
            )
        if self.hold_s * self.rate_hz < 2:
            raise TrialSpecError("hold_s", f"must hold at least 2 samples at {self.rate_hz} Hz")
        path = self.controller_file
        if path is not None and not (isinstance(path, str) and path):
            raise TrialSpecError("controller_file", "must be a path or None")
        self._check_registries()

    def _check_registries(self) -> None:
        """Model, law and parameter names against the registries (no YAML is read here)."""
        from maglev_control import UnknownLawError, get_law
        from maglev_plant.errors import UnknownModelError
        from maglev_plant.models import model_class

        try:
            cls = model_class(self.model)
        except UnknownModelError as exc:
            raise TrialSpecError("model", str(exc).strip("'\"")) from None
        try:
            get_law(self.law)
        except UnknownLawError as exc:
            raise TrialSpecError("law", str(exc).strip("'\"")) from None
        known = {f.name: f for f in dataclasses.fields(cls.params_type)}
        for group in ("overrides", "design_overrides"):
            for key, _ in getattr(self, group) or ():
                if key not in known:
                    raise TrialSpecError(f"{group}.{key}", f"is no parameter of {cls.params_type.__name__}")
        name = self.randomisation.resistance_field
        if name is not None and name not in known:
            raise TrialSpecError("randomisation.resistance_field",
                                 f"{name!r} is no parameter of {cls.params_type.__name__}")

    # -- derived ----------------------------------------------------------------------------
    @property
    def dt_s(self) -> float:
        """Sample period, s."""
        return 1.0 / self.rate_hz

    @property
    def n_samples(self) -> int:
        """Held-input periods of one trial."""
        return round(self.duration_s * self.rate_hz)

    def settings_dict(self) -> dict[str, Any]:
        """Law settings, with ``controller_file`` when one is given."""
        out = dict(self.law_settings)
        if self.controller_file is not None:
            out["controller_file"] = self.controller_file
        return out

    def design_key(self) -> str:
        """JSON of the fields the nominal design depends on (a per-process cache key)."""
        keys = ("model", "parameter_set", "overrides", "design_overrides", "design_parameter_set", "bias", "law",
                "law_settings", "controller_file", "rate_hz")
        d = self.to_dict()
        return json.dumps({k: d[k] for k in keys}, sort_keys=True)

    # -- JSON -------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-able form; ``TrialSpec.from_dict(spec.to_dict()) == spec``."""
        d = dataclasses.asdict(self)
        d["overrides"] = dict(self.overrides)
        d["design_overrides"] = None if self.design_overrides is None else dict(self.design_overrides)
        d["law_settings"] = dict(self.law_settings)
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrialSpec:
        """Rebuild a spec from :meth:`to_dict` output (unknown keys raise, naming the key)."""
        known = {f.name for f in dataclasses.fields(cls)}
        for key in data:
            if key not in known:
                raise TrialSpecError(str(key), "is no field of TrialSpec")
        values = dict(data)
        for key, sub in (("impulse", ImpulseSpec), ("randomisation", Randomisation)):
            if isinstance(values.get(key), Mapping):
                sub_known = {f.name for f in dataclasses.fields(sub)}
                for name in values[key]:
                    if name not in sub_known:
                        raise TrialSpecError(f"{key}.{name}", f"is no field of {sub.__name__}")
                values[key] = sub(**values[key])
        try:
            return cls(**values)
        except TypeError as exc:
            raise TrialSpecError("spec", str(exc)) from None
