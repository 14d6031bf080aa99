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

:func:`single_mode_study` adds each left-out mode alone and asks why a mu law whose robust-stability
peak is far below 1 can still lose it: eq. (14)'s additive cover of that mode (``sigma((P_M - P) Wza^-1)``)
next to the unstable poles of ``P_M``. The small-gain argument behind the cover needs a stable
``P_M - P``, i.e. the same unstable poles; a left-out mode that couples to the plate's unstable motion
moves them, and then no cover ratio, however small, certifies the loop.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from maglev_control.controller import LinearController, recentred
from maglev_control.design import check_nominal_stability
from maglev_plant.models import PlantModel, load_model

__all__ = ["GainRow", "ModeRow", "SingleModeRow", "lqr_gain_study", "mode_study", "net_modal_stiffness",
           "single_mode_study"]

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


@dataclass(frozen=True)
class SingleModeRow:
    """The design's 5 modes plus one: its indices and frequency (Hz), the unstable poles of the
    current-loop plant with it (rad/s), the largest move of the design plant's unstable poles (rad/s;
    inf when their number changes), eq. (14)'s cover ratio for it, and each law's sampled loop."""

    mode: tuple[int, int]
    frequency_hz: float
    rhp_poles_rad_s: tuple[float, ...]
    pole_shift_rad_s: float
    cover_ratio: float
    stable: dict[str, bool]


def _rhp(p: object) -> np.ndarray:
    import control as ct

    poles = ct.poles(p)
    return np.sort(poles[poles.real > 0].real)


def single_mode_study(controllers: Mapping[str, LinearController], *, thickness_m: float = 0.3e-3,
                      parameter_set: str = RIG_SET) -> list[SingleModeRow]:
    """Each mode of ``parameter_set`` after the design's five, added alone to them, at ``thickness_m`` (m)."""
    from maglev_experiments.repro.hasegawa2006 import problem as hz

    full = load_model("plate_hasegawa", parameter_set, {"thickness_m": thickness_m})
    pairs = list(full.params.index_pairs)
    stiffness = np.diag(full.params.modes().stiffness)
    opts = hz.PlateMuOptions()
    p0 = hz.current_loop_plant(opts.thickness_m, opts)
    design_poles = _rhp(p0)
    reference = hz.cover_reference(p0, opts)
    rows: list[SingleModeRow] = []
    for k in range(hz.N_PAIRS, len(pairs)):
        chosen = [*pairs[:hz.N_PAIRS], pairs[k]]
        model = load_model("plate_hasegawa", parameter_set, {
            "thickness_m": thickness_m, "mode_x_index": tuple(a for a, _ in chosen),
            "mode_y_index": tuple(b for _, b in chosen)})
        lin = model.linearize()
        p = hz.current_loop_plant(thickness_m, opts, lin)
        poles = _rhp(p)
        shift = float(np.abs(poles - design_poles).max()) if poles.size == design_poles.size else float("inf")
        cover = hz.cover_check(p, reference, opts, thickness_m)
        stable = {law: bool(check_nominal_stability(lin, recentred(c, lin)).stable_discrete)
                  for law, c in controllers.items()}
        rows.append(SingleModeRow(pairs[k], float(np.sqrt(max(stiffness[k], 0.0)) / (2 * np.pi)),
                                  tuple(float(v) for v in poles), shift, cover.sigma_ratio, stable))
    return rows


@dataclass(frozen=True)
class GainRow:
    """The paper-form LQR (Q = I) with command weight ``r`` designed on the 0.3 mm design plate: whether
    its sampled loop holds the whole rig plate at each thickness (m), and its least stable pole (rad/s)."""

    r: float
    stable: dict[float, bool]
    worst_pole_rad_s: dict[float, float]


def lqr_gain_study(settings: Mapping[str, object], r_values: Sequence[float] = (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5),
                   thickness_m: Sequence[float] = (0.3e-3, 0.18e-3), rate_hz: float = 1000.0,
                   parameter_set: str = RIG_SET) -> list[GainRow]:
    """Does more gain let a 5-mode law of the paper's structure hold every mode of ``parameter_set``?
    ``settings``: the LQR's (``r`` replaced by each of ``r_values``)."""
    from maglev_control.errors import MaglevControlError
    from maglev_experiments.simulation.runner import design

    design_plate = load_model("plate_hasegawa", overrides={"thickness_m": 0.3e-3})
    rigs = {h: load_model("plate_hasegawa", parameter_set, {"thickness_m": h}).linearize() for h in thickness_m}
    rows: list[GainRow] = []
    for r in r_values:
        try:
            law = design(design_plate, "lqr", rate_hz, {**settings, "r": r})
        except MaglevControlError:  # a weight whose sampled loop the design refuses: no row
            continue
        stable, worst = {}, {}
        for h, lin in rigs.items():
            report = check_nominal_stability(lin, recentred(law, lin))
            z = report.closed_loop_poles_discrete
            stable[h] = bool(report.stable_discrete)
            worst[h] = float(np.log(np.abs(z)).max() * rate_hz)
        rows.append(GainRow(float(r), stable, worst))
    return rows
