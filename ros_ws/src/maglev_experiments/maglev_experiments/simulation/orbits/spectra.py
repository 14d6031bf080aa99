"""Time histories on an attractor and their line spectra (for phase planes and spectra figures)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from maglev_experiments.simulation.orbits.bruteforce import diagram
from maglev_experiments.simulation.orbits.errors import OptionError
from maglev_experiments.simulation.orbits.options import DiagramOptions
from maglev_experiments.simulation.orbits.system import ForcedSystem

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Spectrum:
    """Attractor at ``freq_hz``: ``t_s`` (N,), ``states`` (N, n), one-sided amplitude spectrum of the observed
    state (deviation from ``obs_ref``, m): ``lines_hz`` (K,), ``amplitude_m`` (K,), resolution
    ``f / n_periods``."""

    freq_hz: float
    n_periods: int
    t_s: FloatArray
    states: FloatArray
    lines_hz: FloatArray
    amplitude_m: FloatArray

    def components(self, rel: float = 0.01, max_order: float = 4.0) -> list[tuple[float, float]]:
        """Significant lines as ``(multiple of the forcing frequency, amplitude m)``: multiples of 1/2 up to
        ``max_order`` whose amplitude exceeds ``rel`` times the largest non-constant line."""
        ref = float(np.max(self.amplitude_m[1:]))
        out = []
        for j in range(int(2 * max_order) + 1):
            k = j * self.n_periods // 2  # line index of (j / 2) * f
            if j * self.n_periods % 2 == 0 and k < self.amplitude_m.size and self.amplitude_m[k] > rel * ref:
                out.append((j / 2.0, float(self.amplitude_m[k])))
        return out


def attractor(
    system: ForcedSystem,
    freq_hz: float,
    from_hz: float,
    step_hz: float = 0.05,
    transient_periods: int = 200,
    z0: FloatArray | None = None,
) -> FloatArray:
    """State at phase 0 on the attractor at ``freq_hz`` reached by a stepped sweep from ``from_hz`` (carried
    state, so the branch followed is the one a slow experiment would follow), starting from ``z0`` (n,)
    (default: the equilibrium)."""
    if from_hz == freq_hz:
        raise OptionError("from_hz", "must differ from freq_hz (the sweep needs a direction)")
    direction: Literal["up", "down"] = "down" if from_hz > freq_hz else "up"
    d = diagram(
        system,
        from_hz,
        freq_hz,
        min(step_hz, abs(from_hz - freq_hz)),
        DiagramOptions(direction=direction, transient_periods=transient_periods, record_periods=1),
        z0,
    )
    if not d.ok[-1]:
        raise OptionError("freq_hz", f"the sweep diverged before reaching {freq_hz} Hz")
    return d.poincare[-1, -1].copy()


def spectrum(
    system: ForcedSystem, z0: FloatArray, freq_hz: float, n_periods: int = 32, transient_periods: int = 100
) -> Spectrum:
    """Integrate ``transient_periods``, then ``n_periods`` forcing periods from ``z0``; their spectrum."""
    if n_periods < 2 or n_periods % 2:
        raise OptionError("n_periods", f"must be an even integer >= 2 (for the f/2 lines), not {n_periods}")
    steps = system.steps_per_period_at(freq_hz)
    k = system.kernels
    period_s = 1.0 / freq_hz
    z, _, _ = k.flow(
        np.asarray(z0, dtype=float).copy(),
        0.0,
        float(transient_periods),
        steps * transient_periods,
        period_s,
        system.f0_n,
        system.params,
        system.obs_index,
    )
    states = k.trajectory(z, 0.0, n_periods, steps, period_s, system.f0_n, system.params)[:-1]
    x = states[:, system.obs_index] - system.obs_ref
    amp = np.abs(np.fft.rfft(x)) / x.size
    amp[1:] *= 2.0
    t = np.arange(x.size) * period_s / steps
    # amp is float64 (|rfft| of float64 data); numpy's stub widens the dtype to floating[Any]
    return Spectrum(freq_hz, n_periods, t, states, np.fft.rfftfreq(x.size, period_s / steps), amp)  # type: ignore[arg-type]
