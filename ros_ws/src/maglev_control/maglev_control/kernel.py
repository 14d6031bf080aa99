"""The controller update as numba kernels over one flat parameter array, in either form.

One layout serves the discrete form (what runs: the node, the runners, the trials, the sampled
orbits) and the continuous form (the continuous orbits and analysis)::

    du = C xc + D (y - y_ref), clipped to [du_min, du_max]     (controller_output)
    out = A xc + By (y - y_ref) + Bu du                        (controller_update)

``out`` is ``xc`` at the next sample in the discrete form and ``d xc / dt`` in the continuous one.
:func:`controller_step` is one sample of the discrete form; what a compiled loop calls::

    data = pack_controller(controller)
    xc = np.zeros(data.n_states); work = np.empty(data.work_size)
    command = np.empty(data.n_inputs); saturated = np.empty(data.n_inputs, dtype=np.bool_)
    controller_step(data.params, data.n_states, data.n_outputs, data.n_inputs,
                    xc, y, work, command, saturated)   # updates xc in place

Every sum is an explicit loop in a fixed order, starting from 0.0 (no BLAS, no fastmath), so
the result is bitwise repeatable and equal to the same loops run by the Python interpreter
(``controller_step.py_func``).

Layout of ``params`` (row-major blocks, :func:`block_offsets`): ``A`` (n*n), ``By`` (n*p),
``Bu`` (n*m), ``C`` (m*n), ``D`` (m*p), ``y_ref`` (p), ``u_ref`` (m), ``du_min``, ``du_max`` (m each,
``command_min/max - u_ref``), ``command_min``, ``command_max`` (m each); ``A..D`` are ``Ad..Dd`` or
``Ac..Dc`` by the form, and without limits (``limits=False``: a smooth field for shooting) the four
limit blocks are +-:data:`UNLIMITED`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np

from maglev_control.controller import FloatArray, LinearController
from maglev_control.errors import ControllerDimensionError

Form = Literal["discrete", "continuous"]
#: The limits packed with ``limits=False``: every finite command passes unclipped, and the packed
#: array stays finite (a forced system's parameter vector must be).
UNLIMITED = float(np.finfo(np.float64).max)
FORMS: tuple[str, ...] = ("discrete", "continuous")


@dataclass(frozen=True, eq=False)
class ControllerKernelData:
    """Flat parameters of one controller in one form and the sizes the kernels need."""

    params: FloatArray
    n_states: int
    n_outputs: int
    n_inputs: int
    form: Form = "discrete"

    @property
    def work_size(self) -> int:
        """Length of the scratch array of :func:`controller_step`: ``n_states + n_inputs``."""
        return self.n_states + self.n_inputs


def pack_controller(
    controller: LinearController, form: Form = "discrete", *, limits: bool = True
) -> ControllerKernelData:
    """Flatten ``controller`` in ``form`` (``"discrete"``: ``Ad..Dd``, ``"continuous"``: ``Ac..Dc``)
    into the kernels' layout; ``limits=False`` leaves every finite command unclipped."""
    if form not in FORMS:
        raise ControllerDimensionError("form", f"must be one of {FORMS}, not {form!r}")
    c = controller
    matrices = c.discrete_matrices() if form == "discrete" else c.continuous_matrices()
    unlimited = np.full(c.n_inputs, UNLIMITED)
    lo, hi = (c.command_min, c.command_max) if limits else (-unlimited, unlimited)
    blocks = [*matrices, c.y_ref, c.u_ref, lo - c.u_ref, hi - c.u_ref, lo, hi]
    params = np.ascontiguousarray(np.concatenate([np.asarray(b, dtype=np.float64).ravel() for b in blocks]))
    params.setflags(write=False)
    return ControllerKernelData(params, matrices[0].shape[0], c.n_outputs, c.n_inputs, form)


@numba.njit(cache=True, inline="always")
def block_offsets(nc, p, m):
    """Start of the blocks ``By, Bu, C, D, y_ref, u_ref, du_min, du_max, command_min, command_max``
    and the length of ``params`` (``A`` starts at 0), for order ``nc``, ``p`` outputs, ``m`` commands."""
    o_by = nc * nc
    o_bu = o_by + nc * p
    o_c = o_bu + nc * m
    o_d = o_c + m * nc
    o_yr = o_d + m * p
    o_ur = o_yr + p
    o_lo = o_ur + m
    o_hi = o_lo + m
    o_cmin = o_hi + m
    o_cmax = o_cmin + m
    return o_by, o_bu, o_c, o_d, o_yr, o_ur, o_lo, o_hi, o_cmin, o_cmax, o_cmax + m


@numba.njit(cache=True, inline="always")
def _output(params, nc, p, m, xc, y, du, du0, command, saturated):
    """:func:`controller_output` writing ``du`` from index ``du0`` on (no slice: a view per call
    costs a third of a sample's time in a compiled loop)."""
    _, _, o_c, o_d, o_yr, o_ur, o_lo, o_hi, o_cmin, o_cmax, _ = block_offsets(nc, p, m)
    for j in range(m):
        acc = 0.0
        for k in range(nc):
            acc += params[o_c + j * nc + k] * xc[k]
        for i in range(p):
            acc += params[o_d + j * p + i] * (y[i] - params[o_yr + i])
        if acc < params[o_lo + j]:
            du[du0 + j] = params[o_lo + j]
            command[j] = params[o_cmin + j]
            saturated[j] = True
        elif acc > params[o_hi + j]:
            du[du0 + j] = params[o_hi + j]
            command[j] = params[o_cmax + j]
            saturated[j] = True
        else:
            du[du0 + j] = acc
            command[j] = params[o_ur + j] + acc
            saturated[j] = False


@numba.njit(cache=True, inline="always")
def _update(params, nc, p, m, xc, y, du, du0, out):
    """:func:`controller_update` reading ``du`` from index ``du0`` on."""
    o_by, o_bu, _, _, o_yr, _, _, _, _, _, _ = block_offsets(nc, p, m)
    for k in range(nc):
        acc = 0.0
        for q in range(nc):
            acc += params[k * nc + q] * xc[q]
        for i in range(p):
            acc += params[o_by + k * p + i] * (y[i] - params[o_yr + i])
        for j in range(m):
            acc += params[o_bu + k * m + j] * du[du0 + j]
        out[k] = acc


@numba.njit(cache=True)
def controller_output(params, nc, p, m, xc, y, du, command, saturated):
    """The command of state ``xc`` and outputs ``y``: writes ``du`` (m,), the deviation after the
    limits, ``command`` (m,) = ``u_ref + du`` (exactly the limit when clipped) and ``saturated`` (m,)."""
    _output(params, nc, p, m, xc, y, du, 0, command, saturated)


@numba.njit(cache=True)
def controller_update(params, nc, p, m, xc, y, du, out):
    """``out`` (nc,) = ``A xc + By (y - y_ref) + Bu du``: the next state (discrete form) or the
    state's derivative (continuous form), with ``du`` the applied deviation from :func:`controller_output`."""
    _update(params, nc, p, m, xc, y, du, 0, out)


@numba.njit(cache=True)
def controller_step(params, nc, p, m, xc, y, work, command, saturated):
    """One sample of the discrete law; writes ``command`` (m,), ``saturated`` (m,), updates ``xc``.

    Parameters
    ----------
    params : (N,) float64
        From :func:`pack_controller` (discrete form).
    nc, p, m : int
        Controller order, number of outputs, number of commands.
    xc : (nc,) float64
        Controller state at this sample; replaced by the state at the next sample.
    y : (p,) float64
        Measured outputs (gaps m, then currents A), absolute values.
    work : (nc + m,) float64
        Scratch space: the next state, then the applied deviation ``du``.
    command : (m,) float64
        Out: the command after the limits (A or V), absolute.
    saturated : (m,) bool
        Out: whether each command was clipped.
    """
    _output(params, nc, p, m, xc, y, work, nc, command, saturated)
    _update(params, nc, p, m, xc, y, work, nc, work)  # the next state into work[:nc]
    for k in range(nc):
        xc[k] = work[k]
