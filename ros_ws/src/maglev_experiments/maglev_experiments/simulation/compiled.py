"""The compiled ROS-free closed loop: plant and controller kernels in one ``@njit`` loop.

Same kernels as the nodes (``ModelKernels.sense/actuate/step`` of the plant model and
``maglev_control.kernel.controller_step``), same order of calls as
:func:`maglev_experiments.simulation.runner.run_loop`; only the Python dispatch between them is
gone. ``run_samples`` (:func:`samples_runner`) is the one compiled per-sample loop: long studies and benchmarks
(:class:`CompiledLoop`) and the Monte-Carlo trials (:mod:`maglev_experiments.simulation.trials`, with gap
noise and a stop at the first fault) run it. The excitation is precomputed per sample.

The loop is built per model (:func:`samples_runner`, a closure over the model's kernels) and cached
on disk by :func:`~maglev_plant.jit_cache.cached_njit`: it compiles once per machine and model class
(about a second) and later processes load it. :func:`compiled_signatures` says whether this process
has prepared it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from maglev_control.controller import LinearController
from maglev_control.kernel import controller_step, pack_controller
from maglev_experiments.protocols import Protocol
from maglev_plant.jit_cache import cached_njit
from maglev_plant.models import PlantModel
from maglev_plant.models.kernels import EVENT_CONTACT, EVENT_DROP

#: ``run_samples`` ended at the last sample / at the first CONTACT or DROP (``stop_on_fault``).
RAN_TO_END = 0


_RUNNERS: dict[tuple[int, int, int], Any] = {}


def samples_runner(sense: Callable, actuate: Callable, step: Callable) -> Any:
    """The compiled per-sample loop ``run_samples`` (below) over a plant model's ``sense``,
    ``actuate`` and ``step`` kernels (``PlantModel.kernels()``): built once per process and model,
    compiled once per machine (:func:`~maglev_plant.jit_cache.cached_njit`; later processes load it
    from numba's disk cache)."""
    key = (id(sense), id(actuate), id(step))
    if key not in _RUNNERS:
        _RUNNERS[key] = _build_runner(sense, actuate, step)
    return _RUNNERS[key]


def _build_runner(sense: Callable, actuate: Callable, step: Callable) -> Any:
    @cached_njit
    def run_samples(plant_params, current_matrix, x0, ctrl_params, nc, p, m, xc0,
                    dt_s, force_n, offset, noise_m, stop_on_fault, drop_free_until, gaps_out, commands_out):
        """The closed loop, one sample after the other: the one per-sample loop of every compiled run.

        Per sample ``k``, in the order the nodes follow (and :func:`maglev_experiments.simulation.runner.run_loop`):
        the model's ``sense`` kernel (gaps recorded in ``gaps_out[k]``, as sensed), the measured gaps
        ``gaps + noise_m[k]`` and the coil currents ``current_matrix @ x`` as the controller's outputs,
        ``controller_step`` (command recorded in ``commands_out[k]``), the model's ``actuate`` with the
        actuator ``offset[k]``, and ``step`` with ``force_n[k]``.

        Parameters
        ----------
        plant_params
            The plant model's flat parameters (``PlantModel.kernels().params``).
        current_matrix : (channels, n)
            Coil currents of the state.
        x0 : (n,)
            Plant state at sample 0.
        ctrl_params, nc, p, m, xc0
            The controller (``pack_controller``): parameters, order, outputs, commands, state at sample 0.
        dt_s : float
            Sample period, s.
        force_n, offset : (N,)
            External force (N) and offset on every actuator input (command unit), held per sample.
        noise_m : (N + 1, channels)
            Added to the gaps the controller sees (zeros: none), m.
        stop_on_fault : bool
            End at the first CONTACT or DROP (its sample's gaps are still recorded) instead of going on.
        drop_free_until : int
            A DROP in a sample before this one is no fault: a lift-off, whose body may settle back onto
            its supports before it rises (0: every DROP is one). A CONTACT always is.
        gaps_out : (N + 1, channels), commands_out : (N, m)
            Out: sensed gaps, commands.

        Returns
        -------
        (x, n_done, first_fault, faults)
            The last plant state; the last sample recorded (N, or the fault's sample); the kernel's
            code of the first CONTACT/DROP (``RAN_TO_END`` if none); how many there were.
        """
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
        first_fault = RAN_TO_END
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
                commands_out[k, j] = command[j]
                off[j] = offset[k]
            applied, _ = actuate(command, off, plant_params)
            x, code = step(x, applied, force_n[k], dt_s, plant_params)
            if code == EVENT_CONTACT or (code == EVENT_DROP and k >= drop_free_until):
                faults += 1
                if first_fault == RAN_TO_END:
                    first_fault = code
                if stop_on_fault:
                    gaps, _ = sense(x, plant_params)
                    for c in range(n_ch):
                        gaps_out[k + 1, c] = gaps[c]
                    return x, k + 1, first_fault, faults
        return x, n, first_fault, faults

    return run_samples


def run_compiled(model: PlantModel, controller: LinearController, x0: np.ndarray, dt_s: float,
                 force_n: np.ndarray, actuator_offset: np.ndarray, noise_m: np.ndarray | None = None,
                 *, stop_on_fault: bool = False,
                 drop_free_until: int = 0) -> tuple[np.ndarray, np.ndarray, int, int, int]:
    """:func:`run_samples` for ``model`` and ``controller`` (which starts at rest) from state ``x0``
    (``stop_on_fault``, ``drop_free_until``: as there).

    Returns ``(gaps (n_done + 1, channels), commands (N, m), n_done, first_fault, faults)``.
    """
    kern = model.kernels()
    data = pack_controller(controller)
    n = force_n.shape[0]
    noise = np.zeros((n + 1, model.n_channels)) if noise_m is None else np.ascontiguousarray(noise_m, dtype=float)
    gaps = np.empty((n + 1, model.n_channels))
    commands = np.empty((n, data.n_inputs))
    run_samples = samples_runner(kern.sense, kern.actuate, kern.step)
    _, n_done, first_fault, faults = run_samples(
        kern.params,
        np.ascontiguousarray(model.current_matrix, dtype=float), np.ascontiguousarray(x0, dtype=float),
        data.params, data.n_states, data.n_outputs, data.n_inputs, np.zeros(data.n_states), float(dt_s),
        np.ascontiguousarray(force_n, dtype=float), np.ascontiguousarray(actuator_offset, dtype=float), noise,
        stop_on_fault, int(drop_free_until), gaps, commands,
    )
    return gaps[: n_done + 1], commands, int(n_done), int(first_fault), int(faults)


def compiled_signatures() -> int:
    """How many specialisations of the compiled loop this process has prepared (compiled, or loaded
    from the disk cache): one per model class."""
    return sum(len(runner.signatures) for runner in _RUNNERS.values())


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
        x0, _ = self.model.equilibrium()
        x0 = self.model.displaced_state(x0, initial_gap_offset_m)
        gaps, commands, _, _, faults = run_compiled(self.model, self.controller, x0, dt, force, offset)
        return gaps, commands, faults


def compile_loop(model: PlantModel, controller: LinearController) -> CompiledLoop:
    """Bind ``model`` and ``controller``; the first ``run`` compiles (about a second)."""
    return CompiledLoop(model, controller)
