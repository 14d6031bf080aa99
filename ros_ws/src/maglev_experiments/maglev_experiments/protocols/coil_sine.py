"""The coil sine test (Hata 1998 5.1.3): the coil's L and R from a voltage sine through a series resistor.

Hata holds the ball at X = 5.00 mm, puts r = 1.30 ohm in series with the coil and drives the
amplifier with a 2.00 V sine centred on the operating current I = 0.789 A, at 1-300 Hz; the gain
``A`` and phase ``phi`` from the input voltage to the voltage across ``r`` give
``L = r sin(phi) / (w A)`` and ``R = r cos(phi) / A - r`` (eq. 5.3). Here the body is clamped by the
plant's fixture (``fixture_gap_m``, ``fixture_travel_m = 0``), the resistor is the plant's
``series_resistor_ohm``, and the current the voltage across ``r`` stands for is on ``coil_current``.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

from maglev_experiments.protocols.base import (
    MAX_GAP_M,
    Excitation,
    ParameterChange,
    Protocol,
    ProtocolError,
    piecewise_average,
    require_finite,
    require_whole,
)
from maglev_experiments.protocols.force_law import open_loop_changes
from maglev_experiments.protocols.harmonic import cos_integral

#: Hata's series resistor, ohm (5.1.3).
HATA_SERIES_RESISTOR_OHM = 1.30
#: Hata's operating current, A (Table 5.1.1), and the coil's nominal resistance, ohm (Table 5.1.5).
HATA_CURRENT_A = 0.789
HATA_RESISTANCE_OHM = 24.8


class SineSegment(NamedTuple):
    """The measured part of one frequency: whole periods of ``frequency_hz`` on ``[start_s, end_s)``
    (protocol time; the sine is at phase 0, rising, at ``start_s``)."""

    start_s: float
    end_s: float
    frequency_hz: float


@dataclass(frozen=True)
class CoilSineProtocol(Protocol):
    """Coil voltage ``bias_voltage_v + amplitude_v sin(w (t - t_i))`` at each of ``frequencies_hz``.

    At ``t = 0`` the plant clamps the body at ``gap_m`` (``fixture_gap_m`` then
    ``fixture_travel_m = 0``) and puts ``series_resistor_ohm`` in the coil circuit, and the controller
    switches to the ``open_loop`` law (command 0), so the actuator offset this protocol sends is the
    whole coil voltage (the first sample's command is still the running law's: it went out before the
    run). The run leaves the controller in ``open_loop``, the body clamped and the resistor in: set
    them back before levitating again.

    Frequency ``i`` runs from ``t_i`` (phase 0, so the voltage is continuous from one frequency to
    the next) for ``ceil(settle_s f)`` settling periods, then its measured periods
    (``max(cycles, ceil(min_measure_s f))``, :meth:`segments`). Each sample holds the exact average
    of the sine over it (as ``harmonic`` does). Every frequency must lie below the run's Nyquist
    rate (:meth:`check_rate`, at the run's start).

    The defaults are Hata's: 2.00 V, r = 1.30 ohm, X = 5.00 mm, and a bias of
    ``(R + r) I = (24.8 + 1.30) x 0.789 = 20.59 V`` that centres the current on I = 0.789 A
    (24.8 ohm: Table 5.1.5's R0); his 23 frequencies over 1-300 Hz are thinned to 9.

    Parameters
    ----------
    frequencies_hz : tuple of float
        Sine frequencies, Hz (each > 0, below the rate's Nyquist frequency), in the order run.
    amplitude_v : float
        Sine amplitude, V (> 0).
    bias_voltage_v : float
        The coil voltage the sine is centred on, V (finite).
    series_resistor_ohm : float
        Resistor in series with the coil, ohm (>= 0).
    gap_m : float
        Where the body is clamped, m (in ``(0, 0.05)``).
    settle_s : float
        Settling time at each frequency before its measured periods, s (>= 0; rounded up to whole
        periods): the coil's transient decays with ``L / (R + r)`` (33 ms on ``ball_hata``).
    cycles : int
        Measured periods per frequency (>= 1).
    min_measure_s : float
        Measured time per frequency at least, s (>= 0): low frequencies get ``cycles``, high ones more.
    """

    name: ClassVar[str] = "coil_sine"
    frequencies_hz: tuple[float, ...] = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 300.0)
    amplitude_v: float = 2.0
    bias_voltage_v: float = round((HATA_RESISTANCE_OHM + HATA_SERIES_RESISTOR_OHM) * HATA_CURRENT_A, 2)
    series_resistor_ohm: float = HATA_SERIES_RESISTOR_OHM
    gap_m: float = 5.00e-3
    settle_s: float = 0.2
    cycles: int = 5
    min_measure_s: float = 0.2

    def __post_init__(self) -> None:
        freqs = self.frequencies_hz
        if not isinstance(freqs, tuple) or not freqs:
            raise ProtocolError("frequencies_hz", f"must be a non-empty list of frequencies in Hz, got {freqs!r}")
        for i, f in enumerate(freqs):
            require_finite(f"frequencies_hz[{i}]", f, positive=True)
        require_finite("amplitude_v", self.amplitude_v, positive=True)
        require_finite("bias_voltage_v", self.bias_voltage_v)
        require_finite("series_resistor_ohm", self.series_resistor_ohm, nonnegative=True)
        require_finite("gap_m", self.gap_m, positive=True)
        if self.gap_m >= MAX_GAP_M:
            raise ProtocolError("gap_m", f"{self.gap_m!r} m is not a levitation gap (< {MAX_GAP_M} m); "
                                "gaps are in metres")
        require_finite("settle_s", self.settle_s, nonnegative=True)
        require_whole("cycles", self.cycles, minimum=1)
        require_finite("min_measure_s", self.min_measure_s, nonnegative=True)
        starts: list[float] = []
        ends: list[float] = []
        measured: list[SineSegment] = []
        t = 0.0
        for f in freqs:
            settle = math.ceil(self.settle_s * f - 1e-9)
            periods = max(self.cycles, math.ceil(self.min_measure_s * f - 1e-9))
            t_measure, t_end = t + settle / f, t + (settle + periods) / f
            starts.append(t)
            ends.append(t_end)
            measured.append(SineSegment(t_measure, t_end, float(f)))
            t = t_end
        # Derived attributes of a frozen dataclass, declared here so that they are not fields.
        self._starts: tuple[float, ...]
        self._ends: tuple[float, ...]
        self._segments: tuple[SineSegment, ...]
        object.__setattr__(self, "_starts", tuple(starts))
        object.__setattr__(self, "_ends", tuple(ends))
        object.__setattr__(self, "_segments", tuple(measured))

    @property
    def total_duration_s(self) -> float:
        return self._ends[-1]

    def check_rate(self, rate_hz: float) -> None:
        nyquist = 0.5 * rate_hz
        for i, f in enumerate(self.frequencies_hz):
            if f >= nyquist:
                raise ProtocolError(f"frequencies_hz[{i}]", f"{f!r} Hz is not below the Nyquist frequency "
                                    f"{nyquist:g} Hz of the run's {rate_hz:g} Hz sample rate")

    def segments(self) -> tuple[SineSegment, ...]:
        """``(start_s, end_s, frequency_hz)``: the measured whole periods of each frequency, in the order run."""
        return self._segments

    def frequency_starts_s(self) -> tuple[float, ...]:
        """When each frequency begins (its settling periods first), s."""
        return self._starts

    def forcing_frequency_hz(self, time_s: float) -> float:
        i = bisect_right(self._starts, time_s) - 1
        return self.frequencies_hz[i] if 0 <= i and time_s < self._ends[-1] else 0.0

    def voltage_v(self, time_s: float) -> float:
        """The scheduled coil voltage at ``time_s``, V (for reference; the loop uses ``excitation``)."""
        for t0, t1, f in zip(self._starts, self._ends, self.frequencies_hz, strict=True):
            if t0 <= time_s < t1:
                return self.bias_voltage_v + self.amplitude_v * math.sin(2.0 * math.pi * f * (time_s - t0))
        return 0.0

    def _integral(self, i: int, lo_s: float, hi_s: float) -> float:
        f = self.frequencies_hz[i]
        # sin(w (t - t_i)) = cos(w (t - t_i - T / 4))
        sine = cos_integral(self.amplitude_v, 2.0 * math.pi * f, self._starts[i] + 0.25 / f, lo_s, hi_s)
        return self.bias_voltage_v * (hi_s - lo_s) + sine

    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        value = piecewise_average(self._starts, self._ends, self._integral, time_s, dt_s)
        return Excitation(actuator_offset=value)

    def parameter_changes(self) -> list[ParameterChange]:
        return [
            ParameterChange(0.0, "plant", "fixture_gap_m", float(self.gap_m)),  # seated at rest
            ParameterChange(0.0, "plant", "fixture_travel_m", 0.0),  # and clamped there
            ParameterChange(0.0, "plant", "series_resistor_ohm", float(self.series_resistor_ohm)),
            *open_loop_changes(),
        ]
