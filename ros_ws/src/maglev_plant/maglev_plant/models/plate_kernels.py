"""Numba kernels of ``plate_hasegawa`` (Hasegawa et al. 2006): a thin plate in modal
coordinates below 5 series-connected magnet pairs, voltage-driven.

State ``x = [xi (n), eta = dxi/dt (n), i (5), (v_a (5)), (y_f (5))]``: ``xi`` are ABSOLUTE modal
coordinates of the gap field (m sqrt(kg)), so the gap at a point is ``g(x, y) = sum_M phi_M(x, y) xi_M``
(the heave mode carries the 5 mm), ``i`` the pair currents (A). Two optional blocks follow, each present
only when its rate is positive: ``v_a`` the pair amplifiers' output voltages (V), a first-order lag
``dv_a/dt = w_a (command - v_a)`` (``P_AMPLIFIER_RATE`` = w_a, rad/s), and ``y_f`` the gap sensors'
filtered readings (m), ``dy_f/dt = w_f (Phi_s xi - y_f)`` (``P_SENSOR_FILTER_RATE`` = w_f, rad/s), which
is what :func:`sense` reports. With ``Phi_m`` (10, n) the mode shapes at
the magnets, ``Phi_f`` (n,) at the plate centre and magnet ``k`` on pair ``p(k)``::

    g_k  = Phi_m[k] . xi                          local gap of magnet k (m)
    F_k  = (Leff / 2) (i_p(k) / g_k)^2            co-energy of L(Z) = Leff / Z + Lleak  (eq. 5)
    deta = Q g - C_d eta - K xi - Phi_m^T F + Phi_f f          (eq. 1 projected, eq. 6)
    v_p  = R_p i_p + d/dt[(L(g_a) + L(g_b)) i_p]               (pair circuit, eq. 4 linearised;
                                                               v_p = v_a,p with an amplifier lag)
         = R_p i_p + (L(g_a) + L(g_b)) di_p/dt + i_p (L'(g_a) dg_a/dt + L'(g_b) dg_b/dt)

``f`` (``force_n``, N) is a point force at the plate centre, positive downward (it opens the
gap, as the ball models' force). Below the contact gap (reachable only inside an RK stage)
force and inductance are evaluated at the contact gap, as ``kernels.magnet_force`` does.

Linearised, ``dF/dg = -2 F / g`` and ``dF/di = 2 F / i``: the printed eq. (3) writes ``F / Z``
and ``F / I`` (a factor 2 lower); this code uses the derivative, so the linearisation is the
Jacobian of the nonlinear field (:func:`jac`, tested against finite differences).

Stops: a magnet gap at or below ``P_CONTACT`` is CONTACT, at or above ``P_DROP`` DROP (contact
wins); after each RK4 substep :func:`project` maps the state, in the mass metric (the modes are
mass-orthonormal, so this is the smallest change of kinetic energy: a perfectly inelastic
impact), onto ``contact <= g_k <= drop`` and removes every rate component that would move an
active magnet gap further out of that range; the plate may leave the stop freely.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from maglev_plant.models import kernels as kn

__all__ = [
    "N_MAGNETS", "N_PAIRS", "extra_blocks", "flat_layout", "jac", "magnet_gaps", "plate_status", "project",
    "rhs", "rhs_into", "sense", "step",
]

N_PAIRS = 5
N_MAGNETS = 10
P_N_MODES = kn.N_COMMON  # number of modal coordinates n
P_LEAKAGE = kn.N_COMMON + 1  # H, leakage inductance per magnet
P_AMPLIFIER_RATE = kn.N_COMMON + 2  # rad/s, pair amplifiers' first-order bandwidth (0: ideal, no state)
P_SENSOR_FILTER_RATE = kn.N_COMMON + 3  # rad/s, gap sensors' first-order filter (0: none, no state)
P_ARRAYS = kn.N_COMMON + 4  # start of the arrays, see flat_layout
STOP_TOLERANCE_M = 1e-12
"""A magnet gap within this of a stop counts as at the stop (after the projection)."""
_PROJECTION_SWEEPS = 50


@njit(cache=True)
def flat_layout(n_modes: int) -> np.ndarray:
    """Start indices of the arrays in the flat parameter vector for ``n_modes`` modes:
    ``[pair_of_magnet (10), resistance_ohm (5), phi_magnets (10 n), phi_sensors (5 n),
    phi_force (n), gravity_load (n) (m sqrt(kg)/s^2), stiffness (n n) (1/s^2),
    damping (n n) (1/s), end]``."""
    sizes = np.array([N_MAGNETS, N_PAIRS, N_MAGNETS * n_modes, N_PAIRS * n_modes, n_modes, n_modes,
                      n_modes * n_modes, n_modes * n_modes])
    starts = np.empty(sizes.size + 1, dtype=np.int64)
    starts[0] = P_ARRAYS
    for j in range(sizes.size):
        starts[j + 1] = starts[j] + sizes[j]
    return starts


@njit(cache=True)
def _views(params: np.ndarray):  # -> (n, pair, res, phi_m, phi_s, phi_f, grav, stiff, damp)
    n = int(params[P_N_MODES])
    s = flat_layout(n)
    return (
        n,
        params[s[0]:s[1]],
        params[s[1]:s[2]],
        params[s[2]:s[3]].reshape((N_MAGNETS, n)),
        params[s[3]:s[4]].reshape((N_PAIRS, n)),
        params[s[4]:s[5]],
        params[s[5]:s[6]],
        params[s[6]:s[7]].reshape((n, n)),
        params[s[7]:s[8]].reshape((n, n)),
    )


@njit(cache=True)
def extra_blocks(params: np.ndarray) -> tuple[int, int, int]:
    """``(amplifier_start, filter_start, n_states)``: where the amplifier voltages and the filtered
    sensor readings start in the state (-1: block absent) and the state's length."""
    end = 2 * int(params[P_N_MODES]) + N_PAIRS
    amp = -1
    if params[P_AMPLIFIER_RATE] > 0.0:
        amp = end
        end += N_PAIRS
    filt = -1
    if params[P_SENSOR_FILTER_RATE] > 0.0:
        filt = end
        end += N_PAIRS
    return amp, filt, end


@njit(cache=True)
def magnet_gaps(x: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Local gaps (10,) at the magnets (m)."""
    n, _, _, phi_m, _, _, _, _, _ = _views(params)
    return _modal_sum(phi_m, x, n)


@njit(cache=True)
def _modal_sum(phi: np.ndarray, x: np.ndarray, n: int) -> np.ndarray:
    """``phi (r, n) @ x[:n]`` (r,)."""
    out = np.zeros(phi.shape[0])
    for r in range(phi.shape[0]):
        for q in range(n):
            out[r] += phi[r, q] * x[q]
    return out


@njit(cache=True)
def inductance(gap_m: float, params: np.ndarray) -> tuple[float, float, float]:
    """Per-magnet ``L = Leff / g + Lleak`` (H), ``dL/dg`` (H/m), ``d2L/dg2`` (H/m^2); constant
    below the contact gap. ``Leff = 2 P_FORCE_K``."""
    held = gap_m < params[kn.P_CONTACT]
    g = params[kn.P_CONTACT] if held else gap_m
    leff = 2.0 * params[kn.P_FORCE_K]
    value = leff / g + params[P_LEAKAGE]
    if held:
        return value, 0.0, 0.0
    return value, -leff / (g * g), 2.0 * leff / (g * g * g)


@njit(cache=True)
def _magnet_gap_rate(k: int, x: np.ndarray, phi_m: np.ndarray, n: int) -> tuple[float, float]:
    """Local gap (m) and its rate (m/s) at magnet ``k``: the mode shapes there times the modal state."""
    gap = 0.0
    rate = 0.0
    for q in range(n):
        gap += phi_m[k, q] * x[q]
        rate += phi_m[k, q] * x[n + q]
    return gap, rate


@njit(cache=True)
def rhs_into(out: np.ndarray, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray) -> None:
    """Write ``dx/dt`` (see :func:`extra_blocks` for its length) into ``out``; ``command`` (5,) the
    voltages asked of the pair amplifiers (V)."""
    n, pair, res, phi_m, phi_s, phi_f, grav, stiff, damp = _views(params)
    amp, filt, _ = extra_blocks(params)
    for j in range(n):
        out[j] = x[n + j]
        acc = grav[j] + phi_f[j] * force_n
        for q in range(n):
            acc -= stiff[j, q] * x[q] + damp[j, q] * x[n + q]
        out[n + j] = acc
    ind_sum = np.zeros(N_PAIRS)
    emf = np.zeros(N_PAIRS)
    for k in range(N_MAGNETS):
        p = int(pair[k])
        gap, rate = _magnet_gap_rate(k, x, phi_m, n)
        force = kn.magnet_force(gap, x[2 * n + p], params)[0]
        for j in range(n):
            out[n + j] -= phi_m[k, j] * force
        ind, dind, _ = inductance(gap, params)
        ind_sum[p] += ind
        emf[p] += dind * rate
    for p in range(N_PAIRS):
        cur = x[2 * n + p]
        volts = command[p] if amp < 0 else x[amp + p]
        out[2 * n + p] = (volts - res[p] * cur - cur * emf[p]) / ind_sum[p]
        if amp >= 0:
            out[amp + p] = params[P_AMPLIFIER_RATE] * (command[p] - x[amp + p])
    if filt >= 0:
        for c in range(N_PAIRS):
            gap = 0.0
            for q in range(n):
                gap += phi_s[c, q] * x[q]
            out[filt + c] = params[P_SENSOR_FILTER_RATE] * (gap - x[filt + c])


@njit(cache=True)
def rhs(t: float, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray) -> np.ndarray:
    """``dx/dt`` (the state's length); ``t`` (s) is unused (autonomous model)."""
    out = np.empty(x.size)
    rhs_into(out, x, command, force_n, params)
    return out


@njit(cache=True)
def jac(
    t: float, x: np.ndarray, command: np.ndarray, force_n: float, params: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Analytic ``(A (N, N), B (N, 5), E (N, 1))`` of :func:`rhs` (N the state's length)."""
    n, pair, res, phi_m, phi_s, phi_f, _, stiff, damp = _views(params)
    amp, filt, _ = extra_blocks(params)
    size = x.size
    a = np.zeros((size, size))
    b = np.zeros((size, N_PAIRS))
    e = np.zeros((size, 1))
    for j in range(n):
        a[j, n + j] = 1.0
        e[n + j, 0] = phi_f[j]
        for q in range(n):
            a[n + j, q] = -stiff[j, q]
            a[n + j, n + q] = -damp[j, q]
    ind_sum = np.zeros(N_PAIRS)
    emf = np.zeros(N_PAIRS)
    d_ind_dxi = np.zeros((N_PAIRS, n))  # d(sum L)/dxi
    d_emf_dxi = np.zeros((N_PAIRS, n))  # d(sum L' dg/dt)/dxi
    d_emf_deta = np.zeros((N_PAIRS, n))
    for k in range(N_MAGNETS):
        p = int(pair[k])
        gap, rate = _magnet_gap_rate(k, x, phi_m, n)
        _, df_dg, df_di = kn.magnet_force(gap, x[2 * n + p], params)
        ind, dind, d2ind = inductance(gap, params)
        ind_sum[p] += ind
        emf[p] += dind * rate
        for j in range(n):
            a[n + j, 2 * n + p] -= phi_m[k, j] * df_di
            d_ind_dxi[p, j] += dind * phi_m[k, j]
            d_emf_dxi[p, j] += d2ind * rate * phi_m[k, j]
            d_emf_deta[p, j] += dind * phi_m[k, j]
            for q in range(n):
                a[n + j, q] -= phi_m[k, j] * df_dg * phi_m[k, q]
    for p in range(N_PAIRS):
        row = 2 * n + p
        cur = x[row]
        volts = command[p] if amp < 0 else x[amp + p]
        numer = volts - res[p] * cur - cur * emf[p]
        lp = ind_sum[p]
        for q in range(n):
            a[row, q] = -cur * d_emf_dxi[p, q] / lp - numer * d_ind_dxi[p, q] / (lp * lp)
            a[row, n + q] = -cur * d_emf_deta[p, q] / lp
        a[row, row] = (-res[p] - emf[p]) / lp
        if amp < 0:
            b[row, p] = 1.0 / lp
        else:
            a[row, amp + p] = 1.0 / lp
            a[amp + p, amp + p] = -params[P_AMPLIFIER_RATE]
            b[amp + p, p] = params[P_AMPLIFIER_RATE]
    if filt >= 0:
        for c in range(N_PAIRS):
            for q in range(n):
                a[filt + c, q] = params[P_SENSOR_FILTER_RATE] * phi_s[c, q]
            a[filt + c, filt + c] = -params[P_SENSOR_FILTER_RATE]
    return a, b, e


@njit(cache=True)
def plate_status(x: np.ndarray, params: np.ndarray) -> int:
    """STATUS_CONTACT if any magnet gap is at the contact gap, else STATUS_DROP if any is at
    the drop gap, else STATUS_FREE."""
    gaps = magnet_gaps(x, params)
    if gaps.min() <= params[kn.P_CONTACT] + STOP_TOLERANCE_M:
        return kn.STATUS_CONTACT
    if gaps.max() >= params[kn.P_DROP] - STOP_TOLERANCE_M:
        return kn.STATUS_DROP
    return kn.STATUS_FREE


@njit(cache=True)
def project(x: np.ndarray, params: np.ndarray) -> None:
    """Map ``x`` (in place) onto ``contact <= g_k <= drop`` with no rate leaving the range
    at an active stop, by cyclic projections onto each violated half-space in the mass
    metric (Kaczmarz sweeps; exact for one active magnet, converged to 1e-15 m otherwise)."""
    n, _, _, phi_m, _, _, _, _, _ = _views(params)
    lo = params[kn.P_CONTACT]
    hi = params[kn.P_DROP]
    for _ in range(_PROJECTION_SWEEPS):
        moved = False
        for k in range(N_MAGNETS):
            gap = 0.0
            rate = 0.0
            norm2 = 0.0
            for q in range(n):
                gap += phi_m[k, q] * x[q]
                rate += phi_m[k, q] * x[n + q]
                norm2 += phi_m[k, q] * phi_m[k, q]
            target = lo if gap < lo else hi if gap > hi else gap
            if target != gap and abs(target - gap) > 1e-15:
                for q in range(n):
                    x[q] += (target - gap) * phi_m[k, q] / norm2
                moved = True
            at_lo = gap <= lo + STOP_TOLERANCE_M
            at_hi = gap >= hi - STOP_TOLERANCE_M
            if (at_lo and rate < 0.0) or (at_hi and rate > 0.0):
                for q in range(n):
                    x[n + q] -= rate * phi_m[k, q] / norm2
                moved = True
        if not moved:
            return


@njit(cache=True)
def sense(x: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 5 gap sensors at the pair midpoints + ADC: ``(gaps_measured_m (5,), in_range (5,))``,
    each clipped to ``[sensor_min, sensor_max]`` and quantised as ``kernels.sense`` does; with a
    sensor filter, the filtered readings ``y_f`` are what the ADC converts."""
    n, _, _, _, phi_s, _, _, _, _ = _views(params)
    _, filt, _ = extra_blocks(params)
    true = _modal_sum(phi_s, x, n) if filt < 0 else x[filt:filt + N_PAIRS].copy()
    lo = params[kn.P_SENSOR_MIN]
    hi = params[kn.P_SENSOR_MAX]
    measured = np.empty(N_PAIRS)
    in_range = np.empty(N_PAIRS, dtype=np.bool_)
    for c in range(N_PAIRS):
        in_range[c] = lo <= true[c] <= hi
        clipped = min(max(true[c], lo), hi)
        measured[c] = kn.quantise(clipped, params[kn.P_ADC_BITS], params[kn.P_ADC_SPAN])[0]
    return measured, in_range


_integrate = kn.make_step(rhs_into, project)


@njit(cache=True)
def step(
    x: np.ndarray, applied: np.ndarray, force_n: float, dt_s: float, params: np.ndarray
) -> tuple[np.ndarray, int]:
    """One sample of ``dt_s`` with the 5 pair voltages held: ``(x_next, event_code)``.

    The RK4 substeps and projections are ``kernels.make_step``'s; the event compares the
    per-magnet :func:`plate_status` at the start and end of the sample (make_step's own
    code, which looks at ``x[0]`` as a gap, is discarded).
    """
    before = plate_status(x, params)
    x_next, _ = _integrate(x, applied, force_n, dt_s, params)
    return x_next, kn.event_code(before, plate_status(x_next, params))
