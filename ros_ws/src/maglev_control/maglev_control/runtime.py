"""Run a :class:`LinearController` sample by sample and swap laws without a bump.

The per-sample update is :func:`maglev_control.kernel.controller_step`; this class owns the
state, the preallocated buffers, and the switching rules of :mod:`maglev_control.bumpless`.
Every method either completes or raises before changing anything.
"""

from __future__ import annotations

import numpy as np

from maglev_control.bumpless import SwitchReport, checked_vector, initial_state
from maglev_control.controller import FloatArray, LinearController
from maglev_control.errors import MeasurementError
from maglev_control.kernel import ControllerKernelData, controller_step, pack_controller


class ControllerRuntime:
    """The running law: its discrete state, limits and command.

    Parameters
    ----------
    controller
        The law to run.
    state : (nd,), optional
        Initial controller state; zero (the operating point) by default.
    """

    def __init__(self, controller: LinearController, state: object | None = None) -> None:
        self._install(controller, np.zeros(controller.n_states) if state is None else state)

    def _install(self, controller: LinearController, state: object) -> None:
        xc = np.array(state, dtype=np.float64, copy=True).reshape(-1)
        if xc.shape != (controller.n_states,) or not np.all(np.isfinite(xc)):
            raise MeasurementError(f"state must be {controller.n_states} finite values, got {xc}")
        data = pack_controller(controller)
        self._controller = controller
        self._data = data
        self._xc = xc
        self._work = np.empty(data.work_size)
        self._command = np.empty(data.n_inputs)
        self._saturated = np.empty(data.n_inputs, dtype=np.bool_)

    @property
    def controller(self) -> LinearController:
        """The law currently running."""
        return self._controller

    @property
    def state(self) -> FloatArray:
        """Copy of the controller state for the next sample, (nd,)."""
        return self._xc.copy()

    @property
    def kernel_data(self) -> ControllerKernelData:
        """Flat parameters of the running law for a compiled loop."""
        return self._data

    def step(self, y_measured: object) -> tuple[FloatArray, np.ndarray]:
        """Advance one sample.

        Parameters
        ----------
        y_measured : (p,)
            Measured gaps (m) then currents (A), absolute.

        Returns
        -------
        command : (m,) float
            Command after the limits, A or V.
        saturated : (m,) bool
            Whether each command was clipped.
        """
        d = self._data
        y = checked_vector(y_measured, "y_measured", d.n_outputs)
        controller_step(d.params, d.n_states, d.n_outputs, d.n_inputs, self._xc, y, self._work,
                        self._command, self._saturated)
        return self._command.copy(), self._saturated.copy()

    def switch_to(
        self, new_controller: LinearController, y_measured: object, last_command: object
    ) -> SwitchReport:
        """Hand over to ``new_controller`` at the sample whose measurement is ``y_measured``.

        Call before :meth:`step` of that sample. See :mod:`maglev_control.bumpless` for how the
        new state is chosen (estimate carried over between plant-estimate laws, else the steady
        state matched to ``last_command``).
        """
        old = self._controller
        if new_controller.n_outputs != old.n_outputs or new_controller.n_inputs != old.n_inputs:
            raise MeasurementError(
                f"new controller has {new_controller.n_outputs} outputs/{new_controller.n_inputs} commands, "
                f"running one has {self._controller.n_outputs}/{self._controller.n_inputs}"
            )
        xc, report = initial_state(
            new_controller, y_measured, last_command, previous=self._controller, previous_state=self._xc
        )
        self._install(new_controller, xc)
        return report

    def reset(self, y_measured: object | None = None, last_command: object | None = None) -> SwitchReport:
        """Restart the running law: zero state, or (given both) its steady state matched to the command."""
        c = self._controller
        if y_measured is None and last_command is None:
            self._xc[:] = 0.0
            jump = np.full(c.n_inputs, np.nan)
            return SwitchReport(mode="zero", command_jump=jump)
        if y_measured is None or last_command is None:
            raise MeasurementError("reset needs both y_measured and last_command, or neither")
        xc, report = initial_state(c, y_measured, last_command)
        self._xc[:] = xc
        return report
