"""Harmonic voice-coil force ``f = f0 cos(w t)`` (Inoue eq. 5), held as exact sample averages."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from maglev_experiments.protocols.base import (
    NO_EXCITATION,
    Excitation,
    Protocol,
    ProtocolError,
    overlap,
    require_finite,
    require_whole,
)

#: Inoue's f0 for Fig. 3 and the demo (eq. 10 parameters), N.
DEFAULT_AMPLITUDE_N = 0.98


def cos_integral(amplitude: float, omega_rad_s: float, t0_s: float, lo_s: float, hi_s: float) -> float:
    """``integral_lo^hi amplitude cos(omega (t - t0)) dt`` (0 when ``hi <= lo``), in amplitude x s.

    Uses ``sin(b) - sin(a) = 2 cos((a+b)/2) sin((b-a)/2)`` so a short interval keeps full precision.
    """
    if hi_s <= lo_s:
        return 0.0
    half = 0.5 * omega_rad_s * (hi_s - lo_s)
    mid = omega_rad_s * (0.5 * (lo_s + hi_s) - t0_s)
    return 2.0 * amplitude * math.cos(mid) * math.sin(half) / omega_rad_s


def resolve_amplitude_n(
    amplitude_n: float | None, amplitude_a: float | None, force_constant_n_per_a: float | None
) -> float:
    """Validate the force-or-current amplitude fields and return the force amplitude f0 in N.

    Either ``amplitude_n`` (N), or ``amplitude_a`` (VCM current, A) with ``force_constant_n_per_a``
    (N/A); neither given means :data:`DEFAULT_AMPLITUDE_N`.
    """
    if amplitude_a is None:
        if force_constant_n_per_a is not None:
            raise ProtocolError("force_constant_n_per_a", "is only used with amplitude_a (a VCM current)")
        if amplitude_n is None:
            return DEFAULT_AMPLITUDE_N
        require_finite("amplitude_n", amplitude_n, nonnegative=True)
        return float(amplitude_n)
    if amplitude_n is not None:
        raise ProtocolError("amplitude_a", "give either amplitude_n (N) or amplitude_a (A), not both")
    require_finite("amplitude_a", amplitude_a, nonnegative=True)
    if force_constant_n_per_a is None:
        raise ProtocolError(
            "force_constant_n_per_a", "is required with amplitude_a (the papers give no VCM force constant)"
        )
    require_finite("force_constant_n_per_a", force_constant_n_per_a, positive=True)
    return float(amplitude_a * force_constant_n_per_a)


@dataclass(frozen=True)
class HarmonicProtocol(Protocol):
    """Voice-coil force ``f0 cos(w (t - start_s))`` on ``[start_s, end_s)``, zero elsewhere.

    Positive force opens the gap (Inoue eq. 5: ``m x'' = m g - Fm + f0 cos(wt)``, x > 0 away from
    the magnet). The phase is zero at ``start_s``, so the force starts at its peak ``f0``.

    Sampling: the value held over ``[t, t + dt)`` is the sample-period average
    ``(1/dt) integral_t^{t+dt} f(s) ds`` (exactly, from the closed-form integral; a sample that the
    window cuts gets its part of the integral, still divided by ``dt``). The impulse delivered per
    sample is then exact, and a zero-order-hold loop at any rate receives the same forcing impulse
    over any whole number of samples; one whole period sums to zero. Inside the window the value is
    ``(f0 / (w dt)) (sin(w (t + dt - start_s)) - sin(w (t - start_s)))``.

    Parameters
    ----------
    freq_hz : float
        Forcing frequency f = w / 2 pi, Hz (> 0).
    amplitude_n : float, optional
        f0, N (>= 0). Default :data:`DEFAULT_AMPLITUDE_N` when no current amplitude is given.
    amplitude_a, force_constant_n_per_a : float, optional
        Alternative to ``amplitude_n``: VCM current amplitude (A) and force constant (N/A), as in
        Inoue's experiment (6.2), whose force constant is not given; f0 = amplitude_a x constant.
    duration_s : float, optional
        Total plant time, s; the force stays on from ``start_s`` to the end.
    n_periods : int, optional
        Number of whole forcing periods from ``start_s``; then ``total_duration_s = start_s + n / f``.
        Exactly one of ``duration_s`` and ``n_periods``.
    start_s : float
        Time the force is switched on, s (zero before).
    """

    name: ClassVar[str] = "harmonic"
    freq_hz: float
    amplitude_n: float | None = None
    amplitude_a: float | None = None
    force_constant_n_per_a: float | None = None
    duration_s: float | None = None
    n_periods: int | None = None
    start_s: float = 0.0

    def __post_init__(self) -> None:
        require_finite("freq_hz", self.freq_hz, positive=True)
        f0 = resolve_amplitude_n(self.amplitude_n, self.amplitude_a, self.force_constant_n_per_a)
        require_finite("start_s", self.start_s, nonnegative=True)
        if (self.duration_s is None) == (self.n_periods is None):
            raise ProtocolError("duration_s", "give exactly one of duration_s and n_periods")
        if self.duration_s is not None:
            require_finite("duration_s", self.duration_s, positive=True)
            if self.duration_s <= self.start_s:
                raise ProtocolError("duration_s", f"must exceed start_s = {self.start_s!r}")
            end_s = float(self.duration_s)
        else:
            assert self.n_periods is not None  # exactly one of the two is given (checked above)
            require_whole("n_periods", self.n_periods, minimum=1)
            end_s = self.start_s + self.n_periods / self.freq_hz
        # Derived attributes of a frozen dataclass, declared here so that they are not fields.
        self._f0: float
        self._omega: float
        self._end_s: float
        object.__setattr__(self, "_f0", f0)
        object.__setattr__(self, "_omega", 2.0 * math.pi * self.freq_hz)
        object.__setattr__(self, "_end_s", end_s)

    @property
    def force_amplitude_n(self) -> float:
        """f0, N (from ``amplitude_n`` or ``amplitude_a x force_constant_n_per_a``)."""
        return self._f0

    @property
    def omega_rad_s(self) -> float:
        """w = 2 pi f, rad/s."""
        return self._omega

    @property
    def period_s(self) -> float:
        """Forcing period T = 1 / f, s."""
        return 1.0 / self.freq_hz

    @property
    def total_duration_s(self) -> float:
        return self._end_s

    @property
    def whole_periods(self) -> int:
        """Whole forcing periods from ``start_s`` to the end (``n_periods`` when that is given)."""
        return math.floor((self._end_s - self.start_s) * self.freq_hz + 1e-9)

    @property
    def measured_periods(self) -> int:
        """Whole periods of the analysed dwell: the second half of :attr:`whole_periods` (the first
        half lets the response settle), as the experiment records it in the bag."""
        return self.whole_periods // 2

    def analysis_shortfall(self, min_periods: int) -> str | None:
        """Why this run is too short for an analysis that needs ``min_periods`` whole periods in its
        measured dwell, said in this protocol's fields; ``None`` when it is long enough.

        The sampled dwell ends one sample before its last period does, so it holds one period
        fewer than :attr:`measured_periods`: the analysis needs ``measured_periods > min_periods``.
        """
        measured = self.measured_periods
        if measured > min_periods:
            return None
        need = 2 * (min_periods + 1)
        if self.n_periods is not None:
            given, longer = f"n_periods={self.n_periods}", f"n_periods >= {need}"
        else:
            given = f"duration_s={self.duration_s:g} ({self.whole_periods} whole periods at {self.freq_hz:g} Hz)"
            longer = f"duration_s >= {self.start_s + need / self.freq_hz:g}"
        return (f"harmonic {given}: the analysis measures the second half of the periods ({measured}) "
                f"and needs more than {min_periods} there; give {longer}")

    def forcing_frequency_hz(self, time_s: float) -> float:
        return self.freq_hz if self.start_s <= time_s < self._end_s else 0.0

    def force_n(self, time_s: float) -> float:
        """The continuous force at ``time_s``, N (for reference and plots; the loop uses ``excitation``)."""
        if self.start_s <= time_s < self._end_s:
            return self._f0 * math.cos(self._omega * (time_s - self.start_s))
        return 0.0

    def excitation(self, time_s: float, dt_s: float) -> Excitation:
        lo_s, hi_s = overlap(time_s, dt_s, self.start_s, self._end_s)
        if hi_s <= lo_s:
            return NO_EXCITATION
        return Excitation(force_n=cos_integral(self._f0, self._omega, self.start_s, lo_s, hi_s) / dt_s)
