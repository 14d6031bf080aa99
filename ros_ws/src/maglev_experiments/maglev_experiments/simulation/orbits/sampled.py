"""Sampled-data closed loop: the controller node's discrete law with the command held between samples.

State at the sample instants ``z_k = [x_k (n_p), xc_k (nd)]``. Per sample::

    e_k = C x_k - y_ref,   du_k = Cd xc_k + Dd e_k,   u_k = u_ref + du_k   (held over the sample)
    x_{k+1} = plant flow over the sample (RK4, ``n_sub`` substeps, forcing f0 cos(2 pi t / T))
    xc_{k+1} = Ad xc_k + Byd e_k + Bud du_k

Choice for forced orbits (documented, see :meth:`~.system.ForcedSystem.steps_per_period_at`): a
T-periodic orbit of a sampled loop needs T to be a whole number of samples, so a forcing period
``T`` uses ``N = round(T / dt_s)`` samples of ``T / N`` s (within ``dt_s / (2 N)`` of the node's
period) with the discrete matrices designed at ``dt_s``. Continuation in frequency is then smooth
between the frequencies where ``N`` changes and jumps (by at most that relative period change) there.
Brute-force diagrams use the same snapped sample period, so both agree orbit for orbit.

The "steps" of these kernels are samples; derivatives are those of the sampled map (the plant's
variational equations with ``dx/du`` for the held command, chained through the controller update).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from maglev_control.kernel import block_offsets
from maglev_experiments.simulation.orbits.closed_loop import Dims, loop_law
from maglev_experiments.simulation.orbits.flow import TWO_PI, FlowKernels, extremes, sweep_and_trajectory
from maglev_experiments.simulation.orbits.system import ForcedSystem, forced_response_scale
from maglev_plant.jit_cache import cached_njit

FloatArray = NDArray[np.float64]
_CACHE: dict[tuple[int, int, Dims], FlowKernels] = {}


def sampled_kernels(rhs: Callable, jac: Callable, dims: Dims) -> FlowKernels:
    """Compiled sampled-data kernels for plant ``rhs``/``jac`` and dims (cached). The parameter vector is
    :func:`.closed_loop.pack` of the discrete form, then the number of RK4 substeps per sample."""
    key = (id(rhs), id(jac), dims)
    if key not in _CACHE:
        _CACHE[key] = _build(rhs, jac, dims)
    return _CACHE[key]


def _build(plant_rhs: Callable, plant_jac: Callable, dims: Dims) -> FlowKernels:
    n_p, m, q, nd, n_pp = dims
    o_ctrl = n_pp + q * n_p
    # the discrete form packed by pack_controller; the substep count follows it (o_nsub)
    o_by, o_bu, o_cd, o_dd, o_yr, *_, o_nsub = (o_ctrl + o for o in block_offsets(nd, q, m))
    n = n_p + nd
    law = loop_law(dims)

    @cached_njit
    def plant_flow(x, u, s0, hs, nsub, period_s, f0_n, pp, obs, omax, omin, om, o1):
        """RK4 of the plant over phase ``[s0, s0 + hs]`` with ``u`` held; running extremes of ``x[obs]``."""
        h = hs / nsub
        for k in range(nsub):
            s = s0 + k * h
            k1 = period_s * plant_rhs(period_s * s, x, u, f0_n * math.cos(TWO_PI * s), pp)
            sm = s + 0.5 * h
            fm = f0_n * math.cos(TWO_PI * sm)
            k2 = period_s * plant_rhs(period_s * sm, x + 0.5 * h * k1, u, fm, pp)
            k3 = period_s * plant_rhs(period_s * sm, x + 0.5 * h * k2, u, fm, pp)
            k4 = period_s * plant_rhs(
                period_s * (s + h), x + h * k3, u, f0_n * math.cos(TWO_PI * (s + h)), pp
            )
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if obs < n_p:
                o0, o1 = o1, x[obs]
                omax, omin = extremes(om, o0, o1, omax, omin)
                om = o0
        return x, omax, omin, om, o1

    @cached_njit
    def flow(z0, s0, s1, nsteps, period_s, f0_n, p, obs):
        hs = (s1 - s0) / nsteps
        nsub = int(p[o_nsub])
        z = z0.copy()
        omax = z[obs]
        omin = z[obs]
        om = np.nan
        o1 = z[obs]
        for k in range(nsteps):
            _, _, u, xc = law(z, p)
            x, omax, omin, om, o1 = plant_flow(
                z[:n_p], u, s0 + k * hs, hs, nsub, period_s, f0_n, p[:n_pp], obs, omax, omin, om, o1
            )
            z = np.concatenate((x, xc))
        return z, omax, omin

    @cached_njit
    def plant_var(x, u, s, period_s, f0_n, pp):
        """Derivative of the plant's augmented state ``[x | dx/dx0 | dx/du | dx/dT | dx/df0]``."""
        c = math.cos(TWO_PI * s)
        a, b, e = plant_jac(period_s * s, x[:, 0], u, f0_n * c, pp)
        fx = plant_rhs(period_s * s, x[:, 0], u, f0_n * c, pp)
        d = np.empty_like(x)
        d[:, 0] = period_s * fx
        d[:, 1:] = period_s * (a @ np.ascontiguousarray(x[:, 1:]))
        d[:, 1 + n_p : 1 + n_p + m] += period_s * b
        d[:, 1 + n_p + m] += fx
        d[:, 2 + n_p + m] += period_s * e[:, 0] * c
        return d

    @cached_njit
    def flow_var(z0, s0, s1, nsteps, period_s, f0_n, p, obs):
        hs = (s1 - s0) / nsteps
        nsub = int(p[o_nsub])
        h = hs / nsub
        z = z0.copy()
        big = np.zeros((n, n + 2))  # [Phi | dz/dT | dz/df0] of the whole flow
        for i in range(n):
            big[i, i] = 1.0
        c_mat = p[n_pp:o_ctrl].reshape(q, n_p)
        cd = p[o_cd:o_dd].reshape(m, nd)
        dd = p[o_dd:o_yr].reshape(m, q)
        ad = p[o_ctrl:o_by].reshape(nd, nd)
        byd = p[o_by:o_bu].reshape(nd, q)
        bud = p[o_bu:o_cd].reshape(nd, m)
        g = np.zeros((m, n))  # d du / d z
        g[:, :n_p] = dd @ c_mat
        g[:, n_p:] = cd
        omax = z[obs]
        omin = z[obs]
        om = np.nan
        o1 = z[obs]
        for k in range(nsteps):
            _, _, u, xc = law(z, p)
            y = np.zeros((n_p, 3 + n_p + m))
            y[:, 0] = z[:n_p]
            for i in range(n_p):
                y[i, 1 + i] = 1.0
            for j in range(nsub):
                s = s0 + k * hs + j * h
                k1 = plant_var(y, u, s, period_s, f0_n, p[:n_pp])
                k2 = plant_var(y + 0.5 * h * k1, u, s + 0.5 * h, period_s, f0_n, p[:n_pp])
                k3 = plant_var(y + 0.5 * h * k2, u, s + 0.5 * h, period_s, f0_n, p[:n_pp])
                k4 = plant_var(y + h * k3, u, s + h, period_s, f0_n, p[:n_pp])
                y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                if obs < n_p:
                    o0, o1 = o1, y[obs, 0]
                    omax, omin = extremes(om, o0, o1, omax, omin)
                    om = o0
            jk = np.zeros((n, n))  # the sampled map's Jacobian
            gam = y[:, 1 + n_p : 1 + n_p + m].copy()
            jk[:n_p, :n_p] = y[:, 1 : 1 + n_p]
            jk[:n_p, :] += gam @ g
            jk[n_p:, :n_p] = byd @ c_mat
            jk[n_p:, n_p:] = ad
            jk[n_p:, :] += bud @ g
            big = jk @ big
            big[:n_p, n] += y[:, 1 + n_p + m]
            big[:n_p, n + 1] += y[:, 2 + n_p + m]
            z = np.concatenate((y[:, 0].copy(), xc))
        return z, big[:, :n].copy(), big[:, n].copy(), big[:, n + 1].copy(), omax, omin

    return FlowKernels(flow, flow_var, *sweep_and_trajectory(flow))


def sampled_system(
    spec: Any,
    kern: Any,
    lin: Any,
    ctrl: Any,
    dims: Dims,
    p0: FloatArray,
    z_eq: FloatArray,
    setters: Mapping[str, Callable[[float], FloatArray]],
    values: Mapping[str, float],
) -> Any:
    """The sampled-data :class:`~.system.ForcedSystem` of a loop spec (from :func:`.maglev.build_loop`)."""
    ac, by, bu, cc, dc = ctrl.continuous_matrices()  # sizes from the continuous loop (scales only)
    a_cl = np.block([[lin.A + lin.B @ dc @ lin.C, lin.B @ cc], [(by + bu @ dc) @ lin.C, ac + bu @ cc]])
    e_cl = np.concatenate([lin.E[:, 0], np.zeros(ac.shape[0])])
    scale_p = forced_response_scale(a_cl, e_cl, max(spec.f0_n, 1e-3))[: lin.n_states]
    nd = dims[3]
    scale_c = np.full(nd, max(float(np.max(np.abs(ctrl.Dd @ lin.C) @ scale_p)), 1e-9))  # command units
    scale = np.concatenate([scale_p, scale_c])
    nsub = float(max(1, math.ceil(spec.dt_s / spec.substep_s - 1e-9)))

    def extend(p: FloatArray) -> FloatArray:
        return np.append(p, nsub)  # the substep count rides at the end of p

    def extended(set_p: Callable[[float], FloatArray]) -> Callable[[float], FloatArray]:
        return lambda v: extend(set_p(v))

    return ForcedSystem(
        name=f"{spec.model}+{spec.controller}@{spec.dt_s:g}s",
        kernels=sampled_kernels(kern.rhs, kern.jac, dims),
        params=extend(p0),
        state_names=(*lin.state_names, *(f"controller_{i}" for i in range(nd))),
        z_eq=z_eq,
        obs_index=0,
        obs_ref=float(ctrl.y_ref[0]),
        state_scale=scale,
        f0_n=spec.f0_n,
        param_setters={k: extended(f) for k, f in setters.items()},
        param_values=values,
        sample_period_s=spec.dt_s,
    )
