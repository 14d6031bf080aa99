"""Synthetic responses with known answers for the analysis tests."""

from __future__ import annotations

import numpy as np

from maglev_experiments.bags import SweepStep

FS_HZ = 1000.0


def duffing_amplitudes(freq_hz: float, *, f0_hz: float, zeta: float, k3: float, force: float) -> np.ndarray:
    """Harmonic-balance amplitudes of x'' + 2 zeta w0 x' + w0^2 x + k3 x^3 = F cos(wt), ascending.

    A^2 [(w0^2 - w^2 + 3/4 k3 A^2)^2 + (c w)^2] = F^2, a cubic in z = A^2.
    """
    w0, w = 2 * np.pi * f0_hz, 2 * np.pi * freq_hz
    a, b, d = w0**2 - w**2, 0.75 * k3, 2 * zeta * w0 * w
    roots = np.roots([b * b, 2 * a * b, a * a + d * d, -(force**2)])
    z = np.sort(roots[(abs(roots.imag) < 1e-9 * abs(roots).max()) & (roots.real > 0)].real)
    # drop the large-amplitude branch beyond the softening spring's escape (w0^2 + k3 A^2 -> 0)
    return np.sqrt(z[z < 0.36 * w0**2 / abs(k3)]) if k3 < 0 else np.sqrt(z)


SOFTENING = {"f0_hz": 18.0, "zeta": 0.02, "k3": -2.5e9, "force": 0.5}  # softening: k3 < 0


def fold_frequencies(params=SOFTENING, lo=15.0, hi=18.0) -> tuple[float, float]:
    """(lower, upper) ends of the three-amplitude band, by a fine scan (0.001 Hz)."""
    f = np.arange(lo, hi, 0.001)
    three = np.array([duffing_amplitudes(x, **params).size == 3 for x in f])
    return float(f[three][0]), float(f[three][-1])


def sweep_branch(freqs: np.ndarray, direction: str, params=SOFTENING) -> np.ndarray:
    """Amplitude a stepped sweep follows: the lower branch going up, the upper going down (softening)."""
    amps = [duffing_amplitudes(f, **params) for f in freqs]
    return np.array([a[0] if direction == "up" else a[-1] for a in amps])


def sweep_record(
    freqs_up: np.ndarray,
    *,
    settle_s: float = 0.2,
    measure_s: float = 0.8,
    offset_m: float = 0.0,
    params=SOFTENING,
    reference_gap_m: float = 5e-3,
):
    """Stamps, gap and steps of an up-then-down stepped sweep with the Duffing branch amplitudes."""
    steps, stamps, gaps = [], [], []
    t = 0
    plan = [(f, "up", a) for f, a in zip(freqs_up, sweep_branch(freqs_up, "up", params), strict=True)]
    down = freqs_up[::-1]
    plan += [(f, "down", a) for f, a in zip(down, sweep_branch(down, "down", params), strict=True)]
    n_settle, n_meas = round(settle_s * FS_HZ), round(measure_s * FS_HZ)
    for f, direction, amp in plan:
        k = np.arange(n_settle + n_meas)
        ts = t + k * 1_000_000
        tau = (ts - (t + n_settle * 1_000_000)) * 1e-9
        stamps.append(ts)
        gaps.append(reference_gap_m + offset_m + amp * np.cos(2 * np.pi * f * tau + 0.3))
        steps.append(
            SweepStep(float(f), direction, int(t), int(t + n_settle * 1_000_000), int(ts[-1] + 1_000_000))
        )
        t = int(ts[-1] + 1_000_000)
    return np.concatenate(stamps), np.concatenate(gaps), steps


def harmonic_signal(t_s: np.ndarray, freq_hz: float, lines: dict[int, tuple[float, float]]) -> np.ndarray:
    """Sum over k of amp * cos(k w t / 2 + phase), lines = {k: (amp, phase)}; k = 0 is a constant."""
    x = np.zeros_like(t_s)
    for k, (amp, ph) in lines.items():
        x += amp if k == 0 else amp * np.cos(k * np.pi * freq_hz * t_s + ph)
    return x
