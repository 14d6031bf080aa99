"""``maglev identify demo``: identify a simulated rig through the graph and compare with its truth.

Both of Hata's chapter-5 experiments run on the simulated rig as on a real one: the graph (plant,
controller, experiment node, recorder; lock-step) runs the ``force_law`` protocol and records it,
then a fresh graph runs ``coil_sine``; the bags are identified (:mod:`maglev_experiments.identification`)
and the identified parameter set is written and linearised. The plant's measurements carry the
gap sensor's quantisation (the ADC of the parameter set) and the stated Gaussian noise
(:class:`IdentificationDemoOptions`), so the estimates and their intervals are what a rig with
those sensors would give. The protocols are planned from the parameter set itself (the "nominal"
a user has before identifying: ramps that span its drop-off currents, a bias at its operating
current); the identification never reads the truth.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.identification import compare_models, hata_nominal, magnet_gains, nominal_from_linear
from maglev_experiments.identification.parameter_file import identified_parameter_set, write_parameter_set
from maglev_experiments.identification.workflow import identify_coil, identify_force_law
from maglev_experiments.protocols.coil_sine import CoilSineProtocol
from maglev_experiments.protocols.force_law import ForceLawProtocol

__all__ = ["HATA_FREQUENCIES_HZ", "IdentificationDemoOptions", "plan_experiments", "record_experiment",
           "run_identification_demo", "stage_printer", "thesis_gnom"]

#: Hata's sine test: 23 frequencies over 1-300 Hz (5.1.3), here log-spaced.
HATA_FREQUENCIES_HZ = tuple(float(f) for f in np.round(np.geomspace(1.0, 300.0, 23), 3))
#: Shim gaps of the force-law test, m: Hata's span 1.05-8.80 mm (18 points) from 3 mm on (the
#: tangent-line law is singular at -x0 = 1.76 mm and ``hata1998`` stops the body at 2.5 mm).
DEMO_GAPS_M = tuple(float(g) for g in np.round(np.linspace(3.0e-3, 8.8e-3, 12), 6))
#: Gnom (5.6) as printed: gain (m/V s^-3) and poles (rad/s).
THESIS_GNOM_GAIN = -28.9
THESIS_GNOM_POLES = (-77.8, -28.8, 77.8)


def stage_printer(prefix: str) -> Callable[[str], None]:
    """An ``on_stage`` that says each stage on stderr when progress shows (a terminal, or
    ``--progress``; :func:`maglev_experiments.progress.progress_enabled`), else nothing."""
    import sys

    from maglev_experiments.progress import progress_enabled

    def say(label: str) -> None:
        if progress_enabled():
            print(f"{prefix}: {label}", file=sys.stderr, flush=True)

    return say


def thesis_gnom() -> tuple[tuple[complex, ...], float]:
    """Hata's printed ``Gnom(s) = -28.9 / ((s + 77.8)(s - 77.8)(s + 28.8))``: poles, gain."""
    return tuple(complex(p) for p in THESIS_GNOM_POLES), THESIS_GNOM_GAIN


@dataclass(frozen=True)
class IdentificationDemoOptions:
    """The simulated rig and the two experiments (SI units).

    ``gap_noise_m`` / ``current_noise_a``: the sensors' Gaussian noise rms (the plant node's
    ``gap_noise_m``, ``current_noise_a``, seeded by ``noise_seed``); the gap is also quantised by the
    parameter set's ADC. ``force_law_rate_hz`` / ``coil_rate_hz``: the sample rates of the two runs
    (Hata's DSP sampled every 70-130 us; the sine test reaches 300 Hz). ``gaps_m``, ``frequencies_hz``:
    the shims and the sine frequencies; ``ramp_rate_v_s`` how fast the force-law voltage falls (2.5 V/s:
    0.1 A/s in the coil, so the smallest drop-off, 0.3 A at 3 mm, comes after the half second of
    ramp that the drop-off estimator fits the current over).
    """

    model: str = "ball_hata"
    params: str = ""
    gap_noise_m: float = 1.0e-6
    current_noise_a: float = 1.0e-3
    noise_seed: int = 1
    force_law_rate_hz: float = 1000.0
    coil_rate_hz: float = 10000.0
    gaps_m: tuple[float, ...] = DEMO_GAPS_M
    frequencies_hz: tuple[float, ...] = CoilSineProtocol.frequencies_hz
    ramp_rate_v_s: float = 2.5
    domain_id: int | None = None

    def __post_init__(self) -> None:
        for name in ("gap_noise_m", "current_noise_a"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: must be a finite rms >= 0, not {value!r}")


def plan_experiments(options: IdentificationDemoOptions) -> tuple[Any, ForceLawProtocol, CoilSineProtocol]:
    """The rig's model and the two protocols planned from its parameter set (module docstring)."""
    from maglev_plant.models import load_model

    model = load_model(options.model, options.params or None)
    p = model.params
    if getattr(model, "command_mode", "") != "voltage":
        raise ValueError(f"model: {options.model} is current-driven; the coil sine test needs a voltage-driven "
                         "coil (ball_hata)")
    drop = [p.equilibrium_current_a(g) for g in options.gaps_m]
    force_law = ForceLawProtocol.for_drop_off_currents(options.gaps_m, drop, resistance_ohm=p.resistance_ohm,
                                                       ramp_rate_v_s=options.ramp_rate_v_s)
    r = CoilSineProtocol.series_resistor_ohm
    coil = CoilSineProtocol(frequencies_hz=tuple(options.frequencies_hz), gap_m=p.setpoint_gap_m,
                            bias_voltage_v=round((p.resistance_ohm + r) * p.equilibrium_current_a(p.setpoint_gap_m), 4))
    return model, force_law, coil


def record_experiment(protocol: Any, bag: Path, options: IdentificationDemoOptions, rate_hz: float) -> dict[str, Any]:
    """Run ``protocol`` on the simulated rig of ``options`` (a fresh lock-step graph at ``rate_hz``,
    the sensors' noise on) and record it into ``bag``; what ran."""
    from maglev_experiments.rig.graph import GraphOptions
    from maglev_experiments.rig.session import SessionOptions, private_domain_id, run_experiments

    settings: dict[str, float | int | str | bool] = {
        "gap_noise_m": float(options.gap_noise_m), "current_noise_a": float(options.current_noise_a),
        "noise_seed": int(options.noise_seed)}
    # (open_loop from the start: the protocols switch to it anyway, and no feedback law is needed to
    # hold a body the fixture holds: the eddy coil's five states have no pd law)
    graph = GraphOptions(model=options.model, params=options.params, controller="open_loop", rate_hz=rate_hz,
                         plant_settings=settings)
    session = SessionOptions(graph=graph, attach="never", quiet=True,
                             domain_id=options.domain_id if options.domain_id is not None else private_domain_id())
    params = {k: v for k, v in protocol.describe().items() if k != "protocol"}
    result = run_experiments([(protocol.name, params)], bag, session)
    if not result.success:
        raise RuntimeError(f"{protocol.name}: the experiment did not succeed: {result.message}")
    return {"bag": str(bag), "samples": result.samples, "wall_s": result.wall_s, "rate_hz": rate_hz,
            "plant_time_s": protocol.total_duration_s}


def _nominal(model_name: str, params: str | Path) -> Any:
    from maglev_plant.models import load_model

    return nominal_from_linear(load_model(model_name, str(params)).linearize())


def _poles_and_gain(nominal: Any) -> dict[str, Any]:
    return {"poles_rad_s": [float(p.real) for p in nominal.poles_rad_s], "gain": float(nominal.high_frequency_gain)}


def run_identification_demo(out_dir: Path | str, options: IdentificationDemoOptions | None = None, *,
                            on_stage: Callable[[str], None] | None = None,
                            figures_dir: Path | None = None) -> dict[str, Any]:
    """Record both experiments in ``out_dir`` (``force_law/``, ``coil_sine/``), identify, write
    ``identified.yaml`` and compare: the estimates next to the truth, the nominal model against the
    truth's linearisation and against Gnom (5.6). ``on_stage(label)`` is told what runs next;
    ``figures_dir``: write the PNG figures there too (``figures`` in the result)."""
    opts = options or IdentificationDemoOptions()
    out = Path(out_dir)
    started = time.perf_counter()
    model, force_plan, coil_plan = plan_experiments(opts)
    p = model.params
    say = on_stage or (lambda _label: None)
    say(f"force-law test: {len(force_plan.gaps_m)} shims, {force_plan.total_duration_s:.1f} s of plant time")
    runs = {"force_law": record_experiment(force_plan, out / "force_law", opts, opts.force_law_rate_hz)}
    say(f"coil sine test: {len(coil_plan.frequencies_hz)} frequencies, "
        f"{coil_plan.total_duration_s:.1f} s of plant time")
    runs["coil_sine"] = record_experiment(coil_plan, out / "coil_sine", opts, opts.coil_rate_hz)
    say("identifying")
    force_law = identify_force_law([out / "force_law"], gap_noise_m=opts.gap_noise_m or None)
    coil = identify_coil([out / "coil_sine"])
    base = opts.params or type(model).default_parameter_set
    params_file = write_parameter_set(
        identified_parameter_set(base, model=opts.model, force_law=force_law, coil=coil), out / "identified.yaml")
    identified = _nominal(opts.model, params_file)
    truth_nominal = nominal_from_linear(model.linearize()) if getattr(p, "coil_model", "A") == "A" else None
    thesis_poles, thesis_gain = thesis_gnom()
    truth = {"k_n_m2_a2": p.force_constant_n_m2_a2, "x0_m": p.gap_offset_m, "inductance_h": p.inductance_h,
             "resistance_ohm": p.resistance_ohm, "mass_kg": p.mass_kg, "coil_model": getattr(p, "coil_model", "")}
    op = force_law.line.operating_point
    if op is not None:
        gains = magnet_gains(k_n_m2_a2=p.force_constant_n_m2_a2, x0_m=p.gap_offset_m, gap_m=op.gap_m,
                             weight_n=p.mass_kg * p.gravity_m_s2)
        truth.update(current_a=gains.current_a, kx_n_per_m=gains.kx_n_per_m, ki_n_per_a=gains.ki_n_per_a)

    def against(poles: Any, gain: float) -> dict[str, Any]:
        return compare_models(identified.poles_rad_s, identified.high_frequency_gain, poles, gain).to_dict()

    nominal: dict[str, Any] = {
        "identified": _poles_and_gain(identified),
        "thesis_eq_5_6": {"poles_rad_s": list(THESIS_GNOM_POLES), "gain": THESIS_GNOM_GAIN},
        "against_thesis": against(thesis_poles, thesis_gain),
    }
    if truth_nominal is not None:
        nominal["truth"] = _poles_and_gain(truth_nominal)
        nominal["against_truth"] = against(truth_nominal.poles_rad_s, truth_nominal.high_frequency_gain)
    if op is not None:
        closed = hata_nominal(mass_kg=p.mass_kg, kx_n_per_m=op.kx_n_per_m, ki_n_per_a=op.ki_n_per_a,
                              inductance_h=coil.parameters.inductance_h, resistance_ohm=coil.parameters.resistance_ohm)
        nominal["closed_form_5_6"] = _poles_and_gain(closed)
    figures: dict[str, str] = {}
    if figures_dir is not None:
        from maglev_experiments.identification.plots import coil_figures, force_law_figures

        figures = {**force_law_figures(force_law, figures_dir), **coil_figures(coil, figures_dir)}
    return {
        "model": opts.model, "params": base, "figures": figures,
        "noise": {"gap_noise_m": opts.gap_noise_m, "current_noise_a": opts.current_noise_a,
                  "noise_seed": opts.noise_seed,
                  "gap_quantum_m": force_law.constants.gap_quantum_m},
        "force_law": force_law.summary(), "coil": coil.summary(), "truth": truth,
        "errors": _errors(force_law.summary(), coil.summary(), truth),
        "nominal": nominal, "runs": runs, "params_file": str(params_file),
        "wall_s": time.perf_counter() - started,
    }


def _errors(force_law: dict[str, Any], coil: dict[str, Any], truth: dict[str, Any]) -> dict[str, float]:
    """Relative error of each estimate against the truth (estimate / truth - 1)."""
    out = {}
    for key, estimate in (("k_n_m2_a2", force_law.get("k_n_m2_a2")), ("x0_m", force_law.get("x0_m")),
                          ("inductance_h", coil.get("inductance_h")), ("resistance_ohm", coil.get("resistance_ohm"))):
        if estimate is not None and truth.get(key):
            out[key] = float(estimate) / float(truth[key]) - 1.0
    return out
