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

What an identification needs of the rig (Hata 1998 ch. 5), each a change of the kernels' flat
parameter vector (:attr:`PlantSimulator.params`), so the kernels' own equations do the physics:

- a **fixture** (:meth:`PlantSimulator.set_fixture`, ball models): the body held against a shim at a
  known gap, free to fall a set travel onto a floor; its stop events become FIXTURE_HELD /
  FIXTURE_RELEASED, and none of them is a fault;
- a **series resistor** (:meth:`PlantSimulator.set_series_resistance`, voltage-driven ball_hata):
  ``e = (R + r) i + L di/dt``;
- **measurement noise** (:class:`MeasurementNoise`, given at construction): seeded Gaussian noise on
  the gap ahead of the ADC and on the published coil current, a function of the seed and the sample
  index only (a re-sent sample shows the same noise; the same seed gives the same samples to the bit).
  Without it, :meth:`PlantSimulator.sample` is exactly the noise-free method: no work per sample.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from maglev_plant.errors import ModelDimensionError, ParameterError
from maglev_plant.finite import all_finite
from maglev_plant.models import PlantModel
from maglev_plant.models import kernels as kn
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


#: Travel of a fixture (m) when none is given: the body may fall 1 mm below the shim onto the floor.
DEFAULT_FIXTURE_TRAVEL_M = 1.0e-3
#: Measurement noise is drawn per block of this many samples, from a generator seeded by (seed, block).
NOISE_BLOCK_SAMPLES = 4096


@dataclass(frozen=True)
class Fixture:
    """An engaged fixture: the shim at ``gap_m`` (m), the floor ``travel_m`` (m) below it."""

    gap_m: float
    travel_m: float


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian measurement noise, rms values in SI, reproducible from ``seed``.

    ``gap_m`` is added to each true gap ahead of the sensor range and the ADC (so the reading is
    quantised with its noise), ``current_a`` to each published coil current; the truth state is
    untouched. The noise of sample ``k`` depends on ``seed`` and ``k`` only. Zero rms is no noise.

    Raises
    ------
    ParameterError
        ``gap_m`` or ``current_a`` not finite or negative; ``seed`` not an integer in ``[0, 2^63)``.
    """

    gap_m: float = 0.0
    current_a: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("gap_m", "current_a"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, f"must be a finite rms >= 0, not {value!r}")
            object.__setattr__(self, name, float(value))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or not 0 <= self.seed < 2**63:
            raise ParameterError("seed", f"must be an integer in [0, 2^63), not {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))

    @property
    def active(self) -> bool:
        """Whether any rms is non-zero."""
        return self.gap_m > 0.0 or self.current_a > 0.0


class _NoiseDraws:
    """Standard normal draws scaled by the rms values, ``(2 n_channels,)`` per sample (gaps, then
    currents), in blocks of :data:`NOISE_BLOCK_SAMPLES` from ``default_rng((seed, block))``."""

    def __init__(self, noise: MeasurementNoise, n_channels: int) -> None:
        self.seed = noise.seed
        self.scale = np.repeat([noise.gap_m, noise.current_a], n_channels)
        self.block = -1
        self.draws = np.empty((0, self.scale.size))

    def at(self, index: int) -> FloatArray:
        block, row = divmod(index, NOISE_BLOCK_SAMPLES)
        if block != self.block:
            rng = np.random.default_rng((self.seed, block))
            self.draws = rng.standard_normal((NOISE_BLOCK_SAMPLES, self.scale.size)) * self.scale
            self.block = block
        return self.draws[row]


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
    noise : MeasurementNoise, optional
        Seeded sensor noise on what :meth:`sample` shows (None or zero rms: none).

    Attributes
    ----------
    sample : () -> Sample
        The sensor view of the current state (no state change): the measured gaps after the sensor
        range and the ADC, the coil currents, the truth state; with noise, that sample's noise added to
        the gaps ahead of the ADC and to the currents. (An attribute bound at construction to the
        noise-free or the noisy method, so a simulator without noise does no work for it.)
    """

    sample: Callable[[], Sample]
    x: FloatArray  # the truth state (n,)
    index: int  # the current sample

    def __init__(self, model: PlantModel, rate_hz: float, initial_gap_offset_m: float = 0.0,
                 start: str = "setpoint", noise: MeasurementNoise | None = None) -> None:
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
        self._model_params = self._kernels.params.copy()  # the model's own; fixture and resistor change a copy
        self._fixture: Fixture | None = None
        self._series_resistance_ohm = 0.0
        self._noise = noise if noise is not None else MeasurementNoise()
        self.sample = self._noise_free_sample
        if self._noise.active:
            self._noise_draws = _NoiseDraws(self._noise, model.n_channels)
            self._install(self._kernels.params)
            self.sample = self._noisy_sample
        self.reset()

    # -- fixture and series resistor: the kernels' parameter vector, changed between samples ----
    @property
    def params(self) -> FloatArray:
        """Copy of the flat parameter vector the kernels integrate with now: the model's, with the
        fixture's stops and the series resistor applied (for a compiled loop of the same plant)."""
        return self._kernels.params.copy()

    @property
    def noise(self) -> MeasurementNoise:
        """The measurement noise (fixed at construction)."""
        return self._noise

    @property
    def fixture(self) -> Fixture | None:
        """The engaged fixture, or None."""
        return self._fixture

    @property
    def series_resistance_ohm(self) -> float:
        """The resistor in series with the coil, ohm (0: none)."""
        return self._series_resistance_ohm

    def _install(self, params: FloatArray) -> None:
        self._kernels = replace(self._kernels, params=params)
        if self._noise.active:  # the noisy reading quantises by hand: the sensor's range without its ADC
            raw = params.copy()
            raw[kn.P_ADC_BITS] = 0.0
            self._raw_sense_params = raw

    def _params_with(self, fixture: Fixture | None, ohm: float) -> FloatArray:
        """The kernels' vector for ``fixture`` and ``ohm`` (the model's checks raise ParameterError)."""
        params = self._model_params
        if fixture is not None:
            params = self.model.fixture_parameters(params, fixture.gap_m, fixture.travel_m)
        return self.model.series_resistance_parameters(params, ohm)

    def set_fixture(self, gap_m: float | None, travel_m: float = DEFAULT_FIXTURE_TRAVEL_M) -> None:
        """Engage a fixture (Hata 1998 ch. 5: the body pulled against a shim of known thickness) or,
        with ``gap_m = None``, remove it. Call between samples.

        With a fixture the body's magnet-side stop is the shim at ``gap_m`` (instead of the model's
        ``contact_gap_m``) and its floor is at ``gap_m + travel_m`` (instead of ``drop_gap_m``); the
        body is seated on the shim at rest (gap ``gap_m``, velocity 0, coil states unchanged). It stays
        there while the magnetic force exceeds its weight and leaves at the drop-off current, where
        ``k I^2 / (gap_m + x0)^2 = M g``. ``travel_m = 0`` clamps it at ``gap_m`` (Hata's coil sine
        test): it never moves and no event is reported. While a fixture is engaged, :meth:`advance`
        reports FIXTURE_HELD (the body came against the shim) and FIXTURE_RELEASED (it left it)
        instead of the stop events, and nothing else: landing on the floor is no event.
        Removing it puts the model's stops back and leaves the body where it is.

        Raises
        ------
        ParameterError
            ``fixture_gap_m`` / ``fixture_travel_m`` out of range (see
            :meth:`~maglev_plant.models.ball.BallModel.fixture_parameters`), or a model that takes no
            fixture (the plate); nothing is changed then.
        """
        if gap_m is None:
            self._install(self._params_with(None, self._series_resistance_ohm))
            self._fixture = None
            return
        fixture = Fixture(float(gap_m), float(travel_m))
        params = self._params_with(fixture, self._series_resistance_ohm)
        x = self.model.seated_state(self.x, fixture.gap_m)
        self._install(params)
        self._fixture = fixture
        self.x = x

    def set_series_resistance(self, ohm: float) -> None:
        """Put a resistor of ``ohm`` in series with the coil (Hata's sine test, eq. 5.3: r = 1.30 ohm):
        ``e = (R + r) i + L di/dt``, ``R_f + r`` in ball_hata's coil models A, B and eddy. 0: none.
        Call between samples; the state is unchanged.

        Raises
        ------
        ParameterError
            ``series_resistor_ohm`` not finite or negative, or ``> 0`` on a current-driven model (whose
            amplifier imposes the current) or one without the option; nothing is changed then.
        """
        value = float(ohm)
        if not (math.isfinite(value) and value >= 0.0):
            raise ParameterError("series_resistor_ohm", f"must be a finite resistance >= 0 ohm, not {ohm!r}")
        self._install(self._params_with(self._fixture, value))
        self._series_resistance_ohm = value

    @property
    def n_commands(self) -> int:
        return int(self.command_eq.shape[0])

    def reset(self) -> None:
        """Back to the initial state at sample 0 (a fixture and a series resistor stay as they are)."""
        self.x = self._x0.copy()
        self.index = 0

    def _noise_free_sample(self) -> Sample:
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

    def _noisy_sample(self) -> Sample:
        """:meth:`_noise_free_sample` with this sample's noise: on each gap ahead of the sensor's range
        and ADC (``kernels.quantise``), on each coil current. ``in_range`` is the true gap's."""
        s = self._noise_free_sample()
        n = s.gap_measured_m.shape[0]
        noise = self._noise_draws.at(self.index)
        if self._noise.gap_m > 0.0:
            p = self._kernels.params
            raw, _ = self._kernels.sense(self.x, self._raw_sense_params)  # in range, not quantised
            lo, hi, bits, span = p[kn.P_SENSOR_MIN], p[kn.P_SENSOR_MAX], p[kn.P_ADC_BITS], p[kn.P_ADC_SPAN]
            s.gap_measured_m = np.array([kn.quantise(min(max(raw[c] + noise[c], lo), hi), bits, span)[0]
                                         for c in range(n)])
        if self._noise.current_a > 0.0:
            s.current_a = s.current_a + noise[n:]
        return s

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
            if self._fixture is None:
                event = PlantEventKind(code)
                detail = self.model.describe_event(event, x_before, x_next)
            else:  # the stops are the fixture's: held or released, never a fault
                event, detail = self.model.fixture_event(k.params, x_before, x_next)
        else:
            event, detail = _NO_EVENT, ""
        self.x = x_next
        self.index += 1
        return AdvanceResult(applied, saturated, event, detail)
