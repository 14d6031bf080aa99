"""L-stable SDIRK3 flows (Alexander 1977, 3 stages, order 3, stiffly accurate) with the exact
derivatives of the discrete map, for stiff closed loops (e.g. a PD whose derivative filter is 1 us).

Same kernel contract as :mod:`.integrate` (``FlowKernels``). Stage ``i`` solves
``Y_i = z + h sum_j a_ij K_j`` with ``K = T field(T s, Y, f0 cos(2 pi s))`` by Newton with the matrix
``I - h gamma T J``; the derivatives ``[Phi | dz/dT | dz/df0]`` follow the same stages with ``J``
taken at the converged ``Y_i``, so the monodromy is the derivative of the discrete map (to the stage
solver's tolerance) and Newton shooting converges quadratically. ``R(inf) = 0``: a stiff mode is
damped, never mirrored onto a spurious multiplier near -1.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba as nb
import numpy as np

from maglev_experiments.simulation.orbits.flow import TWO_PI, FlowKernels, extremes, sweep_and_trajectory
from maglev_plant.jit_cache import cached_njit

GAMMA = 0.435866521508459  # root of x^3 - 3x^2 + 3x/2 - 1/6 in (1/6, 1/2): L-stable, order 3
A21 = 0.5 * (1.0 - GAMMA)
B1 = -1.5 * GAMMA**2 + 4.0 * GAMMA - 0.25
B2 = 1.5 * GAMMA**2 - 5.0 * GAMMA + 1.25
NODES = (GAMMA, 0.5 * (1.0 + GAMMA), 1.0)
STAGE_TOL = 1e-13  # relative Newton increment that ends a stage solve
STAGE_MAX_ITER = 8
STAGE_FLOOR = 1e-12  # absolute floor (state units) of the relative stage tolerance


@nb.njit(cache=True)
def lu_factor(m, lu, piv):
    """LU with partial pivoting of the small square ``m`` into ``lu`` and ``piv`` (no allocation)."""
    n = m.shape[0]
    for i in range(n):
        piv[i] = i
        for j in range(n):
            lu[i, j] = m[i, j]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(lu[i, k]) > abs(lu[p, k]):
                p = i
        if p != k:
            for j in range(n):
                lu[k, j], lu[p, j] = lu[p, j], lu[k, j]
            piv[k], piv[p] = piv[p], piv[k]
        for i in range(k + 1, n):
            lu[i, k] /= lu[k, k]
            for j in range(k + 1, n):
                lu[i, j] -= lu[i, k] * lu[k, j]


@nb.njit(cache=True)
def lu_solve(lu, piv, b, x):
    """Solve ``A x = b`` (b, x of shape (n, r)) with the factors of :func:`lu_factor`."""
    n, r = b.shape
    for i in range(n):
        for j in range(r):
            x[i, j] = b[piv[i], j]
    for i in range(n):
        for k in range(i):
            f = lu[i, k]
            if f != 0.0:
                for j in range(r):
                    x[i, j] -= f * x[k, j]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            f = lu[i, k]
            if f != 0.0:
                for j in range(r):
                    x[i, j] -= f * x[k, j]
        for j in range(r):
            x[i, j] /= lu[i, i]


def build_sdirk3(field: Callable, jac: Callable) -> FlowKernels:
    """SDIRK3 kernels for the njit ``field`` and ``jac``."""

    @cached_njit
    def newton_matrix(s, y, hg, period_s, f0_n, p, lu, piv):
        """Factor ``I - hg T J(y)`` into ``lu``/``piv``; return ``J`` and the force column."""
        jz, ef = jac(period_s * s, y, f0_n * math.cos(TWO_PI * s), p)
        n = y.size
        c = -hg * period_s
        for i in range(n):
            for j in range(n):
                lu[i, j] = c * jz[i, j]
            lu[i, i] += 1.0
        lu_factor(lu, lu, piv)
        return jz, ef

    @cached_njit
    def stage(s, base, y, kv, hg, lu, piv, period_s, f0_n, p, g, dy):
        """Solve ``Y = base + hg T field(Y)`` in place (``y`` holds the guess); ``kv = (Y - base) / hg``."""
        n = base.size
        f = f0_n * math.cos(TWO_PI * s)
        last = np.inf
        for _ in range(STAGE_MAX_ITER):
            fy = field(period_s * s, y, f, p)
            for i in range(n):
                g[i, 0] = base[i] + hg * period_s * fy[i] - y[i]
            lu_solve(lu, piv, g, dy)
            size = 0.0
            for i in range(n):
                y[i] += dy[i, 0]
                size = max(size, abs(dy[i, 0]) / (abs(y[i]) + STAGE_FLOOR))
            if size < STAGE_TOL or size > 0.5 * last:  # converged, or no longer contracting (round-off)
                break
            last = size
        for i in range(n):
            kv[i] = (y[i] - base[i]) / hg

    @cached_njit
    def flow(z0, s0, s1, nsteps, period_s, f0_n, p, obs):
        n = z0.size
        h = (s1 - s0) / nsteps
        hg = h * GAMMA
        z = z0.copy()
        y1, y2, k1, k2, base = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        k3 = np.zeros(n)
        lu = np.empty((n, n))
        piv = np.empty(n, dtype=np.int64)
        g = np.empty((n, 1))
        dy = np.empty((n, 1))
        omax = z[obs]
        omin = z[obs]
        om = np.nan
        o1 = z[obs]
        for k in range(nsteps):
            s = s0 + k * h
            newton_matrix(s, z, hg, period_s, f0_n, p, lu, piv)
            for i in range(n):
                y1[i] = z[i] + hg * k3[i]  # predictor from the last stage slope (k3 = 0 at the start)
            stage(s + NODES[0] * h, z, y1, k1, hg, lu, piv, period_s, f0_n, p, g, dy)
            for i in range(n):
                base[i] = z[i] + h * A21 * k1[i]
                y2[i] = base[i] + hg * k1[i]
            stage(s + NODES[1] * h, base, y2, k2, hg, lu, piv, period_s, f0_n, p, g, dy)
            for i in range(n):
                base[i] = z[i] + h * (B1 * k1[i] + B2 * k2[i])
                z[i] = base[i] + hg * k2[i]
            stage(s + h, base, z, k3, hg, lu, piv, period_s, f0_n, p, g, dy)
            o0, o1 = o1, z[obs]
            omax, omin = extremes(om, o0, o1, omax, omin)
            om = o0
        return z, omax, omin

    @cached_njit
    def derivative(s, y, kv, rhs, hg, period_s, f0_n, p, lu, piv, dy, dk):
        """Stage derivative at converged ``Y``: ``dY = M^-1 (rhs + hg X)``, ``dK = T J dY + X``
        (``X`` = explicit dK/dT, dK/df0 columns; ``rhs`` is overwritten); refactors ``lu`` at ``Y``."""
        n = y.size
        jz, ef = newton_matrix(s, y, hg, period_s, f0_n, p, lu, piv)
        c = math.cos(TWO_PI * s)
        for i in range(n):
            rhs[i, n] += hg * kv[i] / period_s
            rhs[i, n + 1] += hg * period_s * ef[i] * c
        lu_solve(lu, piv, rhs, dy)
        for i in range(n):
            for j in range(n + 2):
                dk[i, j] = 0.0
            dk[i, n] = kv[i] / period_s
            dk[i, n + 1] = period_s * ef[i] * c
            for q in range(n):
                jq = period_s * jz[i, q]
                if jq != 0.0:
                    for j in range(n + 2):
                        dk[i, j] += jq * dy[q, j]

    @cached_njit
    def flow_var(z0, s0, s1, nsteps, period_s, f0_n, p, obs):
        n = z0.size
        h = (s1 - s0) / nsteps
        hg = h * GAMMA
        z = z0.copy()
        y1, y2, k1, k2, base = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        k3 = np.zeros(n)
        d = np.zeros((n, n + 2))
        for i in range(n):
            d[i, i] = 1.0
        dy1, dy2 = np.empty((n, n + 2)), np.empty((n, n + 2))
        dk1, dk2 = np.empty((n, n + 2)), np.empty((n, n + 2))
        rhs = np.empty((n, n + 2))
        lu = np.empty((n, n))
        piv = np.empty(n, dtype=np.int64)
        g = np.empty((n, 1))
        dy = np.empty((n, 1))
        omax = z[obs]
        omin = z[obs]
        om = np.nan
        o1 = z[obs]
        newton_matrix(s0, z, hg, period_s, f0_n, p, lu, piv)
        for k in range(nsteps):
            s = s0 + k * h
            for i in range(n):
                y1[i] = z[i] + hg * k3[i]
            stage(s + NODES[0] * h, z, y1, k1, hg, lu, piv, period_s, f0_n, p, g, dy)
            rhs[:, :] = d
            derivative(s + NODES[0] * h, y1, k1, rhs, hg, period_s, f0_n, p, lu, piv, dy1, dk1)
            for i in range(n):
                base[i] = z[i] + h * A21 * k1[i]
                y2[i] = base[i] + hg * k1[i]
            stage(s + NODES[1] * h, base, y2, k2, hg, lu, piv, period_s, f0_n, p, g, dy)
            for i in range(n):
                for j in range(n + 2):
                    rhs[i, j] = d[i, j] + h * A21 * dk1[i, j]
            derivative(s + NODES[1] * h, y2, k2, rhs, hg, period_s, f0_n, p, lu, piv, dy2, dk2)
            for i in range(n):
                base[i] = z[i] + h * (B1 * k1[i] + B2 * k2[i])
                z[i] = base[i] + hg * k2[i]
            stage(s + h, base, z, k3, hg, lu, piv, period_s, f0_n, p, g, dy)
            for i in range(n):
                for j in range(n + 2):
                    rhs[i, j] = d[i, j] + h * (B1 * dk1[i, j] + B2 * dk2[i, j])
            derivative(s + h, z, k3, rhs, hg, period_s, f0_n, p, lu, piv, d, dk1)
            o0, o1 = o1, z[obs]
            omax, omin = extremes(om, o0, o1, omax, omin)
            om = o0
        return z, d[:, :n].copy(), d[:, n].copy(), d[:, n + 1].copy(), omax, omin

    return FlowKernels(flow, flow_var, *sweep_and_trajectory(flow))
