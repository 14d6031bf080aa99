"""Nominal closed loops of a plant linearisation and a controller; the node's acceptance check.

Both forms use one interconnection (:func:`_loop_matrices`): the continuous plant with the
continuous controller, or the ZOH plant at ``controller.dt_s`` with the discrete controller (the
command computed from a sample is applied over that same sample, no extra computation delay).
Commands are not saturated here (linear analysis around the operating point).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from maglev_control.controller import FloatArray, LinearController
from maglev_control.errors import (
    ControllerDimensionError,
    ControllerRejected,
    LawDesignError,
    SettingsError,
    UnknownLawError,
)
from maglev_control.plant_info import zoh
from maglev_control.registry import get_law
from maglev_plant.linear import LinearModel

if TYPE_CHECKING:
    import control

Form = Literal["continuous", "discrete"]


def _loop_matrices(
    A: FloatArray, B: FloatArray, E: FloatArray, C: FloatArray, D: FloatArray,
    Ak: FloatArray, By: FloatArray, Bu: FloatArray, Ck: FloatArray, Dk: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Closed loop of plant ``(A, [B E], C, D)`` and controller ``(Ak, By, Bu, Ck, Dk)``.

    State ``[x; xc]``, inputs ``[w (force, q); v (command disturbance, m)]``, outputs
    ``[y (p); du (m)]``; the plant gets ``du + v``, the controller's ``Bu`` gets ``du`` and
    ``e = C x + D (du + v)``.
    """
    n, m = B.shape
    nc = Ak.shape[0]
    q = E.shape[1]
    try:
        Z = np.linalg.inv(np.eye(m) - Dk @ D)
    except np.linalg.LinAlgError:
        raise ControllerDimensionError("Dc/Dd", "algebraic loop I - Dk D is singular") from None
    # du = F s + G v, with s = [x; xc]
    F = Z @ np.hstack([Dk @ C, Ck])
    G = Z @ Dk @ D
    e_s = np.hstack([C, np.zeros((C.shape[0], nc))]) + D @ F  # e = e_s s + e_v v
    e_v = D @ (G + np.eye(m))
    a_cl = np.vstack([
        np.hstack([A, np.zeros((n, nc))]) + B @ F,
        np.hstack([np.zeros((nc, n)), Ak]) + By @ e_s + Bu @ F,
    ])
    b_v = np.vstack([B @ (G + np.eye(m)), By @ e_v + Bu @ G])
    b_w = np.vstack([E, np.zeros((nc, q))])
    c_cl = np.vstack([e_s, F])
    d_cl = np.vstack([np.hstack([np.zeros((C.shape[0], q)), e_v]), np.hstack([np.zeros((m, q)), G])])
    return a_cl, np.hstack([b_w, b_v]), c_cl, d_cl


def _check_fits(plant: LinearModel, controller: LinearController) -> None:
    if controller.n_outputs != plant.n_outputs or controller.n_inputs != plant.n_inputs:
        raise ControllerDimensionError(
            "controller",
            f"reads {controller.n_outputs} outputs/writes {controller.n_inputs} commands; "
            f"plant has {plant.n_outputs}/{plant.n_inputs}",
        )


def _forms(plant: LinearModel, controller: LinearController, form: str) -> tuple[tuple[FloatArray, ...], float]:
    """``(A, B, C, D)`` of the nominal loop in ``form`` and its ``dt`` (0: continuous)."""
    _check_fits(plant, controller)
    if form == "continuous":
        A, B, E = plant.A, plant.B, plant.E
        mats = controller.continuous_matrices()
        dt: float = 0  # python-control's continuous time
    elif form == "discrete":
        A, B, E = zoh(plant, controller.dt_s)
        mats = controller.discrete_matrices()
        dt = controller.dt_s
    else:
        raise ValueError(f"form must be 'continuous' or 'discrete', not {form!r}")
    return _loop_matrices(A, B, E, plant.C, plant.D, *mats), dt


def closed_loop(
    plant: LinearModel, controller: LinearController, form: Form = "continuous"
) -> control.StateSpace:
    """The nominal closed loop as a python-control ``StateSpace``.

    Inputs: the plant's external forces (N), then a disturbance added to each command (A or V).
    Outputs: the measured outputs' deviations (m, A), then the command deviations (A or V).
    ``form="discrete"`` gives a discrete system with ``dt = controller.dt_s``.
    """
    import control  # here, not at module level: python-control costs 1.5 s of imports (scipy.signal, pyplot)

    (a, b, c, d), dt = _forms(plant, controller, form)
    cmd = [f"d_{name}" for name in plant.input_names]
    return control.ss(
        a, b, c, d, dt,
        states=list(plant.state_names) + [f"xc{i}" for i in range(a.shape[0] - plant.n_states)],
        inputs=list(plant.disturbance_names or [f"w{i}" for i in range(plant.E.shape[1])])
        + [f"{c_}_dist" for c_ in cmd],
        outputs=[f"d_{name}" for name in plant.output_names] + cmd,
    )


@dataclass(frozen=True, eq=False)
class StabilityReport:
    """Nominal stability of both forms; poles in rad/s (continuous) and z (discrete)."""

    stable_continuous: bool
    stable_discrete: bool
    closed_loop_poles_continuous: np.ndarray
    closed_loop_poles_discrete: np.ndarray
    message: str


def check_nominal_stability(plant: LinearModel, controller: LinearController) -> StabilityReport:
    """Poles of the continuous and the discrete nominal loop and whether each is stable."""
    pc = np.linalg.eigvals(_forms(plant, controller, "continuous")[0][0])
    pd = np.linalg.eigvals(_forms(plant, controller, "discrete")[0][0])
    re = float(pc.real.max()) if pc.size else -np.inf
    rad = float(np.abs(pd).max()) if pd.size else 0.0
    stable_c, stable_d = bool(re < 0.0), bool(rad < 1.0)
    message = (
        f"continuous loop {'stable' if stable_c else 'UNSTABLE'} (max Re = {re:.6g} rad/s); "
        f"discrete loop at {1.0 / controller.dt_s:.6g} Hz {'stable' if stable_d else 'UNSTABLE'} "
        f"(max |z| = {rad:.6g})"
    )
    return StabilityReport(stable_c, stable_d, pc, pd, message)


def validate_controller(
    plant: LinearModel, controller: LinearController, dt_s: float | None = None, *, require_stable: bool = True
) -> StabilityReport:
    """Accept ``controller`` for ``plant`` at the node's period ``dt_s`` or raise ControllerRejected.

    Rejects a period other than ``dt_s``, a size mismatch, non-finite entries and (unless
    ``require_stable`` is False: a law that does not stabilise by design, ``open_loop``) an unstable
    discrete nominal loop. Returns the :class:`StabilityReport` of an accepted controller.
    """
    if dt_s is not None and not np.isclose(controller.dt_s, dt_s, rtol=1e-9, atol=0.0):
        raise ControllerRejected(
            f"controller designed for dt = {controller.dt_s} s, node runs at {dt_s} s", field="dt_s"
        )
    for name, arr in zip(("Ad", "Byd", "Bud", "Cd", "Dd"), controller.discrete_matrices(), strict=True):
        if not np.all(np.isfinite(arr)):
            raise ControllerRejected(f"{name} has non-finite entries", field=name)
    try:
        report = check_nominal_stability(plant, controller)
    except ControllerDimensionError as err:
        raise ControllerRejected(str(err), field=err.name) from None
    if require_stable and not report.stable_discrete:
        raise ControllerRejected(f"nominal loop unstable: {report.message}", field="controller")
    return report


def design_controller(
    plant: LinearModel, law_name: str, dt_s: float, values: Mapping[str, object] | None = None,
    *, validate: bool = True, reject: bool = True,
) -> tuple[LinearController, StabilityReport | None]:
    """Look up, parametrise, design and validate a law in one call: how every caller builds a law
    (the controller node, the ROS-free runners, the trials, the orbit studies).

    ``values`` overrides the law's plant-dependent defaults. With ``reject`` (the node's on-set
    check) every failure (unknown law, bad or unknown setting, design impossible, unstable or
    non-finite result) raises :class:`ControllerRejected` whose ``reason`` says why and ``field``
    names the culprit; ``reject=False`` lets the law's own error through (UnknownLawError,
    SettingsError, LawDesignError, ...), for library callers that tell them apart.
    ``validate=False`` (the orbit studies, which follow a loop past where the node would accept
    it) skips :func:`validate_controller`; the report is then None. A law whose ``stabilising`` is
    False (``open_loop``) is validated without requiring a stable nominal loop.
    """
    try:
        law = get_law(law_name)
        controller = law.design(plant, dt_s, law.make_settings(plant, values))
    except UnknownLawError as err:
        if not reject:
            raise
        raise ControllerRejected(str(err), field="controller") from None
    except SettingsError as err:
        if not reject:
            raise
        raise ControllerRejected(f"setting {err}", field=err.field) from None
    except (LawDesignError, ControllerDimensionError) as err:
        if not reject:
            raise
        raise ControllerRejected(f"law {law_name!r} cannot be designed: {err}", field="controller") from None
    report = validate_controller(plant, controller, dt_s, require_stable=law.stabilising) if validate else None
    return controller, report
