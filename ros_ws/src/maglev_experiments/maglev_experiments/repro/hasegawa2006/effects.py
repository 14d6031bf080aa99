"""Which of the rig's physics matter (issue 13, item 2): each effect the paper's 5-mode model leaves out,
switched on alone on the paper's plate, and all of them together (``hasegawa2006_rig``).

Every row flies the same laws, designed on the paper's 0.3 mm plate, through the same lift-off and
impulse trials as the report's cases (:func:`case_spec`); only the simulated plant changes. The effect
values are read from the rig's parameter set, so this table and the rig cannot disagree:

* internal damping off (the paper's plate has Kelvin-Voigt damping C; off shows what it does);
* eddy-current drag at the magnets, the amplifier lag, the sensor filter (values and reasons in the
  rig set's notes);
* the rig's elastic modes inside the loops' band (the first ``band_modes``, default 10: up to (3,1) at
  10.2 Hz on the 0.3 mm plate), then all of its 21 modes up to 30 Hz.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from maglev_experiments.simulation.trials import (
    ImpulseSpec,
    ProgressBar,
    Randomisation,
    TrialSpec,
    get_scheduler,
    run_trials,
)
from maglev_plant.models import load_model

__all__ = ["PAPER_SET", "RIG_SET", "Effect", "EffectRow", "case_spec", "effect_study", "effects"]

PAPER_SET = "hasegawa2006"
RIG_SET = "hasegawa2006_rig"
DESIGN_THICKNESS_M = 0.3e-3


@dataclass(frozen=True)
class Effect:
    """One simulated plant: ``parameter_set`` with ``overrides`` (the plate thickness and supports are
    added per case)."""

    name: str
    parameter_set: str
    overrides: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class EffectRow:
    """One effect and one case: the trials' summary (``TrialSummary.to_dict``) and their wall time (s)."""

    effect: str
    case: str
    law: str
    thickness_m: float
    summary: dict[str, Any]
    wall_s: float


def effects(band_modes: int = 10, rig_set: str = RIG_SET) -> list[Effect]:
    """The rows of the table: the paper's plate, each effect alone, the rig."""
    rig = load_model("plate_hasegawa", rig_set).params
    pairs = rig.index_pairs
    if not 5 < band_modes < len(pairs):
        raise ValueError(f"band_modes: must lie in 6..{len(pairs) - 1}, not {band_modes!r}")

    def modes(count: int) -> dict[str, Any]:
        chosen = pairs[:count]
        return {"mode_x_index": tuple(i for i, _ in chosen), "mode_y_index": tuple(j for _, j in chosen)}

    last = pairs[band_modes - 1]
    return [
        Effect("the paper's plate (5 modes)", PAPER_SET),
        Effect("internal damping off", PAPER_SET, {"internal_damping_pa_s": 0.0}),
        Effect(f"eddy-current drag {rig.eddy_damping_n_s_m:.3g} N s/m", PAPER_SET,
               {"eddy_damping_n_s_m": rig.eddy_damping_n_s_m}),
        Effect(f"amplifier lag {rig.amplifier_bandwidth_hz:.4g} Hz", PAPER_SET,
               {"amplifier_bandwidth_hz": rig.amplifier_bandwidth_hz}),
        Effect(f"sensor filter {rig.sensor_filter_hz:.4g} Hz", PAPER_SET, {"sensor_filter_hz": rig.sensor_filter_hz}),
        Effect(f"{band_modes} modes (to ({last[0]},{last[1]}))", PAPER_SET, modes(band_modes)),
        Effect(f"{len(pairs)} modes", PAPER_SET, modes(len(pairs))),
        Effect(f"the rig ({rig_set}: all of them)", rig_set),
    ]


def case_spec(law: str, thickness_m: float, *, impulse: ImpulseSpec, randomisation: Randomisation,
              rest_gap_m: float, law_settings: Mapping[str, Any], controller_file: str | None,
              parameter_set: str = PAPER_SET, overrides: Mapping[str, Any] | None = None,
              **options: Any) -> TrialSpec:
    """The trials of one case (a law designed on the paper's 0.3 mm plate, flown on ``parameter_set`` with
    ``overrides`` at ``thickness_m``, m, lifted off supports at ``rest_gap_m``, m). ``law`` is ``"mu"`` or
    an LQR case (``"lqr"``, ``"lqr-matched"``); ``options``: the remaining TrialSpec fields (rate_hz,
    duration_s, band_m, hold_s, bias, start, seed)."""
    return TrialSpec(
        model="plate_hasegawa", law="mu" if law == "mu" else "lqr", impulse=impulse,
        parameter_set=parameter_set, design_parameter_set=PAPER_SET,
        overrides={**(overrides or {}), "thickness_m": thickness_m, "drop_gap_m": rest_gap_m},
        design_overrides={"thickness_m": DESIGN_THICKNESS_M},
        law_settings={} if law == "mu" else dict(law_settings),
        controller_file=controller_file if law == "mu" else None,
        randomisation=randomisation, **options,
    )


def effect_study(cases: Mapping[str, tuple[str, float, Mapping[str, Any]]], trials: int, *,
                 effect_rows: Sequence[Effect] | None = None, scheduler: Any = "local", workers: int | None = None,
                 progress: Callable[..., None] | None = None, **spec_options: Any) -> list[EffectRow]:
    """``trials`` trials of every case (``{name: (law, thickness_m, law_settings)}``) on every effect
    (default :func:`effects`); ``spec_options``: the keywords of :func:`case_spec` but the plant's.
    ``progress(done, total, result)`` counts over the whole table (default: the trials' bar)."""
    rows: list[EffectRow] = []
    plants = list(effect_rows) if effect_rows is not None else effects()
    total = len(plants) * len(cases) * trials
    report = progress or ProgressBar()

    def overall(done: int, _cell_total: int, result: Any) -> None:
        report(len(rows) * trials + done, total, result)

    with get_scheduler(scheduler, workers) as pool:  # one pool for every row: start-up paid once
        for effect in plants:
            for case, (law, thickness_m, settings) in cases.items():
                spec = case_spec(law, thickness_m, law_settings=settings, parameter_set=effect.parameter_set,
                                 overrides=effect.overrides, **spec_options)
                ts = run_trials(spec, trials, scheduler=pool, progress=overall)
                rows.append(EffectRow(effect.name, case, law, thickness_m, ts.summary.to_dict(), ts.wall_s))
    return rows
