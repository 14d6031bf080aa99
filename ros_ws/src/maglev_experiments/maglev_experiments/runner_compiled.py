"""The compiled ROS-free closed loop: plant and controller kernels in one ``@njit`` loop.

Same kernels as the nodes (``ModelKernels.sense/actuate/step`` of the plant model and
``maglev_control.kernel.controller_step``), same order of calls as
:func:`maglev_experiments.runner.run_loop`; only the Python dispatch between them is
gone. Used for long studies and benchmarks; the excitation is precomputed per sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from maglev_control.controller import LinearController
from maglev_control.kernel import controller_step, pack_controller
from maglev_experiments.protocols import Protocol
from maglev_plant.models import PlantModel


@numba.njit(cache=False)
def _loop(sense, actuate, step, plant_params, current_matrix, x0, ctrl_params, nc, p, m, xc0,
          dt_s, force_n, offset, gaps_out, commands_out):
    x = x0.copy()
    xc = xc0.copy()
    n_ch = current_matrix.shape[0]
    y = np.empty(p)
    work = np.empty(nc + m)
    command = np.empty(m)
    saturated = np.empty(m, dtype=np.bool_)
    off = np.empty(m)
    n = force_n.shape[0]
    faults = 0
    for k in range(n + 1):
        gaps, _ = sense(x, plant_params)
        for c in range(n_ch):
            gaps_out[k, c] = gaps[c]
            y[c] = gaps[c]
            acc = 0.0
            for j in range(x.shape[0]):
                acc += current_matrix[c, j] * x[j]
            y[n_ch + c] = acc
        if k == n:
            break
        controller_step(ctrl_params, nc, p, m, xc, y, work, command, saturated)
        for j in range(m):
            commands_out[k, j] = command[j]
            off[j] = offset[k]
        applied, _ = actuate(command, off, plant_params)
        x, code = step(x, applied, force_n[k], dt_s, plant_params)
        if code == 1 or code == 2:
            faults += 1
    return x, faults


@dataclass(frozen=True)
class CompiledLoop:
    """A plant model and a controller bound to the compiled loop."""

    model: PlantModel
    controller: LinearController

    def run(self, rate_hz: float, duration_s: float, protocol: Protocol | None = None,
            initial_gap_offset_m: float = 0.0) -> tuple[np.ndarray, np.ndarray, int]:
        """Gaps (N+1, channels) measured, commands (N, m), number of contact/drop events."""
        dt = 1.0 / rate_hz
        n = round(duration_s * rate_hz)
        force = np.zeros(n)
        offset = np.zeros(n)
        if protocol is not None:
            for k in range(n):
                e = protocol.excitation(k * dt, dt)
                force[k], offset[k] = e.force_n, e.actuator_offset
        kern = self.model.kernels()
        data = pack_controller(self.controller)
        x0, _ = self.model.equilibrium()
        x0 = self.model.displaced_state(x0, initial_gap_offset_m)
        gaps = np.empty((n + 1, self.model.n_channels))
        commands = np.empty((n, data.n_inputs))
        _, faults = _loop(kern.sense, kern.actuate, kern.step, kern.params,
                          np.ascontiguousarray(self.model.current_matrix, dtype=float), x0, data.params,
                          data.n_states, data.n_outputs, data.n_inputs, np.zeros(data.n_states), dt, force, offset,
                          gaps, commands)
        return gaps, commands, int(faults)


def compile_loop(model: PlantModel, controller: LinearController) -> CompiledLoop:
    """Bind ``model`` and ``controller``; the first ``run`` compiles (about a second)."""
    return CompiledLoop(model, controller)
