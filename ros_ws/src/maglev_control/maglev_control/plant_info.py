"""What the laws need to know about a ``maglev_plant.linear.LinearModel`` beyond its matrices.

What each state and output is (a position-like coordinate, a velocity, a coil current) the plant
model declares (``LinearModel.state_kinds`` / ``output_kinds``); nothing is guessed from names.
The zero-order-hold discretisation lives here too, so every law and the analysis
discretise the plant the same way.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from maglev_control.controller import FloatArray
from maglev_control.errors import LawDesignError
from maglev_plant.linear import LinearModel

Kind = Literal["position", "velocity", "current", "voltage"]


def state_kinds(plant: LinearModel) -> tuple[Kind, ...]:
    """Kind of every plant state, in state order."""
    return plant.state_kinds  # type: ignore[return-value]  # validated against KINDS by LinearModel


def operating_point(plant: LinearModel) -> dict[str, FloatArray]:
    """The keywords of a ``LinearController`` that come from the plant: ``y_ref``, ``u_ref`` (the
    equilibrium's outputs and command) and ``command_min`` / ``command_max`` (its amplifier limits)."""
    return {"y_ref": plant.y_eq, "u_ref": plant.u_eq, "command_min": plant.command_min,
            "command_max": plant.command_max}


def command_unit(plant: LinearModel) -> str:
    """``"A"`` for a current-commanded plant, ``"V"`` for a voltage-commanded one."""
    return "A" if plant.command_mode == "current" else "V"


def indices(plant: LinearModel, kind: Kind) -> np.ndarray:
    """Indices of the states of ``kind``."""
    return np.array([i for i, k in enumerate(state_kinds(plant)) if k == kind], dtype=int)


def command_to_current_gain(plant: LinearModel) -> float:
    """Steady-state coil current per unit command (A/A or A/V) with the mechanics frozen.

    ``-A_ee^{-1} B_e`` for the current states ``e``, averaged over the channels: 1 for a current
    amplifier with a first-order lag, ``1/R`` for a voltage-driven coil. Laws use it to express a
    command weight per ampere of the current it drives, so one default suits both modes.
    """
    cur = indices(plant, "current")
    if cur.size == 0:
        raise LawDesignError("the plant has no coil-current state")
    # an amplifier's output states sit between the command and the coil: frozen mechanics, not frozen lag
    e = np.concatenate([cur, indices(plant, "voltage")])
    a_ee = plant.A[np.ix_(e, e)]
    try:
        gain = -np.linalg.solve(a_ee, plant.B[e, :])[: cur.size]
    except np.linalg.LinAlgError:
        raise LawDesignError("the coil-current block of A is singular") from None
    diag = np.abs(np.diag(gain[:, : min(gain.shape)]))
    if diag.size == 0 or not np.all(diag > 0):
        raise LawDesignError("some command does not drive its coil current")
    return float(np.mean(diag))


def zoh(plant: LinearModel, dt_s: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Zero-order-hold discretisation ``(Phi (n,n), Gamma (n,m), Gamma_E (n,q))`` at ``dt_s``.

    Commands and external forces are held over the sample.
    """
    n, m = plant.B.shape
    q = plant.E.shape[1]
    big = np.zeros((n + m + q, n + m + q))
    big[:n, :n] = plant.A
    big[:n, n : n + m] = plant.B
    big[:n, n + m :] = plant.E
    import scipy.linalg  # here, not at import: 0.2 s that only a sampled design needs

    ex = scipy.linalg.expm(big * dt_s)
    return ex[:n, :n], ex[:n, n : n + m], ex[:n, n + m :]


def channel_count(plant: LinearModel) -> int:
    """Number of gap/coil channels, checking the outputs are gaps then currents, one each per command."""
    m = plant.n_inputs
    kinds = list(plant.output_kinds)
    if kinds != ["position"] * m + ["current"] * m:
        raise LawDesignError(
            f"expected outputs to be {m} gap(s) then {m} current(s), got {list(plant.output_names)}"
        )
    return m
