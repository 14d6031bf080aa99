"""Response curves of stepped-sine sweeps: per-step amplitude, period and spectrum; jumps; hysteresis.

Per step the measured dwell ``[t_measure, t_end)`` is cut to whole forcing periods; the
amplitude is the maximum over those periods of ``max |gap - reference|`` per period (Inoue et
al. Figs. 3, 5, 7, 12). Jumps are adjacent steps of one sweep direction whose amplitudes differ
by at least ``jump_ratio``; a hysteresis band is the frequency interval between an up-sweep jump
and the nearest down-sweep jump of opposite sense (softening: the up sweep jumps up at the
upper end, the down sweep jumps down at the lower end).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from maglev_experiments.bags.metadata import SweepStep

from .errors import AnalysisInputError
from .period import PeriodOptions, PeriodResult, detect_period
from .periodic import period_maxima, poincare_samples, whole_periods
from .phase import PhasePlane, phase_plane
from .spectrum import HarmonicLine, half_harmonic_spectrum


@dataclass(frozen=True)
class SweepOptions:
    """Options of :func:`analyze_step` and :func:`detect_jumps`.

    Attributes
    ----------
    max_multiple : int
        Spectrum lines up to ``max_multiple * w / 2``.
    jump_ratio : float
        Adjacent-step amplitude ratio (>= 1) that counts as a jump.
    min_periods : int
        Fewest whole forcing periods a measured dwell must hold.
    period : PeriodOptions
        Period detection tolerances.
    """

    max_multiple: int = 8
    jump_ratio: float = 1.8
    min_periods: int = 4
    period: PeriodOptions = field(default_factory=PeriodOptions)

    def __post_init__(self) -> None:
        if self.max_multiple < 1:
            raise AnalysisInputError("max_multiple", f"must be >= 1, not {self.max_multiple!r}")
        if not self.jump_ratio > 1:
            raise AnalysisInputError("jump_ratio", f"must be > 1, not {self.jump_ratio!r}")
        if self.min_periods < 2:
            raise AnalysisInputError("min_periods", f"must be >= 2, not {self.min_periods!r}")


@dataclass(frozen=True)
class StepResult:
    """Analysis of one sweep step (times in s from the step's ``t_measure_ns``)."""

    step: SweepStep
    amplitude_m: float
    period_maxima_m: np.ndarray
    period: PeriodResult
    spectrum: tuple[HarmonicLine, ...]
    offset_m: float
    n_periods: int
    phase: PhasePlane
    t_s: np.ndarray
    x_m: np.ndarray

    def to_dict(self) -> dict:
        """The ``bag analyze --json`` step record."""
        return {
            "freq_hz": self.step.freq_hz,
            "direction": self.step.direction,
            "amplitude_m": self.amplitude_m,
            "period": self.period.period,
            "spectrum": [
                {"multiple_of_half_w": ln.multiple_of_half_w, "amplitude_m": ln.amplitude_m}
                for ln in self.spectrum
            ],
        }


def analyze_step(
    stamp_ns: np.ndarray,
    gap_m: np.ndarray,
    step: SweepStep,
    reference_gap_m: float | None,
    options: SweepOptions | None = None,
) -> StepResult:
    """Amplitude, period, spectrum and phase plane of one step.

    Parameters
    ----------
    stamp_ns : ndarray, shape (n,), int64
        Sample times on the step's clock, ns.
    gap_m : ndarray, shape (n,)
        Gap, m.
    step : SweepStep
    reference_gap_m : float or None
        Equilibrium gap the deviation is taken from; ``None``: the mean over the measured dwell
        (the constant component is then zero by construction).
    """
    opts = options or SweepOptions()
    stamp = np.asarray(stamp_ns, dtype=np.int64)
    sel = (stamp >= step.t_measure_ns) & (stamp < step.t_end_ns)
    if sel.sum() < 2:
        raise AnalysisInputError(
            "step", f"no samples in the measured dwell of the {step.freq_hz} Hz {step.direction} step"
        )
    t = (stamp[sel] - step.t_measure_ns) * 1e-9
    gap = np.asarray(gap_m, dtype=float)[sel]
    ref = float(np.mean(gap)) if reference_gap_m is None else float(reference_gap_m)
    x = gap - ref
    n_per = whole_periods(t[0], t[-1], step.freq_hz, multiple=2)
    if n_per < opts.min_periods:
        raise AnalysisInputError(
            "step",
            f"the {step.freq_hz} Hz {step.direction} step holds {n_per} whole periods (< {opts.min_periods})",
        )
    t0 = float(t[0])
    maxima = period_maxima(t, x, step.freq_hz, t0, n_per)
    win = t < t0 + n_per / step.freq_hz - 1e-12
    spectrum = half_harmonic_spectrum(t[win], x[win], step.freq_hz, max_multiple=opts.max_multiple)
    samples = poincare_samples(t, x, step.freq_hz, t0, n_per)
    period = detect_period(samples, float(np.ptp(x[win])), opts.period)
    return StepResult(
        step,
        float(maxima.max()),
        maxima,
        period,
        spectrum,
        float(np.mean(x[win])),
        n_per,
        phase_plane(t[win], x[win], step.freq_hz, t0, n_per),
        t,
        x,
    )


@dataclass(frozen=True)
class Jump:
    """A jump between two adjacent steps of one sweep direction; ``freq_hz`` is the step after it."""

    freq_hz: float
    direction: str
    from_freq_hz: float
    amplitude_before_m: float
    amplitude_after_m: float

    @property
    def upward(self) -> bool:
        """Whether the amplitude jumped up."""
        return self.amplitude_after_m > self.amplitude_before_m


def detect_jumps(results: Sequence[StepResult], jump_ratio: float = 1.8) -> list[Jump]:
    """Jumps within each sweep direction, steps taken in run order (the order of ``results``)."""
    if not jump_ratio > 1:
        raise AnalysisInputError("jump_ratio", f"must be > 1, not {jump_ratio!r}")
    jumps: list[Jump] = []
    for direction in ("up", "down"):
        seq = [r for r in results if r.step.direction == direction]
        for a, b in pairwise(seq):
            lo, hi = sorted((a.amplitude_m, b.amplitude_m))
            if hi >= jump_ratio * lo and hi > 0:
                jumps.append(Jump(b.step.freq_hz, direction, a.step.freq_hz, a.amplitude_m, b.amplitude_m))
    return jumps


def hysteresis_bands(jumps: Sequence[Jump]) -> list[tuple[float, float]]:
    """``(low_hz, high_hz)`` for each up-sweep jump paired with the nearest opposite-sense down-sweep jump."""
    bands = []
    downs = [j for j in jumps if j.direction == "down"]
    for up in (j for j in jumps if j.direction == "up"):
        partners = [d for d in downs if d.upward != up.upward]
        if partners:
            d = min(partners, key=lambda j: abs(j.freq_hz - up.freq_hz))
            bands.append((min(up.freq_hz, d.freq_hz), max(up.freq_hz, d.freq_hz)))
    return bands
