"""``ball_hata``: the voltage-driven steel ball of Hata (1998), coil models A, B and eddy.

The equations are in :mod:`maglev_plant.models.hata_kernels`. Model A linearised at
X = 5.00 mm gives ``Gnom(s) = -28.9 / ((s + 77.8)(s - 77.8)(s + 28.8))`` (eq. 5.6),
``Kx = 2 k I^2 / (X + x0)^3`` = 6.27e3 N/m and ``Ki = 2 k I / (X + x0)^2`` = 25.7 N/A
(Table 5.1.1), each within 1 %.

Integration accuracy (``step``: RK4, ``max_substep_s`` = 20 us in ``hata1998``), measured
against ``solve_ivp`` (DOP853, rtol = atol = 1e-13) over one sample of 0.1 ms and of 1 ms from
states within +-1.5 mm, +-0.3 m/s, +-0.5 A of the set point (eddy currents 0.05 A) with e held
at R I0 or +-50 V: gap error <= 2.3e-14 m (A), 1.3e-14 m (B), 2.3e-12 m (eddy); near the
contact stop at 3.96 A <= 2.5e-12 m. The eddy ladder's fast mode (-11973 rad/s) limits the
eddy-current error to 8.5e-7 A. The bound 1e-10 m is asserted in
``tests/maglev_plant/test_plant_integrator.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from maglev_plant.errors import ParameterError
from maglev_plant.models import hata_kernels as hk
from maglev_plant.models.ball import BallModel, BallParameters
from maglev_plant.models.base import FloatArray, ParameterSet
from maglev_plant.models.registry import register_model
from maglev_plant.params import choice, quantity

__all__ = ["BallHata", "HataParameters"]


@dataclass(frozen=True)
class HataParameters(BallParameters):
    """Parameters of ``ball_hata`` (SI). ``force_constant_n_m2_a2`` is k, ``gap_offset_m``
    is x0 of eq. (3.4) (negative); the command is the coil voltage e."""

    command_min_v: float = quantity("V", "finite", doc="amplifier output voltage, lower limit")
    command_max_v: float = quantity("V", "finite", doc="amplifier output voltage, upper limit")
    dac_span_v: float = quantity("V", doc="DAC full scale referred to the coil voltage")
    resistance_ohm: float = quantity("ohm", doc="coil resistance R0 (R_f of the eddy model)")
    inductance_h: float = quantity("H", doc="coil inductance L0 (A: total; B: leakage; eddy: L_f)")
    current_min_a: float = quantity("A", "finite", doc="amplifier current limit, lower")
    current_max_a: float = quantity("A", "finite", doc="amplifier current limit, upper")
    coil_model: str = choice("A", "B", "eddy", doc="coil equation, see hata_kernels")
    eddy_resistance_1_ohm: float = quantity("ohm", doc="R_ed1 of the eddy ladder (eq. 4.20)")
    eddy_inductance_1_h: float = quantity("H", doc="L_ed1 of the eddy ladder")
    eddy_resistance_2_ohm: float = quantity("ohm", doc="R_ed2 of the eddy ladder")
    eddy_inductance_2_h: float = quantity("H", doc="L_ed2 of the eddy ladder")
    eddy_force_current: str = choice("terminal", "magnetising", doc="current in the force law (eddy)")

    _COMMAND_FIELDS: ClassVar[tuple[str, str, str]] = ("command_min_v", "command_max_v", "dac_span_v")
    _SPECIFIC_FIELDS: ClassVar[tuple[str, ...]] = (
        "resistance_ohm", "inductance_h", "current_min_a", "current_max_a", "coil_model",
        "eddy_resistance_1_ohm", "eddy_inductance_1_h", "eddy_resistance_2_ohm", "eddy_inductance_2_h",
        "eddy_force_current",
    )

    def _check_relations(self) -> None:
        super()._check_relations()
        i0 = self.equilibrium_current_a(self.setpoint_gap_m)
        if not self.current_min_a < i0 < self.current_max_a:
            raise ParameterError(
                "current_max_a",
                f"equilibrium current {i0:.4g} A at setpoint_gap_m must lie inside "
                f"(current_min_a, current_max_a) = ({self.current_min_a}, {self.current_max_a})",
            )
        e0 = self.resistance_ohm * i0
        if not self.command_min_v < e0 < self.command_max_v:
            raise ParameterError(
                "command_max_v",
                f"equilibrium voltage {e0:.4g} V must lie inside (command_min_v, command_max_v)",
            )


@register_model
class BallHata(BallModel):
    """Hata (1998) ball: coil voltage command, constant-L (A), L(X) (B) or eddy-ladder coil."""

    name: ClassVar[str] = "ball_hata"
    command_mode: ClassVar[str] = "voltage"
    input_names: ClassVar[tuple[str, ...]] = ("coil_voltage_v",)
    params_type: ClassVar[type[ParameterSet]] = HataParameters
    default_parameter_set: ClassVar[str] = "hata1998"
    _rhs = hk.rhs
    _jac = hk.jac
    _step = hk.step
    params: HataParameters

    @property
    def state_names(self) -> tuple[str, ...]:
        if self.params.coil_model == "eddy":
            return ("gap_m", "velocity_m_s", "magnetising_current_a", "eddy_current_1_a", "eddy_current_2_a")
        return ("gap_m", "velocity_m_s", "coil_current_a")

    @property
    def state_kinds(self) -> tuple[str, ...]:
        currents = 3 if self.params.coil_model == "eddy" else 1  # magnetising + two eddy loops
        return ("position", "velocity") + ("current",) * currents

    @property
    def current_matrix(self) -> FloatArray:
        if self.params.coil_model == "eddy":
            return np.array([[0.0, 0.0, 1.0, 1.0, 1.0]])
        return np.array([[0.0, 0.0, 1.0]])

    def series_resistance_parameters(self, params: FloatArray, ohm: float) -> FloatArray:
        """``params`` with ``r = ohm`` in series with the coil: ``R`` (``R_f`` of the eddy model) becomes
        ``R + r`` in every coil equation, ``e = (R + r) i + ...`` (Hata's sine test, eq. 5.3, r = 1.30 ohm)."""
        out = np.array(params, dtype=np.float64, copy=True)
        out[hk.P_RESISTANCE] += float(ohm)
        return out

    def equilibrium(self, gap_m: float | None = None) -> tuple[FloatArray, FloatArray]:
        """``x_eq`` with ``I0 = (X + x0) sqrt(M g / k)`` (eq. 3.15) and no eddy current,
        ``command_eq = [R I0]`` (eq. 3.16)."""
        p = self.params
        gap = self._gap(gap_m)
        i0 = p.equilibrium_current_a(gap)
        e0 = p.resistance_ohm * i0
        self._check_limit("current", i0, p.current_min_a, p.current_max_a, "A")
        self._check_limit("voltage", e0, p.command_min_v, p.command_max_v, "V")
        x_eq = np.zeros(self.n_states)
        x_eq[0] = gap
        x_eq[2] = i0
        return x_eq, np.array([e0])
