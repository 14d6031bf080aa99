"""Brute-force bifurcation diagrams: a stepped frequency sweep by direct integration, state carried from
one frequency to the next (up or down), compiled end to end (:func:`~.integrate.sweep_and_trajectory`).

At each frequency ``transient_periods`` forcing periods are discarded, then ``record_periods`` give one
Poincare sample (the state at forcing phase 0) and one peak ``max |z[obs] - obs_ref|`` each: a T-periodic
response shows one distinct value per frequency, 2T two, chaos a cloud. If the state diverges the
frequency is flagged (``ok`` False, NaN samples) and the next one restarts from the equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maglev_experiments.simulation.orbits.errors import OptionError
from maglev_experiments.simulation.orbits.options import DiagramOptions
from maglev_experiments.simulation.orbits.system import ForcedSystem

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class Diagram:
    """Sweep result: ``freqs_hz`` (nf,) in sweep order, ``poincare`` (nf, r, n), ``peaks_m`` (nf, r),
    ``ok`` (nf,)."""

    freqs_hz: FloatArray
    direction: str
    poincare: FloatArray
    peaks_m: FloatArray
    ok: BoolArray
    f0_n: float
    obs_ref: float
    state_scale: FloatArray

    def periods(self, tol: float = 1e-4, max_period: int = 16) -> NDArray[np.int64]:
        """Smallest k <= ``max_period`` with ``z_{j+k} = z_j`` (to ``tol`` state scales) over the recorded
        Poincare samples, per frequency; 0 when none (longer period, quasi-periodic or chaotic)."""
        out = np.zeros(self.freqs_hz.size, dtype=np.int64)
        r = self.poincare.shape[1]
        for i in range(self.freqs_hz.size):
            if not self.ok[i]:
                continue
            z = self.poincare[i] / self.state_scale
            for k in range(1, min(max_period, r - 1) + 1):
                if np.max(np.abs(z[k:] - z[:-k])) < tol:
                    out[i] = k
                    break
        return out

    def to_dict(self) -> dict[str, object]:
        """JSON form: per frequency the recorded peaks (m) and Poincare gaps (m), the detected period."""
        periods = self.periods()
        return {
            "direction": self.direction,
            "f0_n": self.f0_n,
            "points": [
                {
                    "freq_hz": float(f),
                    "ok": bool(ok),
                    "period": int(k),
                    "peaks_m": [float(v) for v in pk],
                    "poincare_gap_m": [float(v) for v in pc[:, 0]],
                }
                for f, ok, k, pk, pc in zip(
                    self.freqs_hz, self.ok, periods, self.peaks_m, self.poincare, strict=True
                )
            ],
        }


def sweep_frequencies(freq_from_hz: float, freq_to_hz: float, step_hz: float, direction: str) -> FloatArray:
    """Frequencies (Hz), low to high (``up``) or high to low (``down``), ``step_hz`` apart, ends included."""
    lo, hi = sorted((float(freq_from_hz), float(freq_to_hz)))
    if not lo > 0.0 or lo == hi:
        raise OptionError("freq_hz", f"need 0 < FROM != TO, got {freq_from_hz}:{freq_to_hz}")
    if not (math.isfinite(step_hz) and 0.0 < step_hz <= hi - lo):
        raise OptionError("step_hz", f"must be in (0, {hi - lo}], not {step_hz}")
    n = round((hi - lo) / step_hz) + 1
    freqs = np.linspace(lo, hi, n)
    return freqs if direction == "up" else freqs[::-1].copy()


def diagram(
    system: ForcedSystem,
    freq_from_hz: float,
    freq_to_hz: float,
    step_hz: float = 0.05,
    options: DiagramOptions | None = None,
    z0: FloatArray | None = None,
) -> Diagram:
    """Brute-force sweep of ``system`` between two frequencies.

    Parameters
    ----------
    system : ForcedSystem
    freq_from_hz, freq_to_hz : float
        Range (Hz); the order is set by ``options.direction``.
    step_hz : float
        Frequency step (Hz).
    options : DiagramOptions
    z0 : ndarray (n,), optional
        Initial state at the first frequency (default: the unforced equilibrium).
    """
    options = options or DiagramOptions()
    freqs = sweep_frequencies(freq_from_hz, freq_to_hz, step_hz, options.direction)
    steps = np.array([system.steps_per_period_at(f) for f in freqs], dtype=np.int64)
    start = system.z_eq if z0 is None else np.asarray(z0, dtype=float)
    if start.shape != (system.n_states,):
        raise OptionError("z0", f"shape {start.shape}, expected ({system.n_states},)")
    poincare, peaks, ok, _ = system.kernels.sweep(
        start.copy(),
        freqs,
        system.f0_n,
        system.params,
        steps,
        options.transient_periods,
        options.record_periods,
        system.obs_index,
        system.obs_ref,
    )
    return Diagram(
        freqs, options.direction, poincare, peaks, ok, system.f0_n, system.obs_ref, system.state_scale
    )
