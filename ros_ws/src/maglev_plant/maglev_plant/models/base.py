"""The plant-model contract: :class:`PlantModel` and its result types.

A model is a vector field ``dx/dt = f(t, x, command, force_n)`` with named states (SI,
absolute values, units in the names), a gap sensor, an actuator and a sample integrator.
The numerics live in numba kernels (:class:`ModelKernels`); the Python methods validate
their arguments and call the same compiled kernels, so a node, a compiled runner and an
analysis all evaluate one set of equations.
"""

from __future__ import annotations

import abc
import dataclasses
import enum
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from maglev_plant.errors import ModelArgumentError, ModelDimensionError, ParameterError
from maglev_plant.jit_cache import interpreted
from maglev_plant.linear import LinearModel
from maglev_plant.models import kernels as kn

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

__all__ = ["ModelKernels", "ParameterSet", "PlantEvent", "PlantModel", "StepResult"]


class ParameterSet(Protocol):
    """What the model code needs of a model's frozen parameter dataclass (``params_type``)."""

    __dataclass_fields__: ClassVar[dict[str, dataclasses.Field[Any]]]  # a dataclass (as typeshed's DataclassInstance)

    def to_array(self) -> FloatArray: ...


class PlantEvent(enum.IntEnum):
    """What happened to the body during a sample: the codes of the kernel ``step`` (NONE to
    RECOVERED), and the two the simulator reports instead while a fixture is engaged (never a
    kernel code; :meth:`maglev_plant.simulator.PlantSimulator.set_fixture`)."""

    NONE = kn.EVENT_NONE
    CONTACT = kn.EVENT_CONTACT  # reached the contact gap: held at the magnet
    DROP = kn.EVENT_DROP  # reached the drop gap: resting on the catcher
    RECOVERED = kn.EVENT_RECOVERED  # left the magnet or the catcher
    FIXTURE_HELD = 4  # a fixture is engaged: the body came against its shim
    FIXTURE_RELEASED = 5  # a fixture is engaged: the body left its shim (the drop-off)


@dataclass(frozen=True)
class StepResult:
    """State after one sample: ``x`` (n,), the ``event`` of the sample and a sentence."""

    x: FloatArray
    event: PlantEvent
    detail: str = ""


@dataclass(frozen=True)
class ModelKernels:
    """The compiled functions of a model and its flat parameter vector.

    All functions are ``@njit`` and take numpy arrays only, so they can be called from
    other ``@njit`` code, either passed as arguments or captured by a closure factory::

        from numba import njit

        def make_pd_runner(kern):
            step, sense, actuate = kern.step, kern.sense, kern.actuate

            @njit
            def run(x0, params, n_samples, dt_s, gap_ref_m, i0_a, kp_a_m, kd_a_s_m):
                x = x0.copy()
                offset = np.zeros(1)
                gap_prev = sense(x, params)[0][0]
                for _ in range(n_samples):
                    gap = sense(x, params)[0][0]
                    cmd = np.array([i0_a + kp_a_m * (gap - gap_ref_m) + kd_a_s_m * (gap - gap_prev) / dt_s])
                    gap_prev = gap
                    applied, _ = actuate(cmd, offset, params)
                    x, _ = step(x, applied, 0.0, dt_s, params)
                return x

            return run

        kern = load_model("ball_inoue").kernels()
        run = make_pd_runner(kern)          # or: @njit def run(step, sense, actuate, ...)
        run(x0, kern.params, 100_000, 1e-3, 5.25e-3, 2.291, 1368.0, 17.6)

    Attributes
    ----------
    params
        ``float64`` flat parameter vector (a copy; layout ``kernels.P_*`` then the model's).
    rhs
        ``rhs(t, x (n,), command (m,), force_n, params) -> dx/dt (n,)``.
    jac
        ``jac(t, x, command, force_n, params) -> (A (n, n), B (n, m), E (n, 1))``.
    step
        ``step(x (n,), applied (m,), force_n, dt_s, params) -> (x_next (n,), event_code)``.
    sense
        ``sense(x (n,), params) -> (gaps_m (n_channels,), in_range (n_channels,) bool)``.
    actuate
        ``actuate(command (m,), offset (m,), params) -> (applied (m,), saturated (m,) bool)``.
    """

    params: FloatArray
    rhs: Callable[..., Any]
    jac: Callable[..., Any]
    step: Callable[..., Any]
    sense: Callable[..., Any]
    actuate: Callable[..., Any]


class PlantModel(abc.ABC):
    """A nonlinear plant with ``n_channels`` gaps and coils.

    Subclasses set the class attributes, implement :meth:`equilibrium`, and provide the
    kernels (``_KERNELS``), the state names and the coil-current output matrix.
    """

    name: ClassVar[str]
    command_mode: ClassVar[str]  # "current" | "voltage"
    input_names: ClassVar[tuple[str, ...]]
    params_type: ClassVar[type[ParameterSet]]
    default_parameter_set: ClassVar[str]
    n_channels: ClassVar[int] = 1
    _rhs: ClassVar[Callable[..., Any]]
    _jac: ClassVar[Callable[..., Any]]
    _step: ClassVar[Callable[..., Any]]

    def __init__(self, params: Any, *, source: str = "<direct>") -> None:
        if not isinstance(params, self.params_type):
            raise TypeError(f"params must be {self.params_type.__name__}, not {type(params).__name__}")
        # Any: each model has its own parameter dataclass, and callers read its fields by name.
        self.params: Any = params
        self.source = source
        self._flat: FloatArray = params.to_array()

    # -- model description (subclass hooks) ------------------------------------------------
    @property
    @abc.abstractmethod
    def state_names(self) -> tuple[str, ...]:
        """Names of the states, units in the names."""

    @property
    @abc.abstractmethod
    def state_kinds(self) -> tuple[str, ...]:
        """What each state is: ``"position"``, ``"velocity"`` or ``"current"`` (what a law weighs)."""

    @property
    def output_kinds(self) -> tuple[str, ...]:
        """The outputs' kinds: the gaps, then the coil currents."""
        return ("position",) * self.n_channels + ("current",) * self.n_channels

    @property
    @abc.abstractmethod
    def current_matrix(self) -> FloatArray:
        """(n_channels, n): coil currents (A) as a linear function of the state."""

    @abc.abstractmethod
    def equilibrium(self, gap_m: float | None = None) -> tuple[FloatArray, FloatArray]:
        """Equilibrium ``(x_eq (n,), command_eq (m,))`` at ``gap_m`` (default: the set point)."""

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @property
    def output_names(self) -> tuple[str, ...]:
        if self.n_channels == 1:
            return ("gap_m", "coil_current_a")
        gaps = tuple(f"gap_{c}_m" for c in range(self.n_channels))
        return gaps + tuple(f"coil_current_{c}_a" for c in range(self.n_channels))

    def kernels(self) -> ModelKernels:
        """The compiled functions and a copy of the flat parameter vector."""
        cls = type(self)
        return ModelKernels(self._flat.copy(), cls._rhs, cls._jac, cls._step, kn.sense, kn.actuate)

    # -- argument checks -------------------------------------------------------------------
    def _state(self, x: ArrayLike) -> FloatArray:
        arr = np.asarray(x, dtype=float)
        if arr.shape != (self.n_states,):
            raise ModelDimensionError(f"x has shape {arr.shape}, expected ({self.n_states},)")
        if not np.all(np.isfinite(arr)):
            raise ModelDimensionError("x has non-finite entries")
        return np.ascontiguousarray(arr)

    def _inputs(self, value: ArrayLike, name: str, *, allow_inf: bool = False) -> FloatArray:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
        if arr.shape != (self.n_inputs,):
            raise ModelDimensionError(f"{name} has shape {arr.shape}, expected ({self.n_inputs},)")
        bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
        if np.any(bad):
            raise ModelDimensionError(f"{name} has {'NaN' if allow_inf else 'non-finite'} entries")
        return np.ascontiguousarray(arr)

    @staticmethod
    def _scalar(value: float, name: str) -> float:
        number = float(value)
        if not np.isfinite(number):
            raise ModelArgumentError(name, f"must be finite, not {number}")
        return number

    # -- the contract ----------------------------------------------------------------------
    def rhs(self, t: float, x: ArrayLike, command: ArrayLike, force_n: float) -> FloatArray:
        """``dx/dt`` (n,) at state ``x`` (n,) with ``command`` (m,) and external force (N)."""
        return type(self)._rhs(
            self._scalar(t, "t"), self._state(x), self._inputs(command, "command"),
            self._scalar(force_n, "force_n"), self._flat,
        )

    def jacobian(
        self, t: float, x: ArrayLike, command: ArrayLike, force_n: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Analytic ``(A (n, n), B (n, m), E (n, 1))`` = d rhs / d (x, command, force_n)."""
        return type(self)._jac(
            self._scalar(t, "t"), self._state(x), self._inputs(command, "command"),
            self._scalar(force_n, "force_n"), self._flat,
        )

    def gaps_m(self, x: ArrayLike) -> FloatArray:
        """True gaps (n_channels,), m."""
        return self._state(x)[: self.n_channels].copy()

    def displaced_state(self, x: ArrayLike, gap_offset_m: float | ArrayLike) -> FloatArray:
        """``x`` with the gaps moved by ``gap_offset_m`` (m; one value for every gap, or one per
        channel), the rest unchanged: the initial state of a run started off the set point."""
        out = self._state(x).copy()
        offset = np.broadcast_to(np.asarray(gap_offset_m, dtype=float), (self.n_channels,))
        if not np.all(np.isfinite(offset)):
            raise ModelArgumentError("gap_offset_m", f"must be finite, not {gap_offset_m!r}")
        out[: self.n_channels] += offset
        return out

    def rest_state(self) -> FloatArray:
        """The body at rest on its catcher with the coils off: the state of a rig before lift-off.

        Every gap at ``drop_gap_m`` (the equilibrium moved there by :meth:`displaced_state`: a pure
        heave of a plate, whose equilibrium is flat), no motion, no current. It is a rest state
        when gravity presses the body onto every stop it touches; a plate whose magnets were placed
        for a flat equilibrium rests so on supports under its magnets, each carrying that magnet's
        share of the weight (``tests/maglev_plant/test_rest_state.py`` steps it and sees it stay).
        """
        x_eq, _ = self.equilibrium()
        x = self.displaced_state(x_eq, self._flat[kn.P_DROP] - self.gaps_m(x_eq))
        x[np.asarray(self.state_kinds) != "position"] = 0.0
        return x

    def currents_a(self, x: ArrayLike) -> FloatArray:
        """Coil (terminal) currents (n_channels,), A."""
        return self.current_matrix @ self._state(x)

    def sense(self, x: ArrayLike) -> tuple[FloatArray, BoolArray]:
        """Measured gaps (n_channels,) after sensor range and ADC, and ``in_range`` flags."""
        return kn.sense(self._state(x), self._flat)

    def actuate(self, command: ArrayLike, offset: ArrayLike | None = None) -> tuple[FloatArray, BoolArray]:
        """Applied command (m,): ``command + offset`` (a disturbance added ahead of the DAC) after the
        DAC and the limits, and
        ``saturated`` flags. ``+-inf`` commands saturate; NaN raises."""
        cmd = self._inputs(command, "command", allow_inf=True)
        off = np.zeros(self.n_inputs) if offset is None else self._inputs(offset, "offset")
        return kn.actuate(cmd, off, self._flat)

    def step(self, x: ArrayLike, applied: ArrayLike, force_n: float, dt_s: float) -> StepResult:
        """Integrate one sample of ``dt_s`` with ``applied`` (m,) and ``force_n`` held."""
        x_arr = self._state(x)
        dt = self._scalar(dt_s, "dt_s")
        if dt <= 0.0:
            raise ModelArgumentError("dt_s", f"must be > 0 s, not {dt}")
        x_next, code = type(self)._step(
            x_arr, self._inputs(applied, "applied"), self._scalar(force_n, "force_n"), dt, self._flat
        )
        event = PlantEvent(code)
        return StepResult(x_next, event, self.describe_event(event, x_arr, x_next))

    def describe_event(self, event: PlantEvent, x_before: FloatArray, x_after: FloatArray) -> str:
        """One sentence on ``event`` for logs and PlantEvent messages ("" for NONE)."""
        p = self._flat
        if event is PlantEvent.CONTACT:
            return f"gap reached the contact gap {p[kn.P_CONTACT] * 1e3:.3f} mm: body held at the magnet"
        if event is PlantEvent.DROP:
            return f"gap reached the drop gap {p[kn.P_DROP] * 1e3:.3f} mm: body resting on the catcher"
        if event is PlantEvent.RECOVERED:
            left = "magnet" if kn.stop_status(x_before[0], p) == kn.STATUS_CONTACT else "catcher"
            return f"body left the {left}: gap {x_after[0] * 1e3:.3f} mm"
        return ""

    # -- test fixtures of the rig (PlantSimulator.set_fixture, set_series_resistance) -------
    def fixture_parameters(self, params: FloatArray, gap_m: float, travel_m: float) -> FloatArray:
        """``params`` (a flat kernel vector of this model) with the body's stops moved to a fixture
        whose shim is at ``gap_m`` and whose floor ``travel_m`` below it; raises ParameterError naming
        ``fixture_gap_m`` or ``fixture_travel_m``. This model takes none (the ball models do)."""
        raise ParameterError("fixture_gap_m", f"{self.name} takes no fixture (only the ball models: one body, "
                             "one gap, whose stops a shim can move)")

    def seated_state(self, x: FloatArray, gap_m: float) -> FloatArray:
        """``x`` with the body at rest on a fixture's shim at ``gap_m`` (coil states unchanged)."""
        raise ParameterError("fixture_gap_m", f"{self.name} takes no fixture")

    def fixture_event(self, params: FloatArray, x_before: FloatArray, x_after: FloatArray) -> tuple[PlantEvent, str]:
        """The event of a sample with a fixture engaged (``params`` from :meth:`fixture_parameters`)
        whose kernel step reported a stop event: FIXTURE_HELD, FIXTURE_RELEASED or NONE, and a sentence."""
        raise ParameterError("fixture_gap_m", f"{self.name} takes no fixture")

    def series_resistance_parameters(self, params: FloatArray, ohm: float) -> FloatArray:
        """``params`` with a resistor of ``ohm`` (finite, >= 0) in series with the coil: ``e = (R + r) i +
        ...``. Only a voltage-driven coil has a circuit to add it to; this model refuses ``ohm > 0``
        (ParameterError naming ``series_resistor_ohm``)."""
        if ohm == 0.0:
            return params.copy()
        if self.command_mode == "current":
            why = ("is current-driven (command_mode 'current'): its amplifier imposes the coil current, so a "
                   "series resistor does not change it; only a voltage-driven model (ball_hata) takes one")
        else:
            why = "has no series-resistor option (only ball_hata)"
        raise ParameterError("series_resistor_ohm", f"{self.name} {why}")

    def linearize(self, gap_m: float | None = None) -> LinearModel:
        """Linearisation at the equilibrium at ``gap_m``; outputs: gaps, then coil currents."""
        x_eq, u_eq = self.equilibrium(gap_m)
        # One evaluation, so the kernel's own Python source (identical results, tested): a command
        # that needs nothing compiled is spared the 0.5-0.7 s of a process's first compiled call.
        a, b, e = interpreted(type(self)._jac)(0.0, x_eq, u_eq, 0.0, self._flat)
        gap_rows = np.eye(self.n_channels, self.n_states)
        c = np.vstack([gap_rows, self.current_matrix])
        return LinearModel(
            A=a, B=b, C=c, D=np.zeros((c.shape[0], self.n_inputs)), E=e,
            x_eq=x_eq, u_eq=u_eq, y_eq=c @ x_eq,
            state_names=self.state_names, input_names=self.input_names,
            output_names=self.output_names, disturbance_names=("external_force_n",),
            command_mode=self.command_mode, state_kinds=self.state_kinds, output_kinds=self.output_kinds,
            command_min=np.full(self.n_inputs, self._flat[kn.P_CMD_MIN]),
            command_max=np.full(self.n_inputs, self._flat[kn.P_CMD_MAX]),
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(source={self.source!r})"
