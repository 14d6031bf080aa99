"""``plate_hasegawa``: a thin steel plate held below 5 magnet pairs (Hasegawa et al. 2006).

The equations are in :mod:`maglev_plant.models.plate_kernels`, the modal basis in
:mod:`maglev_plant.models.plate_modes`. Channel ``c`` (0..4: ``gap_c_m``, ``coil_current_c_a``,
``coil_voltage_c_v``) is the paper's pair No. ``c + 1``; magnets ``2c`` and ``2c + 1`` of the
position lists belong to it, and sensor ``c`` sits between them. The state is
``[xi_0..xi_(n-1) (m sqrt(kg)), their rates, the 5 pair currents (A)]`` (absolute values), then,
if ``amplifier_bandwidth_hz`` > 0, the 5 amplifier output voltages (V) and, if ``sensor_filter_hz``
> 0, the 5 filtered sensor readings (m): the paper's model (eq. 4) has an ideal voltage source and
ideal sensors, so its shipped set has neither.

At the shipped ``hasegawa2006`` set (h = 0.3 mm) the equilibrium at 5 mm needs 0.507 A on
pairs 1-4 and 0.668 A on pair 5 (Table 1: 0.51 A, 0.67 A), the plate is flat (all 10 magnet
gaps 5 mm), and the linearisation has the factor-2 gains of the derivative of
``F = (Leff / 2)(I / Z)^2`` (``2F/Z``, ``2F/I``; eq. 3 prints ``F/Z``, ``F/I``).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from maglev_plant.errors import ModelArgumentError, ParameterError
from maglev_plant.linear import LinearModel
from maglev_plant.models import kernels as kn
from maglev_plant.models import plate_kernels as pk
from maglev_plant.models.base import BoolArray, FloatArray, ModelKernels, ParameterSet, PlantEvent, PlantModel
from maglev_plant.models.plate_modes import PlateModes, plate_modes
from maglev_plant.models.registry import register_model
from maglev_plant.params import count, quantity, sequence, validate_fields

__all__ = ["PlateEquilibrium", "PlateHasegawa", "PlateParameters"]

THICKNESS_RANGE_M = (0.1e-3, 0.5e-3)
#: A static balance whose largest residual (modal accelerations, m sqrt(kg)/s^2, and sensor gaps, m) is
#: below this has converged, whatever the root finder's own stopping message says.
EQUILIBRIUM_RESIDUAL_TOL = 1e-12
#: ``2 pi f max_substep_s`` allowed for an amplifier or sensor lag of ``f`` Hz (RK4's real-axis limit is 2.78)
MAX_LAG_RATE_SUBSTEP = 2.0


@dataclass(frozen=True)
class PlateParameters:
    """Parameters of ``plate_hasegawa`` (SI; positions from the plate centre, x along the
    0.8 m length, y across the 0.6 m width)."""

    gravity_m_s2: float = quantity("m/s^2", doc="gravitational acceleration")
    density_kg_m3: float = quantity("kg/m^3", doc="plate density rho (Table 1)")
    thickness_m: float = quantity("m", doc="plate thickness h, 0.1..0.5 mm")
    length_x_m: float = quantity("m", doc="plate length L_x")
    length_y_m: float = quantity("m", doc="plate width L_y")
    youngs_modulus_pa: float = quantity("Pa", doc="Young's modulus E (Table 1)")
    poisson_ratio: float = quantity("1", "nonnegative", doc="Poisson ratio nu (Table 1), < 0.5")
    internal_damping_pa_s: float = quantity("N s/m^2", "nonnegative", doc="Kelvin-Voigt C of eq. (1)")
    eddy_damping_n_s_m: float = quantity("N s/m", "nonnegative", doc="eddy-current drag on the plate at each "
                                         "magnet, opposing the local gap rate (0: none)")
    mode_x_index: tuple[int, ...] = sequence("1", "count", doc="beam index in x of each mode (0 rigid)")
    mode_y_index: tuple[int, ...] = sequence("1", "count", doc="beam index in y of each mode")
    coil_inductance_h: float = quantity("H", doc="L_z per magnet at inductance_gap_m (Table 1)")
    leakage_inductance_h: float = quantity("H", doc="L_leak per magnet (Table 1)")
    inductance_gap_m: float = quantity("m", doc="gap at which coil_inductance_h holds (Z0)")
    resistance_ohm: tuple[float, ...] = sequence("ohm", "positive", doc="R of each pair circuit (5)")
    magnet_x_m: tuple[float, ...] = sequence("m", doc="x of the 10 magnets (pair c: 2c, 2c+1)")
    magnet_y_m: tuple[float, ...] = sequence("m", doc="y of the 10 magnets")
    sensor_x_m: tuple[float, ...] = sequence("m", doc="x of the 5 gap sensors")
    sensor_y_m: tuple[float, ...] = sequence("m", doc="y of the 5 gap sensors")
    force_x_m: float = quantity("m", "finite", doc="x of the external point force")
    force_y_m: float = quantity("m", "finite", doc="y of the external point force")
    setpoint_gap_m: float = quantity("m", doc="levitation gap at the sensors (operating point)")
    contact_gap_m: float = quantity("m", doc="magnet gap at which the plate is held at the magnet")
    drop_gap_m: float = quantity("m", doc="magnet gap at which the plate rests on the catcher")
    sensor_min_m: float = quantity("m", "finite", doc="lower end of the gap sensor range")
    sensor_max_m: float = quantity("m", "finite", doc="upper end of the gap sensor range")
    adc_bits: int = count(doc="ADC resolution (0: no quantisation)")
    adc_span_m: float = quantity("m", doc="ADC full scale referred to the gap (bipolar)")
    dac_bits: int = count(doc="DAC resolution (0: no quantisation)")
    dac_span_v: float = quantity("V", doc="DAC full scale referred to the pair voltage")
    command_min_v: float = quantity("V", "finite", doc="amplifier output voltage, lower limit")
    command_max_v: float = quantity("V", "finite", doc="amplifier output voltage, upper limit")
    max_substep_s: float = quantity("s", doc="longest RK4 substep inside a sample")
    amplifier_bandwidth_hz: float = quantity("Hz", "nonnegative", doc="-3 dB bandwidth of each pair's voltage "
                                             "amplifier, a first-order lag (0: ideal, no amplifier state)")
    sensor_filter_hz: float = quantity("Hz", "nonnegative", doc="-3 dB bandwidth of each gap sensor's output "
                                       "filter, first order (0: none, no filter state)")

    def __post_init__(self) -> None:
        validate_fields(self)
        self._check_relations()

    def _check_relations(self) -> None:
        lo, hi = THICKNESS_RANGE_M
        if not lo <= self.thickness_m <= hi:
            raise ParameterError("thickness_m", f"must lie in [{lo}, {hi}] m, not {self.thickness_m}")
        if self.poisson_ratio >= 0.5:
            raise ParameterError("poisson_ratio", f"must be < 0.5, not {self.poisson_ratio}")
        if len(self.mode_x_index) != len(self.mode_y_index):
            raise ParameterError("mode_y_index", "must have as many entries as mode_x_index")
        pairs = self.index_pairs
        if len(set(pairs)) != len(pairs):
            raise ParameterError("mode_y_index", f"repeated (x, y) mode index pair in {pairs}")
        if (0, 0) not in pairs:
            raise ParameterError("mode_x_index", "the heave mode (0, 0) must be included (it carries Z0)")
        for name, size in (("resistance_ohm", 5), ("magnet_x_m", 10), ("magnet_y_m", 10),
                           ("sensor_x_m", 5), ("sensor_y_m", 5)):
            if len(getattr(self, name)) != size:
                raise ParameterError(name, f"must have {size} entries, not {len(getattr(self, name))}")
        for axis, half in (("x", 0.5 * self.length_x_m), ("y", 0.5 * self.length_y_m)):
            for name in (f"magnet_{axis}_m", f"sensor_{axis}_m", f"force_{axis}_m"):
                values = np.atleast_1d(getattr(self, name))
                if np.any(np.abs(values) > half):
                    raise ParameterError(name, f"positions must lie on the plate, |{axis}| <= {half} m")
        if not self.leakage_inductance_h < self.coil_inductance_h:
            raise ParameterError("leakage_inductance_h", "must be < coil_inductance_h")
        if not self.contact_gap_m < self.setpoint_gap_m < self.drop_gap_m:
            raise ParameterError("setpoint_gap_m", "must satisfy contact_gap_m < setpoint_gap_m < drop_gap_m")
        if not self.sensor_min_m < self.sensor_max_m:
            raise ParameterError("sensor_max_m", "must be > sensor_min_m")
        if not self.command_min_v < self.command_max_v:
            raise ParameterError("command_max_v", "must be > command_min_v")
        for name in ("amplifier_bandwidth_hz", "sensor_filter_hz"):
            # RK4 is stable for a real pole p while |p| dt <= 2.78; keep a margin on the fastest lag
            rate_dt = 2 * np.pi * getattr(self, name) * self.max_substep_s
            if rate_dt > MAX_LAG_RATE_SUBSTEP:
                limit = MAX_LAG_RATE_SUBSTEP / (2 * np.pi * self.max_substep_s)
                raise ParameterError(name, f"{getattr(self, name)} Hz is too fast for max_substep_s = "
                                     f"{self.max_substep_s} s (at most {limit:.4g} Hz; or a shorter substep)")

    @property
    def index_pairs(self) -> tuple[tuple[int, int], ...]:
        return tuple(zip(self.mode_x_index, self.mode_y_index, strict=True))

    @property
    def mass_kg(self) -> float:
        return self.density_kg_m3 * self.thickness_m * self.length_x_m * self.length_y_m

    @property
    def effective_inductance_h_m(self) -> float:
        """``Leff = (L_z - L_leak) Z0`` (H m) of ``L(Z) = Leff / Z + L_leak`` (eq. 5)."""
        return (self.coil_inductance_h - self.leakage_inductance_h) * self.inductance_gap_m

    def modes(self) -> PlateModes:
        """The modal basis of this plate (shared, read-only: computed once per geometry and material)."""
        return _shared_modes(
            tuple(self.index_pairs), self.length_x_m, self.length_y_m, self.thickness_m, self.density_kg_m3,
            self.youngs_modulus_pa, self.poisson_ratio, self.internal_damping_pa_s,
        )

    def modal_damping(self) -> FloatArray:
        """(n, n) modal damping, 1/s: the plate's Kelvin-Voigt term plus the eddy-current drag
        ``c_e dg_k/dt`` at each magnet ``k``, projected as ``c_e Phi_m^T Phi_m`` (mass-normalised modes)."""
        modes = self.modes()
        phi_m = modes.values(self.magnet_x_m, self.magnet_y_m)  # (10, n), 1/sqrt(kg)
        return modes.damping + self.eddy_damping_n_s_m * (phi_m.T @ phi_m)

    def to_array(self) -> FloatArray:
        """Flat vector: the ``kernels.P_*`` header (mass = rho h L_x L_y, force constant
        ``Leff / 2``, offset 0), then ``plate_kernels`` scalars and ``flat_layout`` arrays."""
        modes = self.modes()
        header = [
            self.gravity_m_s2, self.mass_kg, 0.5 * self.effective_inductance_h_m, 0.0,
            self.contact_gap_m, self.drop_gap_m, self.sensor_min_m, self.sensor_max_m,
            self.adc_bits, self.adc_span_m, self.command_min_v, self.command_max_v, self.dac_bits,
            self.dac_span_v, self.max_substep_s, modes.n_modes, self.leakage_inductance_h,
            2 * np.pi * self.amplifier_bandwidth_hz, 2 * np.pi * self.sensor_filter_hz,
        ]
        arrays = [
            np.repeat(np.arange(pk.N_PAIRS), 2), np.asarray(self.resistance_ohm),
            modes.values(self.magnet_x_m, self.magnet_y_m).ravel(),
            modes.values(self.sensor_x_m, self.sensor_y_m).ravel(),
            modes.values(self.force_x_m, self.force_y_m).ravel(),
            modes.gravity_load * self.gravity_m_s2, modes.stiffness.ravel(), self.modal_damping().ravel(),
        ]
        flat = np.concatenate([np.asarray(a, dtype=float) for a in (header, *arrays)])
        assert flat.size == pk.flat_layout(modes.n_modes)[-1]
        return flat


@functools.lru_cache(maxsize=32)
def _shared_modes(index_pairs: tuple[tuple[int, int], ...], length_x_m: float, length_y_m: float,
                  thickness_m: float, density_kg_m3: float, youngs_modulus_pa: float, poisson_ratio: float,
                  internal_damping_pa_s: float) -> PlateModes:
    # The quadrature costs ~40 ms; Monte-Carlo trials rebuild the plate for every coil-resistance draw.
    modes = plate_modes(
        index_pairs, length_x_m=length_x_m, length_y_m=length_y_m, thickness_m=thickness_m,
        density_kg_m3=density_kg_m3, youngs_modulus_pa=youngs_modulus_pa, poisson_ratio=poisson_ratio,
        internal_damping_pa_s=internal_damping_pa_s,
    )
    for value in vars(modes).values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return modes


@dataclass(frozen=True)
class PlateEquilibrium:
    """Static balance at sensor gap ``gap_m``: ``x`` (the state, lags at rest), ``command_v`` (5,) = R I."""

    success: bool
    message: str
    x: FloatArray
    command_v: FloatArray
    residual: float


@register_model
class PlateHasegawa(PlantModel):
    """Hasegawa (2006) thin plate: 5 pair voltages in, 5 sensor gaps and 5 currents out."""

    name: ClassVar[str] = "plate_hasegawa"
    command_mode: ClassVar[str] = "voltage"
    input_names: ClassVar[tuple[str, ...]] = tuple(f"coil_voltage_{c}_v" for c in range(pk.N_PAIRS))
    params_type: ClassVar[type[ParameterSet]] = PlateParameters
    default_parameter_set: ClassVar[str] = "hasegawa2006"
    n_channels: ClassVar[int] = pk.N_PAIRS
    _rhs = pk.rhs
    _jac = pk.jac
    _step = pk.step
    params: PlateParameters

    def __init__(self, params: PlateParameters, *, source: str = "<direct>") -> None:
        super().__init__(params, source=source)
        self.modes = params.modes()
        self.n_modes = self.modes.n_modes
        self.sensor_shapes = self.modes.values(params.sensor_x_m, params.sensor_y_m)  # (5, n)
        self.magnet_shapes = self.modes.values(params.magnet_x_m, params.magnet_y_m)  # (10, n)
        self.amplifier_start, self.filter_start, _ = (int(v) for v in pk.extra_blocks(self._flat))

    @property
    def state_names(self) -> tuple[str, ...]:
        labels = [f"{m}{n}" for m, n in self.params.index_pairs]
        pairs = range(pk.N_PAIRS)
        return (tuple(f"modal_{lab}_m_sqrt_kg" for lab in labels)
                + tuple(f"modal_rate_{lab}_m_sqrt_kg_s" for lab in labels)
                + tuple(f"coil_current_{c}_a" for c in pairs)
                + (tuple(f"amplifier_voltage_{c}_v" for c in pairs) if self.amplifier_start >= 0 else ())
                + (tuple(f"sensor_reading_{c}_m" for c in pairs) if self.filter_start >= 0 else ()))

    @property
    def state_kinds(self) -> tuple[str, ...]:
        # a filtered sensor reading is a gap (m): "position", so a rest state keeps it at the resting gap
        return (("position",) * self.n_modes + ("velocity",) * self.n_modes + ("current",) * pk.N_PAIRS
                + (("voltage",) * pk.N_PAIRS if self.amplifier_start >= 0 else ())
                + (("position",) * pk.N_PAIRS if self.filter_start >= 0 else ()))

    @property
    def current_matrix(self) -> FloatArray:
        out = np.zeros((pk.N_PAIRS, self.n_states))
        out[:, 2 * self.n_modes:2 * self.n_modes + pk.N_PAIRS] = np.eye(pk.N_PAIRS)
        return out

    def _with_lag_states(self, x: FloatArray, volts: FloatArray) -> FloatArray:
        """``x`` with the amplifier voltages set to ``volts`` (5,) and the filtered readings to the
        true sensor gaps: the lags at rest (no-op without them)."""
        if self.amplifier_start >= 0:
            x[self.amplifier_start:self.amplifier_start + pk.N_PAIRS] = volts
        if self.filter_start >= 0:
            x[self.filter_start:self.filter_start + pk.N_PAIRS] = self.sensor_shapes @ x[: self.n_modes]
        return x

    def kernels(self) -> ModelKernels:
        return ModelKernels(self._flat.copy(), pk.rhs, pk.jac, pk.step, pk.sense, kn.actuate)

    def with_thickness(self, thickness_m: float) -> PlateHasegawa:
        """The same rig with another plate thickness (m)."""
        return PlateHasegawa(dataclasses.replace(self.params, thickness_m=thickness_m), source=self.source)

    # -- gaps -----------------------------------------------------------------------------------
    def gaps_m(self, x: ArrayLike) -> FloatArray:
        """True gaps (5,) at the sensors, m."""
        return self.sensor_shapes @ self._state(x)[: self.n_modes]

    def displaced_state(self, x: ArrayLike, gap_offset_m: float | ArrayLike) -> FloatArray:
        """``x`` with the 5 sensor gaps moved by ``gap_offset_m`` (m, scalar or (5,)): the least-norm
        change of the modal coordinates (a pure heave shift for one value), rates and currents kept."""
        out = self._state(x).copy()
        offset = np.broadcast_to(np.asarray(gap_offset_m, dtype=float), (self.n_channels,))
        if not np.all(np.isfinite(offset)):
            raise ModelArgumentError("gap_offset_m", f"must be finite, not {gap_offset_m!r}")
        out[: self.n_modes] += np.linalg.lstsq(self.sensor_shapes, offset, rcond=None)[0]
        if self.filter_start >= 0:  # the filtered readings move with the gaps (the filter at rest)
            out[self.filter_start:self.filter_start + pk.N_PAIRS] += offset
        return out

    def magnet_gaps_m(self, x: ArrayLike) -> FloatArray:
        """True local gaps (10,) at the magnets, m."""
        return self.magnet_shapes @ self._state(x)[: self.n_modes]

    def sense(self, x: ArrayLike) -> tuple[FloatArray, BoolArray]:
        return pk.sense(self._state(x), self._flat)

    # -- operating point ------------------------------------------------------------------------
    def solve_equilibrium(self, gap_m: float | None = None) -> PlateEquilibrium:
        """Modal coordinates and pair currents with all 5 sensor gaps at ``gap_m`` (default
        ``setpoint_gap_m``) and the plate at rest: ``Q g - K xi - Phi_m^T F(xi, i) = 0``,
        ``Phi_s xi = gap``; Powell's hybrid method with the analytic Jacobian."""
        p = self.params
        gap = p.setpoint_gap_m if gap_m is None else self._scalar(gap_m, "gap_m")
        if not p.contact_gap_m < gap < p.drop_gap_m:
            raise ModelArgumentError("gap_m", f"{gap} m is outside (contact_gap_m, drop_gap_m)")
        n = self.n_modes
        xi0 = np.linalg.lstsq(self.sensor_shapes, np.full(pk.N_PAIRS, gap), rcond=None)[0]
        i0 = np.full(pk.N_PAIRS, gap * np.sqrt(p.mass_kg * p.gravity_m_s2 / (5 * p.effective_inductance_h_m)))
        volts = np.zeros(pk.N_PAIRS)
        target = np.full(pk.N_PAIRS, gap)

        lags = np.zeros(self.n_states - 2 * n - pk.N_PAIRS)

        def state(z: FloatArray) -> FloatArray:
            return np.concatenate([z[:n], np.zeros(n), z[n:], lags])

        def residual(z: FloatArray) -> FloatArray:
            dx = pk.rhs(0.0, state(z), volts, 0.0, self._flat)
            return np.concatenate([dx[n:2 * n], self.sensor_shapes @ z[:n] - target])

        def jacobian(z: FloatArray) -> FloatArray:
            a = pk.jac(0.0, state(z), volts, 0.0, self._flat)[0]
            top = np.hstack([a[n:2 * n, :n], a[n:2 * n, 2 * n:2 * n + pk.N_PAIRS]])
            return np.vstack([top, np.hstack([self.sensor_shapes, np.zeros((pk.N_PAIRS, pk.N_PAIRS))])])

        from scipy.optimize import root  # here: 0.8 s of imports that only a plate's equilibrium needs

        start = np.concatenate([xi0, i0])
        sol = root(residual, start, jac=jacobian, method="hybr", options={"xtol": 1e-14})
        if not sol.success and float(np.max(np.abs(residual(sol.x)))) > EQUILIBRIUM_RESIDUAL_TOL:
            # Many modes (a rig set): Powell's dogleg can stall where the bending under the magnets is
            # strong; Levenberg-Marquardt from the same start finds the balance.
            sol = root(residual, start, jac=jacobian, method="lm", options={"xtol": 1e-15, "ftol": 1e-15})
        command = np.asarray(self.params.resistance_ohm) * sol.x[n:]
        x_eq = self._with_lag_states(state(sol.x), command)
        res = float(np.max(np.abs(residual(sol.x))))
        # (with many modes hybr can stop on "xtol too small" at a residual of 1e-15: converged all the same)
        ok = (bool(sol.success) or res <= EQUILIBRIUM_RESIDUAL_TOL) and bool(np.all(sol.x[n:] > 0.0))
        return PlateEquilibrium(ok, str(sol.message), x_eq, command, res)

    def equilibrium(self, gap_m: float | None = None) -> tuple[FloatArray, FloatArray]:
        """``(x_eq (2n+5,), command_eq (5,))`` at sensor gap ``gap_m``; raises
        ModelArgumentError if no balance is found or it breaks a stop or a voltage limit."""
        eq = self.solve_equilibrium(gap_m)
        p = self.params
        if not eq.success:
            raise ModelArgumentError("gap_m", f"no static balance found: {eq.message}")
        gaps = self.magnet_gaps_m(eq.x)
        if gaps.min() <= p.contact_gap_m or gaps.max() >= p.drop_gap_m:
            raise ModelArgumentError("gap_m", f"equilibrium magnet gaps {gaps} reach a stop")
        if np.any(eq.command_v < p.command_min_v) or np.any(eq.command_v > p.command_max_v):
            raise ModelArgumentError("gap_m", f"equilibrium voltages {eq.command_v} V outside the limits")
        return eq.x, eq.command_v

    # -- linear models --------------------------------------------------------------------------
    def _linear(self, gap_m: float | None, c: FloatArray, outputs: tuple[str, ...],
                output_kinds: tuple[str, ...]) -> LinearModel:
        x_eq, u_eq = self.equilibrium(gap_m)
        a, b, e = self.jacobian(0.0, x_eq, u_eq, 0.0)
        return LinearModel(
            A=a, B=b, C=c, D=np.zeros((c.shape[0], self.n_inputs)), E=e, x_eq=x_eq, u_eq=u_eq, y_eq=c @ x_eq,
            state_names=self.state_names, input_names=self.input_names, output_names=outputs,
            disturbance_names=("external_force_n",), command_mode=self.command_mode,
            state_kinds=self.state_kinds, output_kinds=output_kinds,
            command_min=np.full(self.n_inputs, self.params.command_min_v),
            command_max=np.full(self.n_inputs, self.params.command_max_v),
        )

    def linearize(self, gap_m: float | None = None) -> LinearModel:
        """Jacobian at the equilibrium; outputs: the 5 sensor gaps (m; the filtered readings with a
        sensor filter), then the 5 currents (A)."""
        c = np.zeros((2 * pk.N_PAIRS, self.n_states))
        if self.filter_start >= 0:
            c[: pk.N_PAIRS, self.filter_start:self.filter_start + pk.N_PAIRS] = np.eye(pk.N_PAIRS)
        else:
            c[: pk.N_PAIRS, : self.n_modes] = self.sensor_shapes
        c[pk.N_PAIRS:] = self.current_matrix
        return self._linear(gap_m, c, self.output_names, self.output_kinds)

    def modal_design_model(self, gap_m: float | None = None) -> LinearModel:
        """The 15-state design model of eqs. (7)-(8): states ``[xi, xi', i]``, inputs the pair
        voltages, outputs the modal coordinates ``y = Phi_s^-1 gaps = xi`` (needs 5 modes, the
        sensor matrix invertible). For another thickness: ``with_thickness(h).modal_design_model()``."""
        if self.n_modes != pk.N_PAIRS or abs(np.linalg.det(self.sensor_shapes)) < 1e-12:
            message = "the modal design model needs 5 modes observable by the 5 sensors"
            raise ModelArgumentError("mode_x_index", message)
        if self.n_states != 2 * self.n_modes + pk.N_PAIRS:
            field = "amplifier_bandwidth_hz" if self.amplifier_start >= 0 else "sensor_filter_hz"
            raise ModelArgumentError(field, "the modal design model has an ideal amplifier and ideal sensors "
                                     "(eqs. 4, 8): amplifier_bandwidth_hz and sensor_filter_hz must be 0")
        c = np.eye(self.n_modes, self.n_states)
        return self._linear(gap_m, c, self.state_names[: self.n_modes], self.state_kinds[: self.n_modes])

    def describe_event(self, event: PlantEvent, x_before: FloatArray, x_after: FloatArray) -> str:
        p = self._flat
        gaps = pk.magnet_gaps(x_after, p)
        if event is PlantEvent.CONTACT:
            hit = np.flatnonzero(gaps <= p[kn.P_CONTACT] + pk.STOP_TOLERANCE_M)
            return (f"magnet(s) {hit.tolist()} reached the contact gap {p[kn.P_CONTACT] * 1e3:.3f} mm: "
                    "plate held at the magnet")
        if event is PlantEvent.DROP:
            hit = np.flatnonzero(gaps >= p[kn.P_DROP] - pk.STOP_TOLERANCE_M)
            return (f"magnet gap(s) {hit.tolist()} reached the drop gap {p[kn.P_DROP] * 1e3:.3f} mm: "
                    "plate resting on the catcher")
        if event is PlantEvent.RECOVERED:
            left = "magnet" if pk.plate_status(x_before, p) == kn.STATUS_CONTACT else "catcher"
            return f"plate left the {left}: magnet gaps {gaps.min() * 1e3:.3f}..{gaps.max() * 1e3:.3f} mm"
        return ""
