"""What every compiled flow of a forced system shares, whatever its integration method.

:class:`FlowKernels` is the interface (``flow``, ``flow_var``, ``sweep``, ``trajectory``) that the
methods build (:mod:`.integrate` RK4, :mod:`.sdirk` SDIRK3, :mod:`.sampled` the sampled-data loop);
:func:`sweep_and_trajectory` derives the brute-force sweep and the dense trajectory from any ``flow``;
:func:`extremes` tracks the observed state's extremes along a flow.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numba as nb
import numpy as np

from maglev_plant.jit_cache import cached_njit

TWO_PI = 2.0 * math.pi


class FlowKernels(NamedTuple):
    """Compiled kernels of one forced system (all arguments positional, SI units).

    ``flow(z0, s0, s1, nsteps, period_s, f0_n, p, obs) -> (z1, obs_max, obs_min)``;
    ``flow_var(...) -> (z1, Phi (n, n), dz1_dT (n,), dz1_df0 (n,), obs_max, obs_min)``;
    ``sweep(z0, freqs_hz, f0_n, p, steps_per_period (nf,), n_transient, n_record, obs, obs_ref)
    -> (poincare (nf, n_record, n), peak (nf, n_record), ok (nf,), z_last)``;
    ``trajectory(z0, s0, n_periods, steps_per_period, period_s, f0_n, p) -> states (N+1, n)``.
    ``obs`` is the index of the observed state whose extremes along the flow are returned.
    """

    flow: Callable
    flow_var: Callable
    sweep: Callable
    trajectory: Callable


@nb.njit(cache=True)
def extremes(a, b, c, omax, omin):
    """Update the running extremes with sample ``c``; a local extremum at ``b`` (between ``a`` and ``c``,
    equally spaced) is refined to the vertex of the parabola through the three samples (O(h^3))."""
    omax = max(omax, c)
    omin = min(omin, c)
    curv = a - 2.0 * b + c
    if curv != 0.0 and ((b >= a and b >= c) or (b <= a and b <= c)):
        vertex = b - (c - a) ** 2 / (8.0 * curv)
        omax = max(omax, vertex)
        omin = min(omin, vertex)
    return omax, omin


def sweep_and_trajectory(flow: Callable) -> tuple[Callable, Callable]:
    """The brute-force ``sweep`` and the dense ``trajectory`` kernels of any compiled ``flow``."""

    @cached_njit
    def sweep(z0, freqs_hz, f0_n, p, steps_per_period, n_transient, n_record, obs, obs_ref):
        """Stepped sweep with carried state; ``steps_per_period`` (nf,) integer steps at each frequency."""
        n = z0.size
        nf = freqs_hz.size
        poincare = np.full((nf, n_record, n), np.nan)
        peak = np.full((nf, n_record), np.nan)
        ok = np.zeros(nf, dtype=np.bool_)
        z = z0.copy()
        for i in range(nf):
            period_s = 1.0 / freqs_hz[i]
            good = True
            for _ in range(n_transient):
                z, _a, _b = flow(z, 0.0, 1.0, steps_per_period[i], period_s, f0_n, p, obs)
                if not np.all(np.isfinite(z)):
                    good = False
                    break
            if good:
                for j in range(n_record):
                    z, omax, omin = flow(z, 0.0, 1.0, steps_per_period[i], period_s, f0_n, p, obs)
                    if not np.all(np.isfinite(z)):
                        good = False
                        break
                    poincare[i, j, :] = z
                    peak[i, j] = max(abs(omax - obs_ref), abs(omin - obs_ref))
            ok[i] = good
            if not good:  # the carried state diverged: restart the next frequency from z0
                poincare[i, :, :] = np.nan
                peak[i, :] = np.nan
                z = z0.copy()
        return poincare, peak, ok, z

    @cached_njit
    def trajectory(z0, s0, n_periods, steps_per_period, period_s, f0_n, p):
        n = z0.size
        out = np.empty((n_periods * steps_per_period + 1, n))
        out[0, :] = z0
        z = z0.copy()
        for k in range(n_periods * steps_per_period):
            s = s0 + k / steps_per_period
            z, _a, _b = flow(z, s, s + 1.0 / steps_per_period, 1, period_s, f0_n, p, 0)
            out[k + 1, :] = z
        return out

    return sweep, trajectory
