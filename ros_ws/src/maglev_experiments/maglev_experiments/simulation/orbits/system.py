"""The forced system every analysis of this package works on.

:class:`ForcedSystem` is a forced flow (a vector field ``dz/dt = field(t, z, f0 cos(2 pi freq t), p)``,
see :meth:`ForcedSystem.continuous`, or a sampled-data loop, see :mod:`.sampled`) given by its compiled
:class:`~.integrate.FlowKernels`, its parameter vector ``p``, the
index and reference value of the observed state (the amplitude is ``max |z[obs] - obs_ref|`` over an
orbit) and named parameters that can be continued: ``f0_n`` (the forcing amplitude, analytic
sensitivity) and any name in ``param_setters`` (a callable ``value -> p``; finite-difference sensitivity).
The maglev closed loop is built by :mod:`.maglev`; the analytic fixtures of the tests build theirs directly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from maglev_experiments.simulation.orbits.errors import OptionError, SystemDefinitionError, UnknownNameError
from maglev_experiments.simulation.orbits.flow import FlowKernels
from maglev_experiments.simulation.orbits.integrate import RK4_REAL_STABILITY, flow_kernels

FloatArray = NDArray[np.float64]
ParamSetter = Callable[[float], FloatArray]
FORCE_AMPLITUDE = "f0_n"
FREQUENCY = "freq_hz"
STEP_MULTIPLE = 16  # steps per period are a multiple of this, so 1, 2, 4, 8, 16 segments share one grid
STEP_SAFETY = 0.5  # fraction of the RK4 real-axis stability limit used by the automatic step bound


def stable_step_s(jacobian: FloatArray) -> float:
    """Largest RK4 step (s) with ``h |lambda| <= 0.5 * 2.785`` for every eigenvalue of ``jacobian`` (n, n)."""
    rho = float(np.max(np.abs(np.linalg.eigvals(np.asarray(jacobian, dtype=float)))))
    return math.inf if rho == 0.0 else STEP_SAFETY * RK4_REAL_STABILITY / rho


def forced_response_scale(a_cl: FloatArray, e: FloatArray, f0_n: float) -> FloatArray:
    """Per-state size of the linear forced response ``max_w |(jw - A)^-1 e f0|`` over the loop's modes."""
    lam = np.abs(np.linalg.eigvals(a_cl))
    omegas = np.geomspace(max(lam.min(), 1.0) * 0.5, min(lam.max(), 1e4) * 2.0, 64)
    n = a_cl.shape[0]
    resp = np.array([np.abs(np.linalg.solve(1j * w * np.eye(n) - a_cl, e)) for w in omegas]) * f0_n
    scale = resp.max(axis=0)
    return np.maximum(scale, 1e-9 * scale.max())


@dataclass(frozen=True)
class ForcedSystem:
    """A harmonically forced system ``z' = field(t, z, f0 cos(w t), p)``.

    Parameters
    ----------
    name : str
        Label used in reports.
    kernels : FlowKernels
        Compiled flows (:func:`~.integrate.flow_kernels` of a vector field, or :mod:`.sampled`).
    params : ndarray (q,)
        Flat parameter vector ``p`` handed to the kernels.
    state_names : tuple of str (n,)
        Names with units, e.g. ``("gap_m", "velocity_m_s", "current_a")``.
    z_eq : ndarray (n,)
        Unforced equilibrium, the starting guess of the first orbit.
    obs_index : int
        Observed state; amplitude is ``max |z[obs_index] - obs_ref|`` over the orbit (m for a gap).
    obs_ref : float
        Reference of the observed state (e.g. the equilibrium gap ``X0`` in m).
    state_scale : ndarray (n,)
        Typical size of each state, the weights of the continuation's arclength norm.
    f0_n : float
        Forcing amplitude (N).
    steps_per_period : int
        Minimum RK4 steps per forcing period (rounded up to a multiple of 16).
    max_step_s : float
        Upper bound on the RK4 step (s), e.g. :func:`stable_step_s` of the equilibrium Jacobian.
    param_setters : mapping str -> callable
        ``value -> params`` for each continuable parameter besides ``f0_n``.
    param_values : mapping str -> float
        Current value of each name in ``param_setters``.
    sample_period_s : float
        0 for a continuous-time system; else the sample period of a sampled-data loop, whose "steps"
        are samples: ``round(T / sample_period_s)`` per forcing period of ``T`` s.
    """

    name: str
    kernels: FlowKernels
    params: FloatArray
    state_names: tuple[str, ...]
    z_eq: FloatArray
    obs_index: int
    obs_ref: float
    state_scale: FloatArray
    f0_n: float
    steps_per_period: int = 256
    max_step_s: float = math.inf
    param_setters: Mapping[str, ParamSetter] = field(default_factory=dict)
    param_values: Mapping[str, float] = field(default_factory=dict)
    sample_period_s: float = 0.0

    def __post_init__(self) -> None:
        n = len(self.state_names)
        set_ = object.__setattr__
        for name in ("params", "z_eq", "state_scale"):
            arr = np.ascontiguousarray(np.asarray(getattr(self, name), dtype=float).reshape(-1))
            if not np.all(np.isfinite(arr)):
                raise SystemDefinitionError(name, "has non-finite entries")
            set_(self, name, arr)
        if self.z_eq.shape != (n,) or self.state_scale.shape != (n,):
            raise SystemDefinitionError("z_eq", f"z_eq and state_scale need {n} entries (one per state name)")
        if np.any(self.state_scale <= 0.0):
            raise SystemDefinitionError("state_scale", "every scale must be > 0")
        if not 0 <= self.obs_index < n:
            raise SystemDefinitionError("obs_index", f"{self.obs_index} is not a state index 0..{n - 1}")
        if not (math.isfinite(self.f0_n) and self.f0_n >= 0.0):
            raise OptionError("f0_n", f"forcing amplitude must be finite and >= 0, not {self.f0_n}")
        if self.steps_per_period < 16:
            raise OptionError("steps_per_period", f"must be >= 16, not {self.steps_per_period}")
        if not self.max_step_s > 0.0:
            raise OptionError("max_step_s", f"must be > 0, not {self.max_step_s}")
        if set(self.param_setters) != set(self.param_values):
            raise SystemDefinitionError("param_values", "needs exactly one value per parameter setter")
        set_(self, "param_setters", MappingProxyType(dict(self.param_setters)))
        set_(self, "param_values", MappingProxyType({k: float(v) for k, v in self.param_values.items()}))
        if not (math.isfinite(self.sample_period_s) and self.sample_period_s >= 0.0):
            raise OptionError("sample_period_s", f"must be finite and >= 0, not {self.sample_period_s}")
        if not isinstance(self.kernels, FlowKernels):
            raise SystemDefinitionError("kernels", f"must be FlowKernels, not {type(self.kernels).__name__}")
        z1, _, _ = self.kernels.flow(self.z_eq.copy(), 0.0, 1e-3, 1, 1.0, 0.0, self.params, self.obs_index)
        if np.asarray(z1).shape != (n,):
            raise SystemDefinitionError("kernels", f"flow returns shape {np.shape(z1)}, expected ({n},)")

    @classmethod
    def continuous(
        cls,
        name: str,
        field: Callable,
        jac: Callable,
        params: FloatArray,
        *,
        method: str = "rk4",
        **kwargs: object,
    ) -> ForcedSystem:
        """A continuous-time system from njit ``field(t, z, force_n, p)`` and ``jac(t, z, force_n, p)``
        (contract in :mod:`.integrate`) integrated by ``method`` (``"rk4"`` or ``"sdirk3"``);
        ``kwargs`` are the remaining fields."""
        kernels = flow_kernels(field, jac, method)
        return cls(name=name, kernels=kernels, params=params, **kwargs)  # type: ignore[arg-type]

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names accepted by :meth:`value` and :meth:`with_value` (besides ``freq_hz``)."""
        return (FORCE_AMPLITUDE, *self.param_setters)

    def value(self, name: str) -> float:
        """Current value of the named parameter."""
        if name == FORCE_AMPLITUDE:
            return self.f0_n
        if name not in self.param_values:
            raise UnknownNameError(f"unknown parameter {name!r}; known: {', '.join(self.parameter_names)}")
        return self.param_values[name]

    def with_value(self, name: str, value: float) -> ForcedSystem:
        """Copy of the system with one named parameter changed."""
        if name == FORCE_AMPLITUDE:
            return replace(self, f0_n=float(value))
        if name not in self.param_setters:
            raise UnknownNameError(f"unknown parameter {name!r}; known: {', '.join(self.parameter_names)}")
        values = dict(self.param_values)
        values[name] = float(value)
        return replace(self, params=self.param_setters[name](float(value)), param_values=values)

    def steps_per_period_at(self, freq_hz: float) -> int:
        """RK4 steps per forcing period at ``freq_hz``: the minimum, the step bound, a multiple of 16
        (for a sampled-data loop: the samples per period, ``round(T / sample_period_s)``)."""
        if not (math.isfinite(freq_hz) and freq_hz > 0.0):
            raise OptionError("freq_hz", f"must be finite and > 0, not {freq_hz}")
        if self.sample_period_s > 0.0:
            return max(1, round(1.0 / (freq_hz * self.sample_period_s)))
        need = max(self.steps_per_period, math.ceil(1.0 / (freq_hz * self.max_step_s)))
        return STEP_MULTIPLE * math.ceil(need / STEP_MULTIPLE)

    def amplitude(self, obs_max: float, obs_min: float) -> float:
        """``max |z[obs] - obs_ref|`` from the extremes of the observed state."""
        return max(abs(obs_max - self.obs_ref), abs(obs_min - self.obs_ref))
