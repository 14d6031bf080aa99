"""Initial controller states for a bumpless switch between laws.

Three rules, applied by :func:`initial_state` (the estimate rule first):

- **keep the state**: when the new law has the old one's dynamics (the same discrete matrices),
  e.g. a set-point change of a controller-file law, whose matrices do not depend on the operating
  point, the state is kept and only ``y_ref``/``u_ref`` move: the change is a reference step, as
  on any fixed controller. (Matching the command instead would put an integrating law at its
  steady state for the new, non-zero error: an enormous state.)

- **carry the estimate**: when the old and the new law both hold a plant-state estimate
  (``state_kind == "plant_estimate"``, same state dimension and, when recorded, state names), the
  new state is the old estimate shifted to the new operating point, ``xc_old + x_ref_old -
  x_ref_new``. The estimate is physical knowledge, so it is not bent to match the command; the
  first command then differs from the last by ``(K_new - K_old) x_hat`` only.
- **match the command**: otherwise the new state is the law's steady state for the current
  error ``e`` and the last applied command deviation ``du``, i.e. the (least-squares) solution of
  ``(I - Ad) xc = Byd e + Bud du``, plus the minimum-norm correction ``pinv(Cd) (du - Cd xc - Dd e)``
  so that the first command ``Cd xc + Dd e`` equals the last command (exactly when ``Cd`` has full
  row rank; a static gain cannot be matched and the mismatch is reported).

The caller passes the measurement of the sample at which the new law takes over, so the first
``step`` with that measurement returns the last command.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from maglev_control.controller import FloatArray, LinearController
from maglev_control.errors import MeasurementError
from maglev_plant.finite import all_finite

SwitchMode = Literal["state_kept", "estimate_carried", "command_matched", "zero"]


@dataclass(frozen=True, eq=False)
class SwitchReport:
    """How a runtime state was initialised.

    ``command_jump`` (m,) is the first command the new state produces (for the given
    measurement, after limits) minus the last command, in A or V; NaN after a reset to zero,
    where no last command is known.
    """

    mode: SwitchMode
    command_jump: FloatArray


def checked_vector(value: object, name: str, length: int) -> FloatArray:
    """Float copy of ``value`` as ``(length,)`` with finite entries, else MeasurementError."""
    arr = np.array(value, dtype=np.float64, copy=True).reshape(-1)
    if arr.shape != (length,):
        raise MeasurementError(f"{name} has length {arr.shape[0]}, expected {length}")
    if not all_finite(arr.tolist()):  # this runs every sample: a loop over floats beats numpy's reduction
        raise MeasurementError(f"{name} has non-finite entries: {arr}")
    return arr


def _estimates_compatible(old: LinearController, new: LinearController) -> bool:
    if old.state_kind != "plant_estimate" or new.state_kind != "plant_estimate":
        return False
    if old.n_states != new.n_states:
        return False
    names_old, names_new = old.metadata.get("state_names"), new.metadata.get("state_names")
    return names_old is None or names_new is None or list(names_old) == list(names_new)


def _same_dynamics(old: LinearController, new: LinearController) -> bool:
    if old.state_kind != new.state_kind or old.n_states != new.n_states or old.n_states == 0:
        return False
    return all(np.array_equal(a, b) for a, b in zip(old.discrete_matrices(), new.discrete_matrices(), strict=True))


def first_command(controller: LinearController, xc: FloatArray, y: FloatArray) -> FloatArray:
    """The command (after limits) the discrete law outputs for state ``xc`` and measurement ``y``."""
    du = controller.Cd @ xc + controller.Dd @ (y - controller.y_ref)
    return np.clip(controller.u_ref + du, controller.command_min, controller.command_max)


def matched_state(controller: LinearController, y: FloatArray, last_command: FloatArray) -> FloatArray:
    """Steady state of ``controller`` for ``y`` and ``last_command``, corrected to reproduce the command."""
    c = controller
    applied = np.clip(last_command, c.command_min, c.command_max)
    e = y - c.y_ref
    du = applied - c.u_ref
    if c.n_states == 0:
        return np.zeros(0)
    rhs = c.Byd @ e + c.Bud @ du
    xc = np.linalg.lstsq(np.eye(c.n_states) - c.Ad, rhs, rcond=None)[0]
    residual = du - (c.Cd @ xc + c.Dd @ e)
    return xc + np.linalg.lstsq(c.Cd, residual, rcond=None)[0]


def initial_state(
    new: LinearController,
    y_measured: object,
    last_command: object,
    *,
    previous: LinearController | None = None,
    previous_state: FloatArray | None = None,
) -> tuple[FloatArray, SwitchReport]:
    """State for ``new`` taking over at the sample with ``y_measured`` after ``last_command``.

    Parameters
    ----------
    new
        The law that takes over.
    y_measured : (p,)
        Measurement of the switch sample (gaps m, currents A).
    last_command : (m,)
        Command applied at the previous sample (A or V).
    previous, previous_state
        The law that ran until now and its state at this sample, for the estimate carry-over.
    """
    y = checked_vector(y_measured, "y_measured", new.n_outputs)
    u_last = checked_vector(last_command, "last_command", new.n_inputs)
    if previous is not None and previous_state is not None and _estimates_compatible(previous, new):
        assert previous.x_ref is not None and new.x_ref is not None
        xc = np.asarray(previous_state, dtype=float) + (previous.x_ref - new.x_ref)  # exact when equal
        mode: SwitchMode = "estimate_carried"
    elif previous is not None and previous_state is not None and _same_dynamics(previous, new):
        xc = np.array(previous_state, dtype=float)
        mode = "state_kept"
    else:
        xc = matched_state(new, y, u_last)
        mode = "command_matched"
    return xc, SwitchReport(mode=mode, command_jump=first_command(new, xc, y) - u_last)
