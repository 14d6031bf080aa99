"""One trial: draw its conditions, run the noisy closed loop, judge success and settling.

Success (Hasegawa et al. 2006, Sec. 6.3: "steady levitation"): no CONTACT or DROP event during
the run (for a lift-off, no DROP after the impulse: before it the plate may touch its supports again
as it rises), and every sensed gap (the model's ``sense`` kernel, before the added noise) settles
into ``set point +- band_m`` and stays there for at least
``hold_s`` before the end. The settling time is measured from the (jittered) impulse start to the
first sample after the last excursion of any gap outside the band.
"""

from __future__ import annotations

import enum
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from maglev_control.controller import LinearController, recentred
from maglev_experiments.simulation.runner import design
from maglev_experiments.simulation.trials.conditions import TrialConditions, draw_conditions, pulse_samples
from maglev_experiments.simulation.trials.errors import TrialSpecError
from maglev_experiments.simulation.trials.noisy_loop import compiled_signatures, run_noisy_loop
from maglev_experiments.simulation.trials.spec import TrialSpec
from maglev_plant.models import PlantModel, load_model
from maglev_plant.models.kernels import EVENT_CONTACT

__all__ = ["FailureReason", "Settling", "TrialResult", "run_chunk", "run_trial", "settling"]


class FailureReason(enum.StrEnum):
    """Why a trial did not reach steady levitation."""

    CONTACT = "CONTACT"  # the body reached the magnet
    DROP = "DROP"  # the body fell onto the catcher
    NOT_SETTLED = "NOT_SETTLED"  # still outside the band within the last hold_s (around the set point,
    # or with ``success_criterion="steady"`` around its own final gaps: still moving)


@dataclass(frozen=True)
class TrialResult:
    """Outcome of one trial. ``elapsed_s``, ``process_id`` and ``compiled_loop`` describe where and
    how fast it ran; they are excluded from ``==`` so results compare across schedulers.

    Attributes
    ----------
    conditions : TrialConditions
    success : bool
    failure : FailureReason or None
    settling_time_s : float or None
        From the impulse start into the band for good, s; None unless settled.
    peak_deviation_m : float
        Largest |gap - set point| over all channels from the impulse start on (or over the whole
        record if the trial failed before), m.
    final_rms_m : float
        RMS of gap - set point over all channels in the last ``hold_s`` (of the record), m.
    fault_time_s : float or None
        Time of the CONTACT/DROP event, s.
    message : str
    steady : bool
        Steady levitation wherever it is: no contact or drop, and every gap inside the band around
        its own final value (the mean of the last ``hold_s``) for good.
    final_offset_m : float
        Largest |final gap - set point| over the channels (final: the mean of the last ``hold_s``), m.
    levitated_s : float or None
        Lift-off trials: when every gap first came inside the band around the set point, s (None:
        never, or the trial started at the set point).
    """

    conditions: TrialConditions
    success: bool
    failure: FailureReason | None
    settling_time_s: float | None
    peak_deviation_m: float
    final_rms_m: float
    fault_time_s: float | None
    message: str
    steady: bool = False
    final_offset_m: float = float("nan")
    levitated_s: float | None = None
    elapsed_s: float = field(default=0.0, compare=False)
    process_id: int = field(default=0, compare=False)
    compiled_loop: bool = field(default=False, compare=False)

    @property
    def index(self) -> int:
        return self.conditions.index

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form (``failure`` as its name)."""
        return {
            "index": self.index, "conditions": self.conditions.to_dict(), "success": self.success,
            "failure": None if self.failure is None else self.failure.value,
            "settling_time_s": self.settling_time_s, "peak_deviation_m": self.peak_deviation_m,
            "final_rms_m": self.final_rms_m, "fault_time_s": self.fault_time_s, "message": self.message,
            "steady": self.steady, "final_offset_m": self.final_offset_m, "levitated_s": self.levitated_s,
            "elapsed_s": self.elapsed_s, "process_id": self.process_id, "compiled_loop": self.compiled_loop,
        }


@dataclass(frozen=True)
class Settling:
    """Result of :func:`settling`."""

    settled: bool
    settling_time_s: float | None
    peak_deviation_m: float
    final_rms_m: float
    final_offset_m: float = float("nan")


def settling(gap_m: np.ndarray, setpoint_m: np.ndarray, dt_s: float, event_s: float, band_m: float,
             hold_s: float, *, around: str = "setpoint") -> Settling:
    """Settling of every gap into ``reference +- band_m`` after ``event_s``.

    ``around="setpoint"``: the reference is ``setpoint_m``; ``"final"``: each gap's own final value
    (the mean of the last ``hold_s``), i.e. the motion has become steady wherever the body hangs.

    Parameters
    ----------
    gap_m : ndarray, shape (N, n_channels)
        Gaps at ``t = k dt_s``, m.
    setpoint_m : ndarray, shape (n_channels,)
    dt_s, event_s, band_m, hold_s : float
        Sample period, event time, band half-width, required final stay in the band (s, s, m, s).
    """
    n_hold = max(2, round(hold_s / dt_s))
    final = gap_m[-n_hold:].mean(axis=0)
    offset = float(np.max(np.abs(final - setpoint_m)))
    if around not in ("setpoint", "final"):
        raise TrialSpecError("around", f"must be 'setpoint' or 'final', not {around!r}")
    reference = setpoint_m if around == "setpoint" else final
    dev = np.abs(gap_m - reference[None, :]).max(axis=1)
    t = np.arange(dev.shape[0]) * dt_s
    after = t >= event_s - 1e-9 * dt_s
    peak = float(np.abs(gap_m - setpoint_m[None, :]).max(axis=1)[after].max()) if after.any() else float(
        np.abs(gap_m - setpoint_m[None, :]).max())
    tail = gap_m[-n_hold:] - setpoint_m[None, :]
    rms = float(np.sqrt(np.mean(tail**2)))
    ta, da = t[after], dev[after]
    outside = np.flatnonzero(da > band_m)
    if ta.size == 0:
        return Settling(False, None, peak, rms, offset)
    first_in = 0 if outside.size == 0 else int(outside[-1]) + 1
    if first_in >= ta.size or ta[-1] - ta[first_in] < hold_s - 1e-9 * dt_s:
        return Settling(False, None, peak, rms, offset)
    return Settling(True, max(0.0, float(ta[first_in] - event_s)), peak, rms, offset)


# -- per-process cache of the nominal model and its controller ------------------------------------
@dataclass(frozen=True)
class Nominal:
    """The nominal model, the law designed on it and the set-point gaps (n_channels,) in m."""

    model: PlantModel
    controller: LinearController
    setpoint_m: np.ndarray


_NOMINAL: dict[str, Nominal] = {}


def nominal(spec: TrialSpec) -> Nominal:
    """The nominal design of ``spec`` (cached per process by ``spec.design_key()``)."""
    key = spec.design_key()
    if key not in _NOMINAL:
        model = load_model(spec.model, spec.parameter_set, dict(spec.overrides))
        if spec.design_overrides is None and spec.design_parameter_set is None:
            controller = design(model, spec.law, spec.rate_hz, spec.settings_dict())
        else:  # designed on another plant (the 0.3 mm plate, the paper's 5-mode model), flown on this one
            design_set = spec.parameter_set if spec.design_parameter_set is None else spec.design_parameter_set
            design_overrides = spec.overrides if spec.design_overrides is None else spec.design_overrides
            designed_on = load_model(spec.model, design_set, dict(design_overrides))
            controller = design(designed_on, spec.law, spec.rate_hz, spec.settings_dict())
            if spec.bias == "levitated":
                controller = recentred(controller, model.linearize())
        setpoint = np.asarray(model.gaps_m(model.equilibrium()[0]), dtype=float)
        _NOMINAL[key] = Nominal(model, controller, setpoint)
    return _NOMINAL[key]


def _plant(spec: TrialSpec, model: PlantModel, conditions: TrialConditions) -> PlantModel:
    """The nominal plant with this trial's coil resistance and supports' gap."""
    changed: dict[str, float | tuple[float, ...]] = {}
    name = spec.randomisation.resistance_field
    if name is not None and conditions.resistance_scale != 1.0:
        value = getattr(model.params, name)
        values = value if isinstance(value, tuple) else (value,)
        if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in values):
            raise TrialSpecError("randomisation.resistance_field", f"{name!r} of {spec.model} is not numeric")
        drifted = tuple(float(v) * conditions.resistance_scale for v in values)  # one drift: common temperature
        changed[name] = drifted if isinstance(value, tuple) else drifted[0]
    if conditions.rest_gap_m is not None and conditions.rest_gap_m != model.params.drop_gap_m:
        changed["drop_gap_m"] = conditions.rest_gap_m
    return load_model(spec.model, model.params, changed) if changed else model


def _levitated_s(gap_m: np.ndarray, setpoint_m: np.ndarray, dt_s: float, band_m: float) -> float | None:
    """First time every gap is inside ``set point +- band_m`` (a lift-off reached the set point), s."""
    inside = np.flatnonzero(np.abs(gap_m - setpoint_m[None, :]).max(axis=1) <= band_m)
    return float(inside[0] * dt_s) if inside.size else None


def run_trial(spec: TrialSpec, index: int) -> TrialResult:
    """Run trial ``index`` (>= 0) of ``spec``; falls and unsettled responses are results, not errors."""
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise TrialSpecError("index", f"must be a whole number >= 0, not {index!r}")
    started = time.perf_counter()
    compiled_before = compiled_signatures()
    nom = nominal(spec)
    rest_gap_m = float(nom.model.params.drop_gap_m) if spec.start == "rest" else None
    conditions, noise = draw_conditions(spec, int(index), nom.model.n_channels, rest_gap_m)
    plant = _plant(spec, nom.model, conditions)
    if spec.start == "rest":
        x0 = plant.rest_state()
    else:
        x0 = plant.displaced_state(plant.equilibrium()[0], conditions.initial_gap_offset_m)
    n, dt = spec.n_samples, spec.dt_s
    pulse = pulse_samples(spec.impulse, conditions.impulse_time_s, dt, n)
    zero = np.zeros(n)
    force, offset = (zero, pulse) if spec.impulse.target == "actuators" else (pulse, zero)
    # a lift-off is over at the impulse: before it the plate may touch its supports again as it rises
    lift_off_samples = int(np.argmax(pulse != 0)) if spec.start == "rest" and np.any(pulse) else 0
    outcome = run_noisy_loop(plant, nom.controller, x0, dt, force, offset, noise, lift_off_samples)
    s = settling(outcome.gap_m, nom.setpoint_m, dt, conditions.impulse_time_s, spec.band_m, spec.hold_s)
    moving = settling(outcome.gap_m, nom.setpoint_m, dt, conditions.impulse_time_s, spec.band_m, spec.hold_s,
                      around="final")
    steady = not outcome.event_code and moving.settled
    if spec.success_criterion == "steady":
        s = moving
    if outcome.event_code:
        reason = FailureReason.CONTACT if outcome.event_code == EVENT_CONTACT else FailureReason.DROP
        fault_s = (outcome.gap_m.shape[0] - 1) * dt
        failure, settle_s, msg = reason, None, f"{reason.value} at {fault_s:.4f} s"
    elif not s.settled:
        fault_s, failure, settle_s = None, FailureReason.NOT_SETTLED, None
        where = "its final gaps" if spec.success_criterion == "steady" else "the set point"
        msg = f"not inside +-{spec.band_m:.3g} m of {where} for the last {spec.hold_s} s"
        if steady:
            msg += f" (steady {moving.final_offset_m:.3g} m away from the set point)"
    else:
        fault_s, failure, settle_s = None, None, s.settling_time_s
        msg = f"settled within +-{spec.band_m:.3g} m after {settle_s:.4f} s"
    levitated_s = (_levitated_s(outcome.gap_m, nom.setpoint_m, dt, spec.band_m) if spec.start == "rest"
                   else None)
    if spec.start == "rest" and levitated_s is None:
        msg += "; never reached the set point after lift-off"
    return TrialResult(conditions, failure is None, failure, settle_s, s.peak_deviation_m, s.final_rms_m,
                       fault_s, msg, steady, moving.final_offset_m, levitated_s,
                       elapsed_s=time.perf_counter() - started,
                       process_id=os.getpid(), compiled_loop=compiled_signatures() > compiled_before)


def run_chunk(spec: TrialSpec, indices: list[int]) -> list[TrialResult]:
    """Run the trials ``indices`` in this process (the unit of work of the pool and Dask schedulers)."""
    return [run_trial(spec, i) for i in indices]
