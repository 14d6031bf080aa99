"""Synthetic identification records with known answers: shim releases, force-law points, R-L coils.

Reference values: Hata (1998) Table 5.1.1 (M = 1.04 kg, k = 1.71e-4 N m^2/A^2, x0 = -1.76e-3 m,
g = 9.8 m/s^2 as in the hata1998 parameter set), Table 5.1.5 (L0 = 0.859 H, R0 = 24.8 ohm, r = 1.30
ohm), appendix B (f = 10.15 N, k = 1.71e-4, b1 = 60.0 1/m, C1 = 0.1805 A); the gap ADC's count is
20 mm / 2^16 = 0.305 um (the hata1998 parameter set's adc_span_m and adc_bits).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

MASS_KG = 1.04
GRAVITY_M_S2 = 9.8
WEIGHT_N = MASS_KG * GRAVITY_M_S2
K_N_M2_A2 = 1.71e-4
X0_M = -1.76e-3
GAP_QUANTUM_M = 0.02 / 2**16
L0_H, R0_OHM, R_SERIES_OHM = 0.859, 24.8, 1.30
B_WEIGHT_N, B_K, B_B1_PER_M, B_C1_A = 10.15, 1.71e-4, 60.0, 0.1805


def release_current_a(shim_gap_m: float) -> float:
    """The ideal law's drop-off current: k (i / (g + x0))^2 = M g."""
    return (shim_gap_m + X0_M) * np.sqrt(WEIGHT_N / K_N_M2_A2)


def shim_release(
    shim_gap_m: float,
    *,
    ramp_a_per_s: float = 0.1,
    rate_hz: float = 1000.0,
    held_s: float = 1.0,
    after_s: float = 0.4,
    gap_noise_m: float = 0.0,
    current_noise_a: float = 1e-3,
    quantum_m: float = GAP_QUANTUM_M,
    seed: int = 0,
    release: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """One shim segment from the nonlinear dynamics (ideal law, current ramping down linearly).

    Returns ``(time_s, gap_m, current_a, true_release_time_s, true_drop_current_a)``. The release
    falls between samples (a random fraction of a sample after ``held_s``); after it the ball obeys
    ``x'' = g - k i(t)^2 / (M (x + x0)^2)`` (DOP853, rtol 1e-12) until a catcher 3 mm below the shim.
    ``release=False``: the ramp stops 1 % above the drop-off current, so the ball stays held.
    """
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    i_star = release_current_a(shim_gap_m)
    t = np.arange(0.0, held_s + after_s, dt)
    t_r = held_s + rng.uniform(0.0, dt)
    current = i_star - ramp_a_per_s * (t - t_r)
    if not release:
        current = np.maximum(current, 1.01 * i_star)
    gap = np.full(t.shape, shim_gap_m)
    if release:
        catcher = shim_gap_m + 3e-3

        def rhs(tt, y):
            i = i_star - ramp_a_per_s * (tt - t_r)
            return [y[1], GRAVITY_M_S2 - K_N_M2_A2 * i * i / (MASS_KG * (y[0] + X0_M) ** 2)]

        def caught(tt, y):
            return y[0] - catcher

        caught.terminal = True
        after = t > t_r
        sol = solve_ivp(rhs, (t_r, t[-1]), [shim_gap_m, 0.0], method="DOP853", rtol=1e-12, atol=1e-15,
                        t_eval=t[after], events=caught)
        gap[after] = catcher
        idx = np.flatnonzero(after)[: sol.y.shape[1]]
        gap[idx] = sol.y[0]
    gap = gap + rng.normal(0.0, gap_noise_m, t.shape) if gap_noise_m > 0 else gap
    if quantum_m > 0:
        gap = np.round(gap / quantum_m) * quantum_m
    current = current + rng.normal(0.0, current_noise_a, t.shape)
    return t, gap, current, t_r, i_star


def ideal_points(gaps_m: np.ndarray, *, noise_a: float, seed: int) -> np.ndarray:
    """Drop-off currents of the ideal law (5.2) at ``gaps_m``, with Gaussian noise ``noise_a``."""
    rng = np.random.default_rng(seed)
    return (gaps_m + X0_M) * np.sqrt(WEIGHT_N / K_N_M2_A2) + rng.normal(0.0, noise_a, gaps_m.shape)


def appendix_b_points(gaps_m: np.ndarray, *, noise_a: float, seed: int) -> np.ndarray:
    """Drop-off currents of (B.11), ``i = sqrt(f/k) x / (1 - b1 x) + C1``, with Gaussian noise."""
    rng = np.random.default_rng(seed)
    s = np.sqrt(B_WEIGHT_N / B_K)
    return s * gaps_m / (1.0 - B_B1_PER_M * gaps_m) + B_C1_A + rng.normal(0.0, noise_a, gaps_m.shape)


def rl_sine_test(
    frequency_hz: float,
    *,
    rate_hz: float = 10_000.0,
    duration_s: float = 2.0,
    bias_v: float = 20.6,
    amplitude_v: float = 10.0,
    dac_step_v: float = 100.0 / 2**12,
    vin_noise_v: float = 0.0,
    vout_noise_v: float = 10e-6,
    hold: str = "none",
    inductance_h: float = L0_H,
    resistance_ohm: float = R0_OHM,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(time_s, vin_v, vout_v)`` of the series R-L-r circuit driven by ``bias + amplitude sin(wt)``.

    Hata's test: the sine on the bias that holds I = 0.789 A (R + r = 26.1 ohm: 20.6 V), 2.00 V at
    the amplifier input (10 V at the coil with the hata1998 set's 5 V/V), a 12-bit DAC over 100 V
    (24.4 mV). ``hold="none"``: the continuous sine reaches the coil (closed form, started from the
    bias's steady state: i = bias/R' + |Y| A sin(wt - phi) + |Y| A sin(phi) e^{-t/tau}); the record
    of Vin is quantised to the DAC step after ``vin_noise_v`` is added. ``hold="zoh"``: the DAC holds
    each quantised sample for one period and the current obeys the exact ZOH recursion
    ``i[k+1] = a i[k] + (1 - a) vin[k] / R'`` (``a = exp(-dt R'/L)``), ``vin_v`` being the held
    values. ``vout = r i`` plus ``vout_noise_v`` Gaussian noise.
    """
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    t = np.arange(0.0, duration_s, dt)
    w = 2 * np.pi * frequency_hz
    r_tot = resistance_ohm + R_SERIES_OHM
    tau = inductance_h / r_tot
    ideal = bias_v + amplitude_v * np.sin(w * t)
    if hold == "none":
        y = 1.0 / (r_tot + 1j * w * inductance_h)
        phi = -np.angle(y)
        i = bias_v / r_tot + abs(y) * amplitude_v * (np.sin(w * t - phi) + np.sin(phi) * np.exp(-t / tau))
        vin = ideal + rng.normal(0.0, vin_noise_v, t.shape) if vin_noise_v > 0 else ideal
        vin = np.round(vin / dac_step_v) * dac_step_v if dac_step_v > 0 else vin
    else:
        vin = np.round(ideal / dac_step_v) * dac_step_v if dac_step_v > 0 else ideal
        a = np.exp(-dt / tau)
        i = np.empty_like(t)
        i[0] = bias_v / r_tot
        for k in range(t.size - 1):
            i[k + 1] = a * i[k] + (1 - a) * vin[k] / r_tot
    vout = R_SERIES_OHM * i + rng.normal(0.0, vout_noise_v, t.shape)
    return t, vin, vout
