"""``ball_inoue``: the current-commanded 1-DOF attractive maglev of Inoue, Ishida, Ikeda (2004).

State ``x = [gap_m, velocity_m_s, coil_current_a]`` (absolute; the gap grows downward),
command ``Ic`` (A, coil current command), disturbance ``f`` (N, voice-coil force, positive
opens the gap)::

    m X'' = m g - km I^2 / (X + delta)^2 + f          (eq. 2, 5)
    I'    = (Ic - I) / alpha                          (eq. 6: Ic = I + alpha I')

Integration accuracy (``step``: RK4, ``max_substep_s`` = 0.125 ms in the shipped sets, i.e.
8 substeps at 1 kHz), measured against ``solve_ivp`` (DOP853, rtol = atol = 1e-13) over one
1 ms sample from states within +-2 mm, +-0.3 m/s, +-1 A of the set point with Ic held at
I0, 0 A or 10 A: gap error <= 1.5e-12 m (theory set) / 5.7e-12 m (experiment set), velocity
<= 3.3e-9 m/s, current <= 1.1e-10 A; the bound 1e-10 m is asserted in
``tests/maglev_plant/test_plant_integrator.py``. It does not hold everywhere: 1 mm from the
magnet face at 9.9 A (force ~ 100 m g) the gap error is 1.2e-9 m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from maglev_plant.errors import ParameterError
from maglev_plant.models import kernels as kn
from maglev_plant.models.ball import BallModel, BallParameters
from maglev_plant.models.base import FloatArray, ParameterSet
from maglev_plant.models.registry import register_model
from maglev_plant.params import quantity

__all__ = ["BallInoue", "InoueParameters", "jac", "rhs", "rhs_into", "step"]

P_CURRENT_LAG = kn.N_COMMON  # s, alpha of eq. (6)


@dataclass(frozen=True)
class InoueParameters(BallParameters):
    """Parameters of ``ball_inoue`` (SI). ``force_constant_n_m2_a2`` is km, ``gap_offset_m``
    is delta of eq. (2); the command is the coil current command Ic."""

    command_min_a: float = quantity("A", "finite", doc="lower limit of the current command Ic")
    command_max_a: float = quantity("A", "finite", doc="upper limit of the current command Ic")
    dac_span_a: float = quantity("A", doc="DAC full scale referred to Ic (bipolar, zero-centred)")
    current_lag_s: float = quantity("s", doc="alpha of eq. (6), Ic = I + alpha dI/dt")

    _COMMAND_FIELDS: ClassVar[tuple[str, str, str]] = ("command_min_a", "command_max_a", "dac_span_a")
    _SPECIFIC_FIELDS: ClassVar[tuple[str, ...]] = ("current_lag_s",)

    def _check_relations(self) -> None:
        super()._check_relations()
        i0 = self.equilibrium_current_a(self.setpoint_gap_m)
        if not self.command_min_a < i0 < self.command_max_a:
            raise ParameterError(
                "command_max_a",
                f"equilibrium current {i0:.4g} A at setpoint_gap_m must lie inside "
                f"(command_min_a, command_max_a) = ({self.command_min_a}, {self.command_max_a})",
            )


@njit(cache=True)
def rhs_into(out: np.ndarray, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray) -> None:
    """Write ``dx/dt`` (3,) into ``out``; ``command = [Ic]`` (A), ``force_n`` (N)."""
    force = kn.magnet_force(x[0], x[2], params)[0]
    mass = params[kn.P_MASS]
    out[0] = x[1]
    out[1] = params[kn.P_GRAVITY] + (force_n - force) / mass
    out[2] = (command[0] - x[2]) / params[P_CURRENT_LAG]


@njit(cache=True)
def rhs(t: float, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray) -> np.ndarray:
    """``dx/dt`` (3,); ``t`` (s) is unused (autonomous model)."""
    out = np.empty(3)
    rhs_into(out, x, command, force_n, params)
    return out


@njit(cache=True)
def jac(
    t: float, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Analytic ``(A (3, 3), B (3, 1), E (3, 1))`` of :func:`rhs`."""
    _, dforce_dgap, dforce_di = kn.magnet_force(x[0], x[2], params)
    mass = params[kn.P_MASS]
    lag = params[P_CURRENT_LAG]
    a = np.zeros((3, 3))
    b = np.zeros((3, 1))
    e = np.zeros((3, 1))
    a[0, 1] = 1.0
    a[1, 0] = -dforce_dgap / mass
    a[1, 2] = -dforce_di / mass
    a[2, 2] = -1.0 / lag
    b[2, 0] = 1.0 / lag
    e[1, 0] = 1.0 / mass
    return a, b, e


_step = kn.make_step(rhs_into)


@njit(cache=True)
def step(
    x: np.ndarray, applied: np.ndarray, force_n: float, dt_s: float, params: np.ndarray
) -> tuple[np.ndarray, int]:
    """One sample of ``dt_s`` with ``applied = [Ic]`` held: ``(x_next (3,), event_code)``."""
    return _step(x, applied, force_n, dt_s, params)


@register_model
class BallInoue(BallModel):
    """Inoue et al. (2004) ball: current command, first-order current lag."""

    name: ClassVar[str] = "ball_inoue"
    command_mode: ClassVar[str] = "current"
    input_names: ClassVar[tuple[str, ...]] = ("coil_current_command_a",)
    params_type: ClassVar[type[ParameterSet]] = InoueParameters
    default_parameter_set: ClassVar[str] = "inoue2004_theory"
    _rhs = rhs
    _jac = jac
    _step = step
    params: InoueParameters

    @property
    def state_names(self) -> tuple[str, ...]:
        return ("gap_m", "velocity_m_s", "coil_current_a")

    @property
    def state_kinds(self) -> tuple[str, ...]:
        return ("position", "velocity", "current")

    @property
    def current_matrix(self) -> FloatArray:
        return np.array([[0.0, 0.0, 1.0]])

    def equilibrium(self, gap_m: float | None = None) -> tuple[FloatArray, FloatArray]:
        """``([X0, 0, I0], [I0])`` with ``I0 = (X0 + delta) sqrt(m g / km)`` (eq. 3)."""
        gap = self._gap(gap_m)
        i0 = self.params.equilibrium_current_a(gap)
        self._check_limit("current command", i0, self.params.command_min_a, self.params.command_max_a, "A")
        return np.array([gap, 0.0, i0]), np.array([i0])
