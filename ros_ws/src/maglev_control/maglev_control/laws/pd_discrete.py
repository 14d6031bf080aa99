"""Sampled forms of the gap part ``kp + kd s`` of the PD law.

Every method returns the coefficients of ``F(w) = (b0 + b1 w + b2 w^2) / (1 - p w)``, ``w = z^-1``,
so one state-space realisation serves them all (see :func:`realise`).

Why ``hold_compensated`` is the default (measured on ball_inoue, alpha = 0.011 s, Inoue's gains,
1 kHz, sampled-data loop with the exact ZOH plant; the continuous loop has its dominant pair at
-5.14 +- 100.9j rad/s, i.e. ``|z| = 0.99487`` per sample -- the paper's loop is only lightly
damped because alpha is close to its limit kD/kP = 12.9 ms):

- ``backward`` (plain backward difference, tau = 0): max ``|z|`` 1.00048, unstable. The hold's
  half-sample lag plus the difference's half-sample lag eat the 1.9 ms margin.
- ``zoh`` with tau = 0.5 ms: 0.988, stable, but only because the ZOH equivalent of
  ``s/(tau s + 1)`` has low-frequency gain ``dt/(tau (1 - exp(-dt/tau)))`` = 2.3 times kD at 1 kHz;
  it is a different law, and it tends to the ideal PD only if tau -> 0, where it goes unstable
  (tau = 0.1 ms: 1.023).
- ``hold_compensated``: ``F(exp(s dt)) = (kp + kd s) (s dt)/(1 - exp(-s dt)) + O((s dt)^3)``, i.e. the
  continuous law with the hold's lag compensated, matched to second order. Dominant pair
  -5.66 +- 101.6j rad/s (max ``|z|`` 0.99436 with tau = 1 ms), and as ``dt -> 0`` it converges to
  ``kp + kd s`` for any tau (the matched numerator cancels the filter pole in the limit; the pair
  is -5.18 +- 100.94j at 10 kHz, -5.147 +- 100.90j at 100 kHz). The filter pole
  ``p = exp(-dt/tau)`` only lowers the gain near Nyquist (1 kHz: 110e3 A/m with tau = 0,
  71e3 A/m with the default tau = 1 ms, versus 37e3 A/m for the backward difference).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from maglev_control.controller import FloatArray
from maglev_control.errors import SettingsError

Coefficients = tuple[float, float, float, float]  # b0, b1, b2, p


def _needs_filter(tau_s: float, method: str) -> None:
    if tau_s <= 0.0:
        raise SettingsError("derivative_filter_s", f"discretization {method!r} needs a positive filter time")


def _first_order(kp: float, g: float, p: float) -> Coefficients:
    """``kp + g (1 - w)/(1 - p w)`` over the common denominator."""
    return kp + g, -(kp * p + g), 0.0, p


def backward(kp: float, kd: float, tau_s: float, dt_s: float) -> Coefficients:
    """Backward Euler of ``kp + kd s/(tau s + 1)`` (tau = 0: the plain backward difference)."""
    return _first_order(kp, kd / (tau_s + dt_s), tau_s / (tau_s + dt_s))


def tustin(kp: float, kd: float, tau_s: float, dt_s: float) -> Coefficients:
    """Bilinear transform of ``kp + kd s/(tau s + 1)``."""
    _needs_filter(tau_s, "tustin")
    return _first_order(kp, 2.0 * kd / (2.0 * tau_s + dt_s), (2.0 * tau_s - dt_s) / (2.0 * tau_s + dt_s))


def zoh(kp: float, kd: float, tau_s: float, dt_s: float) -> Coefficients:
    """Zero-order-hold equivalent of ``kp + kd s/(tau s + 1)`` (``control.c2d(..., "zoh")``)."""
    _needs_filter(tau_s, "zoh")
    return _first_order(kp, kd / tau_s, math.exp(-dt_s / tau_s))


def hold_compensated(kp: float, kd: float, tau_s: float, dt_s: float) -> Coefficients:
    """``kp + kd s`` times the inverse hold ``x/(1 - e^-x)``, ``x = s dt``, matched to ``O(x^3)``.

    With ``T(x) = (kp + kd x/dt)(1 + x/2 + x^2/12)`` and ``D(w) = 1 - p w``, the numerator
    ``N(w) = b0 + b1 w + b2 w^2`` matches the series of ``T D`` in ``x`` up to ``x^2``.
    """
    p = math.exp(-dt_s / tau_s) if tau_s > 0.0 else 0.0
    t0, t1, t2 = kp, kd / dt_s + kp / 2.0, kd / (2.0 * dt_s) + kp / 12.0
    d0, d1, d2 = 1.0 - p, p, -p / 2.0  # series of 1 - p e^-x
    n0 = t0 * d0
    n1 = t0 * d1 + t1 * d0
    n2 = t0 * d2 + t1 * d1 + t2 * d0
    # sum_k b_k (-k)^j / j! = n_j for j = 0, 1, 2
    b2 = n2 + n1 / 2.0
    b1 = -2.0 * n1 - 2.0 * n2
    b0 = n0 + 1.5 * n1 + n2
    return b0, b1, b2, p


PD_DISCRETIZATIONS: dict[str, Callable[[float, float, float, float], Coefficients]] = {
    "hold_compensated": hold_compensated,
    "backward": backward,
    "tustin": tustin,
    "zoh": zoh,
}


def realise(coeffs: Coefficients) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    """State space ``(Ad (2,2), Bd (2,), Cd (2,), Dd)`` of ``F(w)`` in observer form.

    ``out_k = b0 e_k + s1_k``, ``s1_{k+1} = p s1_k + (b1 + p b0) e_k + s2_k``,
    ``s2_{k+1} = b2 e_k``; the states are in command units.
    """
    b0, b1, b2, p = coeffs
    Ad = np.array([[p, 1.0], [0.0, 0.0]])
    Bd = np.array([b1 + p * b0, b2])
    Cd = np.array([1.0, 0.0])
    return Ad, Bd, Cd, b0


def position_and_rate(tau_s: float, dt_s: float, method: str) -> tuple[FloatArray, FloatArray, FloatArray,
                                                                         FloatArray]:
    """One sampled filter giving both ``F(w)`` of ``kp = 1, kd = 0`` (the sampled position) and of
    ``kp = 0, kd = 1`` (the sampled rate) of a signal ``e``: ``(Ad (2,2), Bd (2,), Cd (2,2), Dd (2,))``.

    The two share the denominator ``1 - p w``, so one controllable-form state serves both:
    ``v_k = e_k + p v_(k-1)``, ``out = b0 v_k + b1 v_(k-1) + b2 v_(k-2)``, state ``[v_(k-1), v_(k-2)]``
    (in the signal's unit). Row 0 of ``Cd``/``Dd`` is the position, row 1 the rate (unit / s).
    """
    rows = [PD_DISCRETIZATIONS[method](kp, kd, tau_s, dt_s) for kp, kd in ((1.0, 0.0), (0.0, 1.0))]
    p = rows[0][3]
    assert rows[1][3] == p, "the filter pole does not depend on the gains"
    Ad = np.array([[p, 0.0], [1.0, 0.0]])
    Bd = np.array([1.0, 0.0])
    Cd = np.array([[b0 * p + b1, b2] for b0, b1, b2, _ in rows])
    Dd = np.array([b0 for b0, _, _, _ in rows])
    return Ad, Bd, Cd, Dd
