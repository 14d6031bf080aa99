"""The random conditions of one trial and the per-sample inputs they give.

Trial ``i`` of a spec draws from ``numpy.random.default_rng([spec.seed, i])``, always in the same
order and always every quantity (a switched-off randomisation is scaled by 0), so a trial's
conditions depend on ``(seed, i)`` only: not on the scheduler, the worker or the order of trials.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from maglev_experiments.protocols.base import overlap
from maglev_experiments.simulation.trials.errors import TrialSpecError
from maglev_experiments.simulation.trials.spec import ImpulseSpec, TrialSpec

__all__ = ["TrialConditions", "draw_conditions", "pulse_samples"]


@dataclass(frozen=True)
class TrialConditions:
    """What trial ``index`` drew.

    Attributes
    ----------
    index : int
    resistance_scale : float
        Plant coil resistance / nominal (1.0 without drift); the controller keeps the nominal design.
    initial_gap_offset_m : tuple of float, length n_channels
        Initial gap minus set point, per channel, m.
    impulse_time_s : float
        Start of the impulse, s (``at_s`` plus the jitter).
    sensor_noise_std_m : float
        Standard deviation of the gap noise of this trial, m.
    rest_gap_m : float or None
        Lift-off trials: the supports' gap of this trial (the plant's ``drop_gap_m``), m; None when
        the trial starts at the set point.
    """

    index: int
    resistance_scale: float
    initial_gap_offset_m: tuple[float, ...]
    impulse_time_s: float
    sensor_noise_std_m: float
    rest_gap_m: float | None = None

    def to_dict(self) -> dict[str, object]:
        """JSON-able form."""
        d = asdict(self)
        d["initial_gap_offset_m"] = list(self.initial_gap_offset_m)
        return d


def draw_conditions(spec: TrialSpec, index: int, n_channels: int,
                    rest_gap_m: float | None = None) -> tuple[TrialConditions, np.ndarray]:
    """Conditions of trial ``index`` and its gap noise, shape (n_samples + 1, n_channels), m.

    ``rest_gap_m``: the nominal supports' gap (m) of a lift-off spec (``spec.start == "rest"``).
    Draw order: resistance drift, initial offsets (n_channels), impulse jitter, noise, the supports'
    gap (last, so the conditions of set-point trials are those drawn before it existed).
    """
    r = spec.randomisation
    rng = np.random.default_rng([spec.seed, index])
    scale = 1.0 + r.resistance_drift * float(rng.uniform(-1.0, 1.0))
    offsets = r.initial_gap_offset_m * rng.uniform(-1.0, 1.0, n_channels)
    jitter_s = r.impulse_jitter_samples * spec.dt_s * float(rng.uniform(0.0, 1.0))
    noise = r.sensor_noise_std_m * rng.standard_normal((spec.n_samples + 1, n_channels))
    rest_jitter_m = r.rest_gap_jitter_m * float(rng.uniform(-1.0, 1.0))
    if spec.start == "rest" and rest_gap_m is None:
        raise TrialSpecError("start", "a lift-off trial needs the nominal supports' gap (rest_gap_m)")
    conditions = TrialConditions(
        index=index,
        resistance_scale=scale,
        initial_gap_offset_m=tuple(float(v) for v in offsets),
        impulse_time_s=spec.impulse.at_s + jitter_s,
        sensor_noise_std_m=r.sensor_noise_std_m,
        rest_gap_m=rest_gap_m + rest_jitter_m if spec.start == "rest" and rest_gap_m is not None else None,
    )
    return conditions, noise


def pulse_samples(impulse: ImpulseSpec, start_s: float, dt_s: float, n_samples: int) -> np.ndarray:
    """The pulse held over each sample: the mean of the rectangular pulse over ``[k dt, (k+1) dt)``.

    The pulse has height ``impulse / pulse_s`` on ``[start_s, start_s + pulse_s)``; a sample it
    covers partly holds the covered fraction, so the delivered area is ``impulse`` for any start.
    Edges within ``SNAP_FRACTION`` of a sample instant snap onto it (``protocols.base.overlap``), so
    a sample-aligned pulse equals :class:`~maglev_experiments.protocols.ImpulseProtocol`'s.

    Returns
    -------
    ndarray, shape (n_samples,)
    """
    out = np.zeros(n_samples)
    height = impulse.impulse / impulse.pulse_s
    end_s = start_s + impulse.pulse_s
    first = max(0, math.floor(start_s / dt_s) - 1)
    last = min(n_samples, math.ceil(end_s / dt_s) + 1)
    for k in range(first, last):
        lo, hi = overlap(k * dt_s, dt_s, start_s, end_s)
        if hi > lo:
            out[k] = height if hi - lo >= dt_s * (1 - 1e-9) else height * (hi - lo) / dt_s
    return out
