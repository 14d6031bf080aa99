"""A trial's closed loop: the compiled loop (:func:`maglev_experiments.simulation.compiled.run_samples`)
with gap noise, stopped at the first CONTACT or DROP event, which ends a trial as a failure (a DROP
during a lift-off, before ``drop_free_until``, does not: the plate may sag back onto its supports).

It records the sensed gaps (before the noise: the gaps of any model, modal or not, through its own
sensor kernel).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maglev_control.controller import LinearController
from maglev_experiments.simulation.compiled import compiled_signatures, run_compiled
from maglev_plant.models import PlantModel

__all__ = ["LoopOutcome", "compiled_signatures", "run_noisy_loop"]


@dataclass(frozen=True)
class LoopOutcome:
    """``gap_m`` (n_recorded, n_channels): sensed gaps (no added noise) up to the end or the fault sample;
    ``event_code``: 0, or the kernel's CONTACT/DROP code at sample ``n_recorded - 1``."""

    gap_m: np.ndarray
    event_code: int


def run_noisy_loop(model: PlantModel, controller: LinearController, x0: np.ndarray, dt_s: float,
                   force_n: np.ndarray, actuator_offset: np.ndarray, noise_m: np.ndarray,
                   drop_free_until: int = 0) -> LoopOutcome:
    """Run the closed loop from state ``x0`` (n,) over ``force_n.shape[0]`` samples.

    Parameters
    ----------
    model, controller
        The plant (with this trial's parameters) and the (nominal) controller.
    x0 : ndarray, shape (n,)
        Initial plant state; the controller starts at rest (zero state).
    dt_s : float
        Sample period, s.
    force_n, actuator_offset : ndarray, shape (N,)
        External force (N) and offset on every actuator input (command unit), held per sample.
    noise_m : ndarray, shape (N + 1, n_channels)
        Added to the measured gaps the controller sees, m.
    drop_free_until : int
        First sample at which a DROP ends the run (0: every DROP); a CONTACT always does.
    """
    gaps, _, _, code, _ = run_compiled(model, controller, x0, dt_s, force_n, actuator_offset, noise_m,
                                       stop_on_fault=True, drop_free_until=drop_free_until)
    return LoopOutcome(gaps, code)
