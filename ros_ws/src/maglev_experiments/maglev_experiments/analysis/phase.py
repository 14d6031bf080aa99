"""Phase planes (gap deviation vs velocity) and Poincare sections (the same at t = t0 + nT)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .periodic import check_signal


@dataclass(frozen=True)
class PhasePlane:
    """Trajectory and its Poincare section.

    ``x_m``/``v_m_s`` shape (n,): deviation (m) and velocity (m/s); ``poincare_x_m``/``poincare_v_m_s``
    shape (p,): their values at ``t0 + kT``.
    """

    x_m: np.ndarray
    v_m_s: np.ndarray
    poincare_x_m: np.ndarray
    poincare_v_m_s: np.ndarray


def velocity(t_s: np.ndarray, x: np.ndarray) -> np.ndarray:
    """dx/dt by second-order central differences (one-sided at the ends), m/s, shape (n,)."""
    t, v = check_signal(t_s, x)
    return np.gradient(v, t)


def phase_plane(t_s: np.ndarray, x: np.ndarray, freq_hz: float, t0_s: float, n_periods: int) -> PhasePlane:
    """Phase plane of the window and its Poincare section at ``t0_s + k / freq_hz``, k = 0..n_periods."""
    t, v = check_signal(t_s, x)
    vel = velocity(t, v)
    at = t0_s + np.arange(n_periods + 1) / freq_hz
    at = at[(at >= t[0]) & (at <= t[-1])]
    return PhasePlane(v, vel, np.interp(at, t, v), np.interp(at, t, vel))
