"""Sample-by-sample plant simulation: the core the plant node wraps.

``PlantSimulator`` owns the truth state and the sample counter. ``sample()`` says what
the sensors see at the current sample; ``advance()`` holds a command (and a force)
over one sample period and integrates the model with its own accurate integrator.
The node, the ROS-free runner and the tests all call these two methods, so a ROS
graph in lock-step and a plain loop execute the same arithmetic.

The hot path calls the model's compiled kernels (``PlantModel.kernels()``: the very
functions behind ``PlantModel.sense/actuate/step``) directly, after checking the
inputs once here, because the per-call argument checks of the Python methods cost
more than the integration itself at several thousand samples per second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from maglev_plant.errors import ModelDimensionError, ParameterError
from maglev_plant.finite import all_finite
from maglev_plant.models import PlantModel
from maglev_plant.models.base import PlantEvent as PlantEventKind

FloatArray = NDArray[np.float64]
_NO_EVENT = PlantEventKind.NONE  # (an enum member looked up on its class costs a Python call)


@dataclass(slots=True)
class Sample:
    """What the plant shows at one sample instant ``time_s = index * dt_s`` (read it, do not change it).

    (Not frozen: one is built every sample, and a frozen dataclass's ``__init__`` costs three times
    a slotted one's, 1.9 against 0.6 us here, 4 us of a realtime sample inside the graph.)
    """

    index: int
    time_s: float
    gap_measured_m: FloatArray
    in_range: NDArray[np.bool_]
    current_a: FloatArray
    state: FloatArray


@dataclass(slots=True)
class AdvanceResult:
    """Outcome of one held-input sample period (slotted, not frozen, as :class:`Sample`)."""

    applied_command: FloatArray
    saturated: NDArray[np.bool_]
    event: PlantEventKind
    detail: str


def _selected_entries(matrix: FloatArray) -> NDArray[np.intp] | None:
    """The column each row of ``matrix`` picks, if every row is a row of the identity; else None."""
    if matrix.ndim != 2 or not np.all((matrix == 0.0) | (matrix == 1.0)) or not np.all(matrix.sum(axis=1) == 1.0):
        return None
    return np.ascontiguousarray(matrix.argmax(axis=1), dtype=np.intp)


class PlantSimulator:
    """Holds a model's truth state between samples.

    Parameters
    ----------
    model : PlantModel
        The nonlinear model (its ``step`` integrates one held-input period).
    rate_hz : float
        Sample rate; the held-input period is ``1 / rate_hz`` seconds.
    initial_gap_offset_m : float
        Initial gap minus the equilibrium gap (the rest of the state is the equilibrium).
    start : {"setpoint", "rest"}
        Start at the equilibrium (moved by ``initial_gap_offset_m``) or at rest on the catcher with
        the coils off (:meth:`PlantModel.rest_state`: a lift-off; the offset must then be 0).
    """

    def __init__(self, model: PlantModel, rate_hz: float, initial_gap_offset_m: float = 0.0,
                 start: str = "setpoint") -> None:
        if not np.isfinite(rate_hz) or rate_hz <= 0.0:
            raise ParameterError("rate_hz", f"must be a positive finite number of samples per second, got {rate_hz}")
        if not np.isfinite(initial_gap_offset_m):
            raise ParameterError("initial_gap_offset_m", "must be finite")
        if start not in ("setpoint", "rest"):
            raise ParameterError("start", f"must be 'setpoint' or 'rest', not {start!r}")
        if start == "rest" and initial_gap_offset_m != 0.0:
            raise ParameterError("initial_gap_offset_m", "must be 0 when start = 'rest' (the body lies on its catcher)")
        self.model = model
        self._kernels = model.kernels()
        self._current_matrix = np.ascontiguousarray(model.current_matrix, dtype=float)
        # The currents are state entries in every model (rows of the identity): picked by index, a
        # third of what the (1 x n) @ (n,) product cost a 5 kHz realtime sample; a general matrix stays.
        self._current_index: NDArray[np.intp] | None = _selected_entries(self._current_matrix)
        self.rate_hz = float(rate_hz)
        self.dt_s = 1.0 / self.rate_hz
        x_eq, command_eq = model.equilibrium()
        self.command_eq = np.asarray(command_eq, dtype=float)
        self._x0 = model.rest_state() if start == "rest" else model.displaced_state(x_eq, initial_gap_offset_m)
        self._zero_offset = np.zeros(self.command_eq.shape[0])
        self.reset()

    @property
    def n_commands(self) -> int:
        return int(self.command_eq.shape[0])

    def reset(self) -> None:
        """Back to the initial state at sample 0."""
        self.x = self._x0.copy()
        self.index = 0

    def sample(self) -> Sample:
        """Sensor view of the current state (no state change)."""
        gaps, in_range = self._kernels.sense(self.x, self._kernels.params)
        return Sample(
            index=self.index,
            time_s=self.index * self.dt_s,
            gap_measured_m=gaps,
            in_range=in_range,
            current_a=(self._current_matrix @ self.x if self._current_index is None
                       else self.x.take(self._current_index)),
            state=self.x.copy(),
        )

    def advance(
        self, command: FloatArray, force_n: float = 0.0, actuator_offset: ArrayLike | None = None
    ) -> AdvanceResult:
        """Hold ``command`` (plus ``actuator_offset``) and ``force_n`` for one period.

        Non-finite inputs are refused (the state does not change), so nothing a
        publisher sends can put a NaN into the plant.
        """
        command = np.asarray(command, dtype=float).reshape(-1)
        if command.shape != self._zero_offset.shape:
            raise ModelDimensionError(f"command has {command.shape[0]} entries, the model takes {self.n_commands}")
        force_n = float(force_n)
        if not (math.isfinite(force_n) and all_finite(command.tolist())):
            raise ModelDimensionError("command and force_n must be finite")
        offset = self._zero_offset
        if actuator_offset is not None and np.size(actuator_offset):
            offset = np.asarray(actuator_offset, dtype=float).reshape(-1)
            if offset.shape != command.shape or not all_finite(offset.tolist()):
                raise ModelDimensionError("actuator_offset must be finite with one entry per command")
        k = self._kernels
        applied, saturated = k.actuate(command, offset, k.params)
        x_before = self.x
        x_next, code = k.step(x_before, applied, force_n, self.dt_s, k.params)
        if code:
            event = PlantEventKind(code)
            detail = self.model.describe_event(event, x_before, x_next)
        else:
            event, detail = _NO_EVENT, ""
        self.x = x_next
        self.index += 1
        return AdvanceResult(applied, saturated, event, detail)
