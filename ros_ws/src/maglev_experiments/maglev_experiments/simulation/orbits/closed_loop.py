"""The closed loop of a plant model and a linear controller as compiled kernels, in both forms.

Built from the plant's own numba kernels (``rhs(t, x, u, force_n, params)`` and its analytic
``jac -> (A, B, E)``) and the controller's own kernels (:mod:`maglev_control.kernel`:
``controller_output`` and ``controller_update`` over :func:`~maglev_control.kernel.pack_controller`'s
layout), never from a copy of the equations. Closed-loop state ``z = [x (n_p), xc (nc)]``; the
controller reads ``y = C x`` (gaps then currents) and commands ``u = u_ref + du``.

Continuous form (:func:`closed_loop_kernels`, matrices ``Ac..Dc``)::

    du = Cc xc + Dc e,   x' = rhs(t, x, u, f),   xc' = Ac xc + By e + Bu du,   e = y - y_ref

with Jacobian ``[[A + B Dc C, B Cc], [(By + Bu Dc) C, Ac + Bu Cc]]`` and force column ``[E; 0]``.
The sampled form (:mod:`.sampled`, matrices ``Ad..Dd``) holds ``u`` over a sample and steps ``xc``
with the same two kernels. The command limits are not applied (the field must be smooth for
shooting: ``pack_controller(..., limits=False)``).

Parameter vector (:func:`pack`): ``[plant params (n_pp), C (q*n_p), controller params]``; the
kernels find the blocks from the dims (:data:`Dims`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from maglev_control.kernel import ControllerKernelData, block_offsets, controller_output, controller_update
from maglev_experiments.simulation.orbits.errors import SystemDefinitionError
from maglev_plant.jit_cache import cached_njit

FloatArray = NDArray[np.float64]
Dims = tuple[int, int, int, int, int]  # n_p states, m commands, q outputs, nc controller states, n_pp params
_CACHE: dict[tuple[int, int, Dims], tuple[Callable, Callable]] = {}


def pack(plant_params: FloatArray, c: FloatArray, controller: ControllerKernelData) -> FloatArray:
    """Flat parameter vector ``[plant_params, C (row-major), controller.params]``."""
    parts = [np.asarray(plant_params, dtype=float).ravel(), np.asarray(c, dtype=float).ravel(), controller.params]
    return np.ascontiguousarray(np.concatenate(parts))


def dims_of(n_p: int, m: int, q: int, nc: int, n_pp: int) -> Dims:
    """The :data:`Dims` of a loop, checked."""
    for name, value in (("n_states", n_p), ("n_commands", m), ("n_outputs", q)):
        if value < 1:
            raise SystemDefinitionError(name, f"must be >= 1, not {value}")
    return (n_p, m, q, nc, n_pp)


def loop_law(dims: Dims) -> Callable:
    """njit ``law(z, p) -> (y, du, u, xc_out)``: the controller's outputs, command and
    ``controller_update`` (next state or derivative, by the packed form) at loop state ``z``."""
    n_p, m, q, nc, n_pp = dims
    o_ctrl = n_pp + q * n_p

    @cached_njit
    def law(z, p):
        y = np.empty(q)
        for i in range(q):
            acc = 0.0
            for j in range(n_p):
                acc += p[n_pp + i * n_p + j] * z[j]
            y[i] = acc
        ctrl = p[o_ctrl:]
        xc = z[n_p:]
        du = np.empty(m)
        u = np.empty(m)
        saturated = np.empty(m, dtype=np.bool_)
        controller_output(ctrl, nc, q, m, xc, y, du, u, saturated)
        out = np.empty(nc)
        controller_update(ctrl, nc, q, m, xc, y, du, out)
        return y, du, u, out

    return law


def closed_loop_kernels(rhs: Callable, jac: Callable, dims: Dims) -> tuple[Callable, Callable]:
    """njit ``field(t, z, force_n, p)`` and ``jac(t, z, force_n, p)`` of the continuous loop (cached)."""
    key = (id(rhs), id(jac), dims)
    if key not in _CACHE:
        _CACHE[key] = _build(rhs, jac, dims)
    return _CACHE[key]


def _build(plant_rhs: Callable, plant_jac: Callable, dims: Dims) -> tuple[Callable, Callable]:
    n_p, m, q, nc, n_pp = dims
    o_ctrl = n_pp + q * n_p
    o_by, o_bu, o_cc, o_dc, *_ = (o_ctrl + o for o in block_offsets(nc, q, m))
    n = n_p + nc
    law = loop_law(dims)

    @cached_njit
    def field(t, z, force_n, p):
        _, _, u, xc_rate = law(z, p)
        out = np.empty(n)
        out[:n_p] = plant_rhs(t, z[:n_p], u, force_n, p[:n_pp])
        out[n_p:] = xc_rate
        return out

    @cached_njit
    def gain(p, k, j):
        """``d du_k / d z_j``: ``(Dc C)[k, j]`` (plant state) or ``Cc[k, j - n_p]`` (controller state)."""
        if j >= n_p:
            return p[o_cc + k * nc + j - n_p]
        acc = 0.0
        for r in range(q):
            acc += p[o_dc + k * q + r] * p[n_pp + r * n_p + j]
        return acc

    @cached_njit
    def jac(t, z, force_n, p):
        _, _, u, _ = law(z, p)
        a, b, e = plant_jac(t, z[:n_p], u, force_n, p[:n_pp])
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
                        out[n_p + i, j] += byr * p[n_pp + r * n_p + j]
            for j in range(nc):
                out[n_p + i, n_p + j] += p[o_ctrl + i * nc + j]
        return out[:n], out[n]

    return field, jac
