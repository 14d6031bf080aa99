"""The closed loop of a plant model and a linear controller as one compiled forced vector field.

Built from the plant's own numba kernels (``rhs(t, x, u, force_n, params)`` and its analytic
``jac -> (A, B, E)``) and the controller's continuous matrices, never from a copy of the equations.
Closed-loop state ``z = [x (n_p), xc (nc)]``; with ``e = C x - y_ref`` (gaps then currents)::

    du = Cc xc + Dc e,   u = u_ref + du,   x' = rhs(t, x, u, f),   xc' = Ac xc + By e + Bu du

and Jacobian ``[[A + B Dc C, B Cc], [(By + Bu Dc) C, Ac + Bu Cc]]``, force column ``[E; 0]``.
The command limits are not applied (the field must be smooth for shooting); :func:`pack` puts the
plant parameters and the matrices in one flat vector whose layout the kernels know from the dims.
"""

from __future__ import annotations

from collections.abc import Callable

import numba as nb
import numpy as np
from numpy.typing import NDArray

from maglev_experiments.simulation.orbits.errors import SystemDefinitionError

FloatArray = NDArray[np.float64]
Dims = tuple[int, int, int, int, int]  # n_p states, m commands, q outputs, nc controller states, n_pp params
_CACHE: dict[tuple[int, int, Dims], tuple[Callable, Callable]] = {}


def pack(
    plant_params: FloatArray,
    c: FloatArray,
    y_ref: FloatArray,
    u_ref: FloatArray,
    matrices: tuple[FloatArray, ...],
) -> FloatArray:
    """Flat parameter vector ``[plant_params, C, y_ref, u_ref, Ac, By, Bu, Cc, Dc]`` (row-major)."""
    parts = [
        np.asarray(plant_params, dtype=float).ravel(),
        np.asarray(c, dtype=float).ravel(),
        np.asarray(y_ref, dtype=float).ravel(),
        np.asarray(u_ref, dtype=float).ravel(),
    ]
    parts += [np.asarray(a, dtype=float).ravel() for a in matrices]
    return np.ascontiguousarray(np.concatenate(parts))


def dims_of(n_p: int, m: int, q: int, nc: int, n_pp: int) -> Dims:
    for name, value in (("n_states", n_p), ("n_commands", m), ("n_outputs", q)):
        if value < 1:
            raise SystemDefinitionError(name, f"must be >= 1, not {value}")
    return (n_p, m, q, nc, n_pp)


def closed_loop_kernels(rhs: Callable, jac: Callable, dims: Dims) -> tuple[Callable, Callable]:
    """njit ``field(t, z, force_n, p)`` and ``jac(t, z, force_n, p)`` of the closed loop (cached)."""
    key = (id(rhs), id(jac), dims)
    if key not in _CACHE:
        _CACHE[key] = _build(rhs, jac, dims)
    return _CACHE[key]


def _build(plant_rhs: Callable, plant_jac: Callable, dims: Dims) -> tuple[Callable, Callable]:
    n_p, m, q, nc, n_pp = dims
    o_c = n_pp
    o_yr = o_c + q * n_p
    o_ur = o_yr + q
    o_ac = o_ur + m
    o_by = o_ac + nc * nc
    o_bu = o_by + nc * q
    o_cc = o_bu + nc * m
    o_dc = o_cc + m * nc
    n = n_p + nc

    @nb.njit(cache=False)
    def command(z, p):
        """``w = [e (q), du (m), u (m)]``: error, command deviation and command at state ``z``."""
        w = np.empty(q + 2 * m)
        for i in range(q):
            acc = -p[o_yr + i]
            for j in range(n_p):
                acc += p[o_c + i * n_p + j] * z[j]
            w[i] = acc
        for i in range(m):
            acc = 0.0
            for j in range(nc):
                acc += p[o_cc + i * nc + j] * z[n_p + j]
            for j in range(q):
                acc += p[o_dc + i * q + j] * w[j]
            w[q + i] = acc
            w[q + m + i] = p[o_ur + i] + acc
        return w

    @nb.njit(cache=False)
    def field(t, z, force_n, p):
        w = command(z, p)
        out = np.empty(n)
        out[:n_p] = plant_rhs(t, z[:n_p], w[q + m :], force_n, p[:n_pp])
        for i in range(nc):
            acc = 0.0
            for j in range(nc):
                acc += p[o_ac + i * nc + j] * z[n_p + j]
            for j in range(q):
                acc += p[o_by + i * q + j] * w[j]
            for j in range(m):
                acc += p[o_bu + i * m + j] * w[q + j]
            out[n_p + i] = acc
        return out

    @nb.njit(cache=False)
    def gain(p, k, j):
        """``d du_k / d z_j``: ``(Dc C)[k, j]`` (plant state) or ``Cc[k, j - n_p]`` (controller state)."""
        if j >= n_p:
            return p[o_cc + k * nc + j - n_p]
        acc = 0.0
        for r in range(q):
            acc += p[o_dc + k * q + r] * p[o_c + r * n_p + j]
        return acc

    @nb.njit(cache=False)
    def jac(t, z, force_n, p):
        w = command(z, p)
        a, b, e = plant_jac(t, z[:n_p], w[q + m :], force_n, p[:n_pp])
        out = np.zeros((n + 1, n))  # last row: the force column (returned as a view)
        for k in range(m):
            for j in range(n):
                gkj = gain(p, k, j)
                if gkj != 0.0:
                    for i in range(n_p):
                        out[i, j] += b[i, k] * gkj
                    for i in range(nc):
                        out[n_p + i, j] += p[o_bu + i * m + k] * gkj
        for i in range(n_p):
            for j in range(n_p):
                out[i, j] += a[i, j]
            out[n, i] = e[i, 0]
        for i in range(nc):
            for r in range(q):
                byr = p[o_by + i * q + r]
                if byr != 0.0:
                    for j in range(n_p):
                        out[n_p + i, j] += byr * p[o_c + r * n_p + j]
            for j in range(nc):
                out[n_p + i, n_p + j] += p[o_ac + i * nc + j]
        return out[:n], out[n]

    return field, jac
