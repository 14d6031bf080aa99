"""Numba kernels of ``ball_hata`` (Hata 1998, ch. 3-4): voltage-driven coil, three coil models.

State ``[gap_m, velocity_m_s, coil states]``; command ``e`` (V, coil voltage); force
``F = k (I / (X + x0))^2`` with the gap X absolute and I the force current::

    M X'' = M g - F + f                                         (eq. 3.13, 4.3)
    A:    e = R I + L0 dI/dt                                    (eq. 4.4)
    B:    e = R I + L(X) dI/dt + I dL/dX dX/dt,
          L(X) = 2k / (X + x0) + L0                             (eq. 3.9, 4.11)
    eddy: e = R_f i + L_f di_f/dt,
          L_f di_f/dt = R_ed1 (i_ed1 + i_ed2) + L_ed1 di_ed1/dt,
          L_ed1 di_ed1/dt = R_ed2 i_ed2 + L_ed2 di_ed2/dt,
          i = i_f + i_ed1 + i_ed2                               (eq. 4.19-4.21)

with ``R_f = resistance_ohm``, ``L_f = inductance_h``. The eddy model's force current is
the terminal current ``i`` (eq. 4.24, ``eddy_force_current = "terminal"``) or the
magnetising current ``i_f`` (``"magnetising"``).

Amplifier current limit: when the terminal current is at ``current_max_a`` and would rise
(or at ``current_min_a`` and would fall) the amplifier folds its voltage back to the value
that holds it there (and :func:`project` removes the RK4 overshoot after each substep).
:func:`jac` is the Jacobian of the field without this limit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from maglev_plant.models import kernels as kn

__all__ = ["COIL_A", "COIL_B", "COIL_EDDY", "jac", "project", "rhs", "rhs_into", "step"]

P_RESISTANCE = kn.N_COMMON  # ohm, R (R_f of the eddy model)
P_INDUCTANCE = kn.N_COMMON + 1  # H, L0 (L_f of the eddy model)
P_CURRENT_MIN = kn.N_COMMON + 2  # A
P_CURRENT_MAX = kn.N_COMMON + 3  # A
P_COIL_MODEL = kn.N_COMMON + 4  # COIL_A | COIL_B | COIL_EDDY
P_EDDY_R1 = kn.N_COMMON + 5  # ohm
P_EDDY_L1 = kn.N_COMMON + 6  # H
P_EDDY_R2 = kn.N_COMMON + 7  # ohm
P_EDDY_L2 = kn.N_COMMON + 8  # H
P_EDDY_FORCE = kn.N_COMMON + 9  # 0: terminal current, 1: magnetising current

COIL_A = 0
COIL_B = 1
COIL_EDDY = 2


@njit(cache=True)
def terminal_current(x: np.ndarray, params: np.ndarray) -> float:
    """Coil terminal current (A): ``i_f + i_ed1 + i_ed2`` for the eddy model, else ``x[2]``."""
    if params[P_COIL_MODEL] == COIL_EDDY:
        return x[2] + x[3] + x[4]
    return x[2]


@njit(cache=True)
def force_current(x: np.ndarray, params: np.ndarray) -> float:
    """Current (A) in the force law."""
    if params[P_COIL_MODEL] == COIL_EDDY and params[P_EDDY_FORCE] == 1.0:
        return x[2]
    return terminal_current(x, params)


@njit(cache=True)
def inductance(gap_m: float, params: np.ndarray) -> tuple[float, float, float]:
    """Model B: ``L(X)`` (H), ``dL/dX`` (H/m), ``d2L/dX2`` (H/m^2); L is constant below the
    contact gap (as the force law, see ``kernels.magnet_force``)."""
    held = gap_m < params[kn.P_CONTACT]
    d = (params[kn.P_CONTACT] if held else gap_m) + params[kn.P_GAP_OFFSET]
    two_k = 2.0 * params[kn.P_FORCE_K]
    value = two_k / d + params[P_INDUCTANCE]
    if held:
        return value, 0.0, 0.0
    return value, -two_k / (d * d), 2.0 * two_k / (d * d * d)


@njit(cache=True)
def _coil_rates(out: np.ndarray, x: np.ndarray, volt: float, params: np.ndarray) -> tuple[float, float]:
    """Write the coil-state rates into ``out[2:]``; return (d terminal current / dt,
    its derivative with respect to the voltage)."""
    model = params[P_COIL_MODEL]
    res = params[P_RESISTANCE]
    if model == COIL_A:
        out[2] = (volt - res * x[2]) / params[P_INDUCTANCE]
        return out[2], 1.0 / params[P_INDUCTANCE]
    if model == COIL_B:
        ind, dind, _ = inductance(x[0], params)
        out[2] = (volt - res * x[2] - x[2] * dind * x[1]) / ind
        return out[2], 1.0 / ind
    r1 = params[P_EDDY_R1]
    l1 = params[P_EDDY_L1]
    l2 = params[P_EDDY_L2]
    drive = volt - res * (x[2] + x[3] + x[4])
    out[2] = drive / params[P_INDUCTANCE]
    out[3] = (drive - r1 * (x[3] + x[4])) / l1
    out[4] = (drive - r1 * x[3] - (r1 + params[P_EDDY_R2]) * x[4]) / l2
    return out[2] + out[3] + out[4], 1.0 / params[P_INDUCTANCE] + 1.0 / l1 + 1.0 / l2


@njit(cache=True)
def rhs_into(out: np.ndarray, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray) -> None:
    """Write ``dx/dt`` (n,) into ``out``; ``command = [e]`` (V), ``force_n`` (N)."""
    force = kn.magnet_force(x[0], force_current(x, params), params)[0]
    out[0] = x[1]
    out[1] = params[kn.P_GRAVITY] + (force_n - force) / params[kn.P_MASS]
    rate, gain = _coil_rates(out, x, command[0], params)
    current = terminal_current(x, params)
    if (current >= params[P_CURRENT_MAX] and rate > 0.0) or (current <= params[P_CURRENT_MIN] and rate < 0.0):
        _coil_rates(out, x, command[0] - rate / gain, params)  # voltage fold-back: d current/dt = 0


@njit(cache=True)
def rhs(t: float, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray) -> np.ndarray:
    """``dx/dt`` (n,); ``t`` (s) is unused (autonomous model)."""
    out = np.empty(x.size)
    rhs_into(out, x, command, force_n, params)
    return out


@njit(cache=True)
def jac(
    t: float, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Analytic ``(A (n, n), B (n, 1), E (n, 1))`` of :func:`rhs` without the current limit."""
    n = x.size
    a = np.zeros((n, n))
    b = np.zeros((n, 1))
    e = np.zeros((n, 1))
    mass = params[kn.P_MASS]
    _, dforce_dgap, dforce_di = kn.magnet_force(x[0], force_current(x, params), params)
    a[0, 1] = 1.0
    a[1, 0] = -dforce_dgap / mass
    e[1, 0] = 1.0 / mass
    model = params[P_COIL_MODEL]
    res = params[P_RESISTANCE]
    if model == COIL_EDDY and params[P_EDDY_FORCE] == 0.0:
        a[1, 2:5] = -dforce_di / mass
    else:
        a[1, 2] = -dforce_di / mass
    if model == COIL_A:
        a[2, 2] = -res / params[P_INDUCTANCE]
        b[2, 0] = 1.0 / params[P_INDUCTANCE]
    elif model == COIL_B:
        ind, dind, d2ind = inductance(x[0], params)
        numer = command[0] - res * x[2] - x[2] * dind * x[1]
        a[2, 0] = -x[2] * x[1] * d2ind / ind - numer * dind / (ind * ind)
        a[2, 1] = -x[2] * dind / ind
        a[2, 2] = (-res - dind * x[1]) / ind
        b[2, 0] = 1.0 / ind
    else:
        r1 = params[P_EDDY_R1]
        r2 = params[P_EDDY_R2]
        inductances = (params[P_INDUCTANCE], params[P_EDDY_L1], params[P_EDDY_L2])
        for row in range(3):
            a[2 + row, 2:5] = -res / inductances[row]
            b[2 + row, 0] = 1.0 / inductances[row]
        a[3, 3:5] -= r1 / inductances[1]
        a[4, 3] -= r1 / inductances[2]
        a[4, 4] -= (r1 + r2) / inductances[2]
    return a, b, e


@njit(cache=True)
def project(x: np.ndarray, params: np.ndarray) -> None:
    """Stops (``kernels.apply_stops``), then the terminal current back into its limits: RK4
    overshoots the fold-back by O(substep); the correction is along the voltage direction of
    the coil rates (``1/L_f, 1/L_ed1, 1/L_ed2`` for the eddy ladder), as the amplifier would."""
    kn.apply_stops(x, params)
    current = terminal_current(x, params)
    excess = current - params[P_CURRENT_MAX] if current > params[P_CURRENT_MAX] else 0.0
    if current < params[P_CURRENT_MIN]:
        excess = current - params[P_CURRENT_MIN]
    if excess == 0.0:
        return
    if params[P_COIL_MODEL] != COIL_EDDY:
        x[2] -= excess
        return
    g_f = 1.0 / params[P_INDUCTANCE]
    g_1 = 1.0 / params[P_EDDY_L1]
    g_2 = 1.0 / params[P_EDDY_L2]
    total = g_f + g_1 + g_2
    x[2] -= excess * g_f / total
    x[3] -= excess * g_1 / total
    x[4] -= excess * g_2 / total


_step = kn.make_step(rhs_into, project)


@njit(cache=True)
def step(
    x: np.ndarray, applied: np.ndarray, force_n: float, dt_s: float, params: np.ndarray
) -> tuple[np.ndarray, int]:
    """One sample of ``dt_s`` with ``applied = [e]`` held: ``(x_next (n,), event_code)``."""
    return _step(x, applied, force_n, dt_s, params)
