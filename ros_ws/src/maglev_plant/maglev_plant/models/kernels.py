"""Numba kernels shared by the ball models: flat parameter layout, magnet force law,
gap sensor, actuator, contact/catcher stops and the fixed-step RK4 integrator.

Every model flattens its parameters into one ``float64`` vector whose first
``N_COMMON`` entries follow the ``P_*`` layout below (the model-specific entries follow),
so :func:`sense`, :func:`actuate` and the integrator built by :func:`make_step` serve
every model. All kernels take and return numpy arrays only, so they can be called from
other ``@njit`` code.

Numba caches compiled code per source file: after editing this module, also delete the
``__pycache__/*.nbi|*.nbc`` files of the model modules, whose cached ``step`` inlines the
integrator below (numba does not track cross-file dependencies).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

# -- flat parameter layout (indices shared by every ball model) -----------------------------
P_GRAVITY = 0  # m/s^2
P_MASS = 1  # kg
P_FORCE_K = 2  # N m^2/A^2, force = k I^2 / (gap + offset)^2
P_GAP_OFFSET = 3  # m
P_CONTACT = 4  # m, body held at the magnet at this gap
P_DROP = 5  # m, body rests on the catcher at this gap
P_SENSOR_MIN = 6  # m
P_SENSOR_MAX = 7  # m
P_ADC_BITS = 8  # 0 = no quantisation
P_ADC_SPAN = 9  # m, full scale of the (bipolar, zero-centred) ADC referred to the gap
P_CMD_MIN = 10  # command unit (A or V)
P_CMD_MAX = 11
P_DAC_BITS = 12  # 0 = no quantisation
P_DAC_SPAN = 13  # command unit, full scale of the (bipolar, zero-centred) DAC
P_MAX_SUBSTEP = 14  # s, longest RK4 substep
N_COMMON = 15

# -- contact status and event codes (values of maglev_plant.models.base.PlantEvent) ---------
STATUS_FREE = 0
STATUS_CONTACT = 1
STATUS_DROP = 2
EVENT_NONE = 0
EVENT_CONTACT = 1
EVENT_DROP = 2
EVENT_RECOVERED = 3

FORCE_LIMIT_N = 1.0e9
"""External forces are clipped to +-FORCE_LIMIT_N (NaN -> 0) inside the kernel step."""


@njit(cache=True)
def magnet_force(gap_m: float, current_a: float, params: np.ndarray) -> tuple[float, float, float]:
    """Attractive force ``k I^2 / (gap + offset)^2`` (N, pulls the body toward the magnet)
    and its partials ``dF/dgap`` (N/m) and ``dF/dI`` (N/A).

    Below the contact gap (reachable only inside an RK stage, never after a substep) the
    force is evaluated at the contact gap, so it is finite at every reachable gap.
    """
    held = gap_m < params[P_CONTACT]
    gap = params[P_CONTACT] if held else gap_m
    d = gap + params[P_GAP_OFFSET]
    k_over_d2 = params[P_FORCE_K] / (d * d)
    force = k_over_d2 * current_a * current_a
    dforce_dgap = 0.0 if held else -2.0 * force / d
    return force, dforce_dgap, 2.0 * k_over_d2 * current_a


@njit(cache=True)
def stop_status(gap_m: float, params: np.ndarray) -> int:
    """STATUS_CONTACT at or above the magnet stop, STATUS_DROP on the catcher, else FREE."""
    if gap_m <= params[P_CONTACT]:
        return STATUS_CONTACT
    if gap_m >= params[P_DROP]:
        return STATUS_DROP
    return STATUS_FREE


@njit(cache=True)
def apply_stops(x: np.ndarray, params: np.ndarray) -> None:
    """Project ``x`` (in place) onto the admissible set: at the contact gap the velocity is
    clipped to >= 0 (the body may leave downward), at the drop gap to <= 0."""
    if x[0] < params[P_CONTACT]:
        x[0] = params[P_CONTACT]
        x[1] = max(x[1], 0.0)
    elif x[0] > params[P_DROP]:
        x[0] = params[P_DROP]
        x[1] = min(x[1], 0.0)


@njit(cache=True)
def quantise(value: float, bits: float, span: float) -> tuple[float, bool]:
    """Round ``value`` to a bipolar ``bits``-bit converter of full scale ``span`` (codes
    ``-2^(bits-1) .. 2^(bits-1)-1``, step ``span / 2^bits``); return (value, code clipped).
    ``bits == 0`` returns ``value`` unchanged."""
    if bits <= 0.0:
        return value, False
    step = span / 2.0**bits
    code = np.floor(value / step + 0.5)
    lo = -(2.0 ** (bits - 1.0))
    hi = 2.0 ** (bits - 1.0) - 1.0
    if code < lo:
        return lo * step, True
    if code > hi:
        return hi * step, True
    return code * step, False


@njit(cache=True)
def sense(x: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gap sensor + ADC: ``(gap_measured_m (1,), in_range (1,) bool)``.

    The true gap ``x[0]`` is clipped to ``[sensor_min, sensor_max]`` (``in_range`` is False
    outside), then quantised by the ADC (``P_ADC_BITS``, ``P_ADC_SPAN``).
    """
    gap = x[0]
    lo = params[P_SENSOR_MIN]
    hi = params[P_SENSOR_MAX]
    in_range = np.empty(1, dtype=np.bool_)
    in_range[0] = lo <= gap <= hi
    measured = np.empty(1)
    measured[0] = quantise(min(max(gap, lo), hi), params[P_ADC_BITS], params[P_ADC_SPAN])[0]
    return measured, in_range


@njit(cache=True)
def actuate(command: np.ndarray, offset: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DAC + amplifier: ``(applied (m,), saturated (m,) bool)``.

    ``offset`` is a disturbance added to ``command`` ahead of the DAC, where both papers inject
    theirs (in the controller's DSP: Hata 8.1.1 on the input voltage, Hasegawa 6.3 on the control
    currents), so the sum is quantised by the DAC (``P_DAC_BITS``, ``P_DAC_SPAN``) and clipped to
    ``[P_CMD_MIN, P_CMD_MAX]``: a controller that is not itself clipped can cancel a step as large
    as the amplifier allows. ``saturated`` is True where a DAC code or the limit clipped.
    A NaN command or offset is a fault: the output is 0 clipped into the limits, flagged.
    """
    m = command.size
    applied = np.empty(m)
    saturated = np.zeros(m, dtype=np.bool_)
    for j in range(m):
        if np.isnan(command[j]) or np.isnan(offset[j]):
            value = 0.0
            saturated[j] = True
        else:
            value, clipped = quantise(command[j] + offset[j], params[P_DAC_BITS], params[P_DAC_SPAN])
            saturated[j] = clipped
        if value < params[P_CMD_MIN]:
            value = params[P_CMD_MIN]
            saturated[j] = True
        elif value > params[P_CMD_MAX]:
            value = params[P_CMD_MAX]
            saturated[j] = True
        applied[j] = value
    return applied, saturated


@njit(cache=True)
def held_inputs(applied: np.ndarray, force_n: float, params: np.ndarray) -> tuple[np.ndarray, float]:
    """Sanitised inputs held over a sample: the command clipped into its limits and the
    force into +-FORCE_LIMIT_N; NaN entries become 0 (then clipped)."""
    u = np.empty(applied.size)
    for j in range(applied.size):
        value = 0.0 if np.isnan(applied[j]) else applied[j]
        u[j] = min(max(value, params[P_CMD_MIN]), params[P_CMD_MAX])
    force = 0.0 if np.isnan(force_n) else min(max(force_n, -FORCE_LIMIT_N), FORCE_LIMIT_N)
    return u, force


@njit(cache=True)
def event_code(status_before: int, status_after: int) -> int:
    """Event of a sample from the contact status at its start and at its end."""
    if status_after == status_before:
        return EVENT_NONE
    if status_after == STATUS_CONTACT:
        return EVENT_CONTACT
    if status_after == STATUS_DROP:
        return EVENT_DROP
    return EVENT_RECOVERED


def make_step(
    rhs_into: Callable[..., None], project: Callable[..., None] = apply_stops
) -> Callable[..., tuple[np.ndarray, int]]:
    """Build the sample integrator of a model from its in-place vector field.

    Parameters
    ----------
    rhs_into
        ``@njit`` function ``rhs_into(out (n,), x (n,), command (m,), force_n, params)``
        writing ``dx/dt`` into ``out``.
    project
        ``@njit`` function ``project(x (n,), params)`` mapping the state (in place) onto its
        admissible set after every substep; :func:`apply_stops` or a model's extension of it.

    Returns
    -------
    ``@njit`` function ``step(x (n,), applied (m,), force_n, dt_s, params) -> (x_next (n,),
    event_code)``: classic RK4 with ``ceil(dt_s / params[P_MAX_SUBSTEP])`` equal substeps,
    the input held, the state projected after every substep (``project``); the event
    compares the contact status at the start and end of the sample. Wrap it in a
    module-level ``@njit(cache=True)`` function: numba does not cache closures themselves.
    """

    @njit
    def step(
        x: np.ndarray, applied: np.ndarray, force_n: float, dt_s: float, params: np.ndarray
    ) -> tuple[np.ndarray, int]:
        if not (dt_s > 0.0 and dt_s < np.inf):
            raise ValueError("dt_s must be positive and finite")
        u, force = held_inputs(applied, force_n, params)
        n = x.size
        xn = x.copy()
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        xt = np.empty(n)
        n_sub = max(1, int(np.ceil(dt_s / params[P_MAX_SUBSTEP] * (1.0 - 1e-12))))
        h = dt_s / n_sub
        status_before = stop_status(x[0], params)
        for _ in range(n_sub):
            rhs_into(k1, xn, u, force, params)
            for i in range(n):
                xt[i] = xn[i] + 0.5 * h * k1[i]
            rhs_into(k2, xt, u, force, params)
            for i in range(n):
                xt[i] = xn[i] + 0.5 * h * k2[i]
            rhs_into(k3, xt, u, force, params)
            for i in range(n):
                xt[i] = xn[i] + h * k3[i]
            rhs_into(k4, xt, u, force, params)
            for i in range(n):
                xn[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            project(xn, params)
        return xn, event_code(status_before, stop_status(xn[0], params))

    return step
