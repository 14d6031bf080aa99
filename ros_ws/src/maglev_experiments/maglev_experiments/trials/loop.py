"""The compiled trial loop: the closed loop of ``runner_compiled`` plus gap noise and an early stop.

Per sample, in the order of :func:`maglev_experiments.runner.run_loop`: the model's ``sense``
kernel, noise added to the measured gaps, the coil currents, ``maglev_control.kernel.controller_step``,
the model's ``actuate`` and ``step`` kernels. It records the sensed gaps (before the noise: the
gaps of any model, modal or not, through its own sensor kernel) and stops at the first CONTACT or
DROP event, which ends a trial as a failure.

The model kernels are passed as arguments (first-class dispatchers), so numba cannot cache this
loop on disk: it compiles once per process and per model class, about a second (the kernels
themselves come from numba's disk cache). :func:`compiled_signatures` says whether it has.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from maglev_control.controller import LinearController
from maglev_control.kernel import controller_step, pack_controller
from maglev_plant.models import PlantModel
from maglev_plant.models.kernels import EVENT_CONTACT, EVENT_DROP

__all__ = ["LoopOutcome", "compiled_signatures", "run_noisy_loop"]


@numba.njit(cache=False)
def _noisy_loop(sense, actuate, step, plant_params, current_matrix, x0, ctrl_params, nc, p, m,
                dt_s, force_n, offset, noise_m, gaps_out):
    x = x0.copy()
    xc = np.zeros(nc)
    n_ch = current_matrix.shape[0]
    y = np.empty(p)
    work = np.empty(nc + m)
    command = np.empty(m)
    saturated = np.empty(m, dtype=np.bool_)
    off = np.empty(m)
    n = force_n.shape[0]
    for k in range(n + 1):
        gaps, _ = sense(x, plant_params)
        for c in range(n_ch):
            gaps_out[k, c] = gaps[c]
        if k == n:
            break
        for c in range(n_ch):
            y[c] = gaps[c] + noise_m[k, c]
            acc = 0.0
            for j in range(x.shape[0]):
                acc += current_matrix[c, j] * x[j]
            y[n_ch + c] = acc
        controller_step(ctrl_params, nc, p, m, xc, y, work, command, saturated)
        for j in range(m):
            off[j] = offset[k]
        applied, _ = actuate(command, off, plant_params)
        x, code = step(x, applied, force_n[k], dt_s, plant_params)
        if code == EVENT_CONTACT or code == EVENT_DROP:
            gaps, _ = sense(x, plant_params)
            for c in range(n_ch):
                gaps_out[k + 1, c] = gaps[c]
            return k + 1, code
    return n, 0


@dataclass(frozen=True)
class LoopOutcome:
    """``gap_m`` (n_recorded, n_channels): sensed gaps (no added noise) up to the end or the fault sample;
    ``event_code``: 0, or the kernel's CONTACT/DROP code at sample ``n_recorded - 1``."""

    gap_m: np.ndarray
    event_code: int


def run_noisy_loop(model: PlantModel, controller: LinearController, x0: np.ndarray, dt_s: float,
                   force_n: np.ndarray, actuator_offset: np.ndarray, noise_m: np.ndarray) -> LoopOutcome:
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
    """
    kern = model.kernels()
    data = pack_controller(controller)
    n = force_n.shape[0]
    gaps = np.empty((n + 1, model.n_channels))
    n_done, code = _noisy_loop(
        kern.sense, kern.actuate, kern.step, kern.params,
        np.ascontiguousarray(model.current_matrix, dtype=float), np.ascontiguousarray(x0, dtype=float),
        data.params, data.n_states, data.n_outputs, data.n_inputs, float(dt_s),
        np.ascontiguousarray(force_n, dtype=float), np.ascontiguousarray(actuator_offset, dtype=float),
        np.ascontiguousarray(noise_m, dtype=float), gaps,
    )
    return LoopOutcome(gaps[: n_done + 1], int(code))


def compiled_signatures() -> int:
    """How many specialisations of the trial loop this process has compiled."""
    return len(_noisy_loop.signatures)
