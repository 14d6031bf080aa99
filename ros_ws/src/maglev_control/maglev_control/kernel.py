"""The per-sample controller update as a numba kernel over one flat parameter array.

The kernel is what :class:`maglev_control.runtime.ControllerRuntime` calls, and what a compiled
runner calls in its own ``@njit`` loop::

    data = pack_controller(controller)
    xc = np.zeros(data.n_states); work = np.empty(data.work_size)
    command = np.empty(data.n_inputs); saturated = np.empty(data.n_inputs, dtype=np.bool_)
    controller_step(data.params, data.n_states, data.n_outputs, data.n_inputs,
                    xc, y, work, command, saturated)   # updates xc in place

Every sum is an explicit loop in a fixed order, starting from 0.0 (no BLAS, no fastmath), so
the result is bitwise repeatable and equal to the same loops run by the Python interpreter
(``controller_step.py_func``).

Layout of ``params`` (row-major blocks): ``Ad`` (nd*nd), ``Byd`` (nd*p), ``Bud`` (nd*m),
``Cd`` (m*nd), ``Dd`` (m*p), ``y_ref`` (p), ``u_ref`` (m), ``du_min``, ``du_max`` (m each,
``command_min/max - u_ref``), ``command_min``, ``command_max`` (m each).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from maglev_control.controller import FloatArray, LinearController


@dataclass(frozen=True, eq=False)
class ControllerKernelData:
    """Flat parameters of one controller and the sizes the kernel needs."""

    params: FloatArray
    n_states: int
    n_outputs: int
    n_inputs: int

    @property
    def work_size(self) -> int:
        """Length of the scratch array: ``n_states + n_inputs``."""
        return self.n_states + self.n_inputs


def pack_controller(controller: LinearController) -> ControllerKernelData:
    """Flatten the discrete form of ``controller`` into the kernel's parameter layout."""
    c = controller
    blocks = [
        c.Ad, c.Byd, c.Bud, c.Cd, c.Dd, c.y_ref, c.u_ref,
        c.command_min - c.u_ref, c.command_max - c.u_ref, c.command_min, c.command_max,
    ]
    params = np.ascontiguousarray(np.concatenate([np.asarray(b, dtype=np.float64).ravel() for b in blocks]))
    params.setflags(write=False)
    return ControllerKernelData(params, c.n_states, c.n_outputs, c.n_inputs)


@numba.njit(cache=True)
def controller_step(params, nc, p, m, xc, y, work, command, saturated):
    """One sample of the discrete law; writes ``command`` (m,), ``saturated`` (m,), updates ``xc``.

    Parameters
    ----------
    params : (N,) float64
        From :func:`pack_controller`.
    nc, p, m : int
        Controller order, number of outputs, number of commands.
    xc : (nc,) float64
        Controller state at this sample; replaced by the state at the next sample.
    y : (p,) float64
        Measured outputs (gaps m, then currents A), absolute values.
    work : (nc + m,) float64
        Scratch space.
    command : (m,) float64
        Out: the command after the limits (A or V), absolute.
    saturated : (m,) bool
        Out: whether each command was clipped.
    """
    o_byd = nc * nc
    o_bud = o_byd + nc * p
    o_cd = o_bud + nc * m
    o_dd = o_cd + m * nc
    o_yr = o_dd + m * p
    o_ur = o_yr + p
    o_lo = o_ur + m
    o_hi = o_lo + m
    o_cmin = o_hi + m
    o_cmax = o_cmin + m
    for j in range(m):
        acc = 0.0
        for k in range(nc):
            acc += params[o_cd + j * nc + k] * xc[k]
        for i in range(p):
            acc += params[o_dd + j * p + i] * (y[i] - params[o_yr + i])
        if acc < params[o_lo + j]:
            work[nc + j] = params[o_lo + j]
            command[j] = params[o_cmin + j]
            saturated[j] = True
        elif acc > params[o_hi + j]:
            work[nc + j] = params[o_hi + j]
            command[j] = params[o_cmax + j]
            saturated[j] = True
        else:
            work[nc + j] = acc
            command[j] = params[o_ur + j] + acc
            saturated[j] = False
    for k in range(nc):
        acc = 0.0
        for q in range(nc):
            acc += params[k * nc + q] * xc[q]
        for i in range(p):
            acc += params[o_byd + k * p + i] * (y[i] - params[o_yr + i])
        for j in range(m):
            acc += params[o_bud + k * m + j] * work[nc + j]
        work[k] = acc
    for k in range(nc):
        xc[k] = work[k]
