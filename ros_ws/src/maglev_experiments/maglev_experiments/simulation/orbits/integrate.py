"""Compiled fixed-step RK4 flows of a harmonically forced system, with its variational equations.

A forced system is two numba ``njit`` kernels (see :class:`~maglev_experiments.simulation.orbits.system.ForcedSystem`):

- ``field(t_s, z, force_n, p) -> dz`` (n,), the vector field, time-invariant apart from the force;
- ``jac(t_s, z, force_n, p) -> (J (n, n), e (n,))`` with ``J = dfield/dz`` and ``e = dfield/dforce``.

Time is rescaled by the forcing period, ``t = T s``, so the forcing is ``f0 cos(2 pi s)`` whatever ``T``
and a k-periodic orbit lives on ``s in [0, k]``. The flow from ``s0`` to ``s1`` is integrated with the
classical RK4 tableau on ``nsteps`` equal steps, together with the monodromy ``Phi = dz1/dz0`` (n, n),
``dz1/dT`` (n,) and ``dz1/df0`` (n,). Because the same steps are used for the state and its
derivatives, ``Phi`` is the derivative of the discrete map up to O(h^4) and multiple shooting on a
mesh that partitions the same steps reproduces single shooting to round-off.

Kernels are built once per ``(field, jac)`` pair by :func:`flow_kernels` and cached.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from maglev_experiments.simulation.orbits.errors import UnknownNameError
from maglev_experiments.simulation.orbits.flow import TWO_PI, FlowKernels, extremes, sweep_and_trajectory
from maglev_experiments.simulation.orbits.sdirk import build_sdirk3
from maglev_plant.jit_cache import cached_njit

# RK4 (classical): nodes and weights
RK4_NODES = (0.0, 0.5, 0.5, 1.0)
RK4_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
# Real-axis stability limit |h lambda| of RK4: steps are chosen to stay well inside it.
RK4_REAL_STABILITY = 2.785


_CACHE: dict[tuple[int, int, str], FlowKernels] = {}
METHODS = ("rk4", "sdirk3")


def flow_kernels(field: Callable, jac: Callable, method: str = "rk4") -> FlowKernels:
    """Compiled flow kernels for the njit ``field`` and ``jac`` (built once per method, then cached).

    ``method``: ``"rk4"`` (explicit, for non-stiff fields; steps bounded by stability) or ``"sdirk3"``
    (L-stable implicit, :mod:`.sdirk`, for stiff closed loops).
    """
    if method not in METHODS:
        raise UnknownNameError(f"unknown integration method {method!r}; known: {', '.join(METHODS)}")
    key = (id(field), id(jac), method)
    if key not in _CACHE:
        if method == "rk4":
            _CACHE[key] = _build(field, jac)
        else:
            _CACHE[key] = build_sdirk3(field, jac)
    return _CACHE[key]


def _build(field: Callable, jac: Callable) -> FlowKernels:
    @cached_njit
    def flow(z0, s0, s1, nsteps, period_s, f0_n, p, obs):
        n = z0.size
        h = (s1 - s0) / nsteps
        z = z0.copy()
        tmp = np.empty(n)
        omax = z[obs]
        omin = z[obs]
        om = np.nan
        o1 = z[obs]
        for k in range(nsteps):
            s = s0 + k * h
            f = f0_n * math.cos(TWO_PI * s)
            k1 = field(period_s * s, z, f, p)
            for i in range(n):
                tmp[i] = z[i] + 0.5 * h * period_s * k1[i]
            sm = s + 0.5 * h
            f = f0_n * math.cos(TWO_PI * sm)
            k2 = field(period_s * sm, tmp, f, p)
            for i in range(n):
                tmp[i] = z[i] + 0.5 * h * period_s * k2[i]
            k3 = field(period_s * sm, tmp, f, p)
            for i in range(n):
                tmp[i] = z[i] + h * period_s * k3[i]
            se = s + h
            k4 = field(period_s * se, tmp, f0_n * math.cos(TWO_PI * se), p)
            w = period_s * h / 6.0
            for i in range(n):
                z[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            o0, o1 = o1, z[obs]
            omax, omin = extremes(om, o0, o1, omax, omin)
            om = o0
        return z, omax, omin

    @cached_njit
    def stage(s, y, dy, n, period_s, f0_n, p):
        """Derivative ``dy`` of the packed ``y = [z, Phi (row-major), dz/dT, dz/df0]`` at phase ``s``."""
        c = math.cos(TWO_PI * s)
        z = y[:n]
        fz = field(period_s * s, z, f0_n * c, p)
        jz, ef = jac(period_s * s, z, f0_n * c, p)
        for i in range(n):
            dy[i] = period_s * fz[i]
            for j in range(n + 2):  # columns of Phi, then dz/dT, then dz/df0
                acc = 0.0
                for q in range(n):
                    acc += jz[i, q] * y[n + q * (n + 2) + j]
                dy[n + i * (n + 2) + j] = period_s * acc
            dy[n + i * (n + 2) + n] += fz[i]
            dy[n + i * (n + 2) + n + 1] += period_s * ef[i] * c

    @cached_njit
    def flow_var(z0, s0, s1, nsteps, period_s, f0_n, p, obs):
        n = z0.size
        size = n + n * (n + 2)
        h = (s1 - s0) / nsteps
        y = np.zeros(size)  # z, then the n x (n + 2) block [Phi | dz/dT | dz/df0]
        y[:n] = z0
        for i in range(n):
            y[n + i * (n + 2) + i] = 1.0
        k1 = np.empty(size)
        k2 = np.empty(size)
        k3 = np.empty(size)
        k4 = np.empty(size)
        tmp = np.empty(size)
        omax = z0[obs]
        omin = z0[obs]
        om = np.nan
        o1 = z0[obs]
        for k in range(nsteps):
            s = s0 + k * h
            stage(s, y, k1, n, period_s, f0_n, p)
            for i in range(size):
                tmp[i] = y[i] + 0.5 * h * k1[i]
            stage(s + 0.5 * h, tmp, k2, n, period_s, f0_n, p)
            for i in range(size):
                tmp[i] = y[i] + 0.5 * h * k2[i]
            stage(s + 0.5 * h, tmp, k3, n, period_s, f0_n, p)
            for i in range(size):
                tmp[i] = y[i] + h * k3[i]
            stage(s + h, tmp, k4, n, period_s, f0_n, p)
            w = h / 6.0
            for i in range(size):
                y[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            o0, o1 = o1, y[obs]
            omax, omin = extremes(om, o0, o1, omax, omin)
            om = o0
        block = y[n:].reshape(n, n + 2)
        return (y[:n].copy(), block[:, :n].copy(), block[:, n].copy(), block[:, n + 1].copy(), omax, omin)

    return FlowKernels(flow, flow_var, *sweep_and_trajectory(flow))
