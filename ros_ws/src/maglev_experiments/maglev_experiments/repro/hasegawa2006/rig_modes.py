"""The plate modes a 5-mode design leaves out, and what they do to its loop (issue 13, item 2).

The paper designs on 5 modes; a real 0.3 mm plate has elastic modes all through the loops' band
(``hasegawa2006_rig``: 21 modes up to 30 Hz). Each mode is pulled towards the magnets by their
negative stiffness ``dF/dg = -2 F / g`` (N/m per magnet): on mode ``M`` that is
``sum_k (2 F_k / g_k) phi_M(k)^2`` (1/s^2, mass-normalised shapes at the magnets ``k``), against
the plate's own bending stiffness ``omega_M^2``. A mode whose *net* stiffness is negative diverges
unless the loop holds it, and a loop designed without that mode holds it only by chance.

:func:`mode_study` adds the rig's modes one at a time, in the order of the parameter set (the
design's five first), and reports for each the mode's frequency, its net stiffness at the
equilibrium, and whether each given law (designed on 5 modes, re-centred on the richer plant)
still has a stable sampled loop, with its least stable closed-loop pole.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from maglev_control.controller import LinearController, recentred
from maglev_control.design import check_nominal_stability
from maglev_plant.models import PlantModel, load_model

__all__ = ["ModeRow", "mode_study", "net_modal_stiffness"]

RIG_SET = "hasegawa2006_rig"


@dataclass(frozen=True)
class ModeRow:
    """One added mode: its indices, plate frequency (Hz), plate stiffness and net stiffness with the
    magnets (1/s^2, mass-normalised; negative: it diverges on its own), and per law whether the loop
    with every mode so far is stable and its least stable pole (continuous equivalent, rad/s)."""

    n_modes: int
    mode: tuple[int, int]
    frequency_hz: float
    plate_stiffness_s2: float
    net_stiffness_s2: float
    stable: dict[str, bool]
    worst_pole_rad_s: dict[str, complex]


def net_modal_stiffness(model: PlantModel) -> np.ndarray:
    """(n,) net static stiffness of each mode at the equilibrium, 1/s^2: the plate's bending
    stiffness minus the magnets' negative stiffness, currents held (the diagonal of ``-A`` in the
    modal rows of the linearisation)."""
    lin = model.linearize()
    n = int(model.n_modes)  # type: ignore[attr-defined]
    return -np.diag(lin.A[n:2 * n, :n]).copy()


def mode_study(controllers: Mapping[str, LinearController], *, thickness_m: float = 0.3e-3,
               parameter_set: str = RIG_SET, counts: Sequence[int] | None = None) -> list[ModeRow]:
    """Add the modes of ``parameter_set`` one at a time (``counts``: the mode counts to look at;
    default every count from 5 to all) at ``thickness_m`` (m) and test each law's loop."""
    full = load_model("plate_hasegawa", parameter_set, {"thickness_m": thickness_m})
    pairs = list(full.params.index_pairs)
    stiffness = np.diag(full.params.modes().stiffness)
    rows: list[ModeRow] = []
    for k in counts or range(5, len(pairs) + 1):
        if not 1 <= k <= len(pairs):
            raise ValueError(f"counts: each must lie in 1..{len(pairs)}, not {k}")
        chosen = pairs[:k]
        model = load_model("plate_hasegawa", parameter_set, {
            "thickness_m": thickness_m, "mode_x_index": tuple(a for a, _ in chosen),
            "mode_y_index": tuple(b for _, b in chosen)})
        lin = model.linearize()
        stable: dict[str, bool] = {}
        worst: dict[str, complex] = {}
        for law, controller in controllers.items():
            report = check_nominal_stability(lin, recentred(controller, lin))
            z = report.closed_loop_poles_discrete
            z_worst = complex(z[np.argmax(np.abs(z))])
            stable[law] = bool(report.stable_discrete)
            worst[law] = complex(np.log(z_worst) / controller.dt_s)
        net = net_modal_stiffness(model)[k - 1]
        plate = float(stiffness[k - 1])
        rows.append(ModeRow(k, chosen[-1], float(np.sqrt(max(plate, 0.0)) / (2 * np.pi)), plate, float(net),
                            stable, worst))
    return rows
