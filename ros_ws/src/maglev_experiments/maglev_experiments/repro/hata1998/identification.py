"""Chapter 5 of the reproduction: the rig identified from its own recordings, next to Tables 5.1.1
and 5.1.5 and Gnom (5.6).

Two runs of ``maglev identify demo``'s machinery (:mod:`maglev_experiments.rig.identification`):
the ``hata1998`` rig (coil model A) with both experiments, which must give back the parameter set
it was simulated with; and the sine test alone on the same rig with the eddy-current coil (model
``eddy``, ``hata1998``'s ladder), whose L falls with frequency as the thesis's Fig. 5.4 does, to set
next to Table 5.1.5's ranges. Hata's appendix-B law (B.11) is fitted beside the ideal one on the
force-law points, and its printed example is checked against Table 5.1.1.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

#: Table 5.1.1 (X, x0, I, k, Kx, Ki) and Table 5.1.5 (L0, L range, R0, R range), SI.
THESIS_TABLE_5_1_1 = {"operating_gap_m": 5.00e-3, "x0_m": -1.76e-3, "current_a": 0.789, "k_n_m2_a2": 1.71e-4,
                      "kx_n_per_m": 6.27e3, "ki_n_per_a": 25.7}
THESIS_TABLE_5_1_5 = {"inductance_h": 0.859, "inductance_min_h": 0.652, "inductance_max_h": 1.09,
                      "resistance_ohm": 24.8, "resistance_min_ohm": 19.9, "resistance_max_ohm": 32.0}
#: Appendix B's example of (B.11): f (N), k (N m^2/A^2), b1 (1/m), C1 (A).
THESIS_B11 = {"weight_n": 10.15, "k_n_m2_a2": 1.71e-4, "b1_per_m": 60.0, "c1_a": 0.1805}


def b11_current_a(gap_m: float) -> float:
    """Eq. (B.11) with appendix B's printed values, A."""
    b = THESIS_B11
    return math.sqrt(b["weight_n"] / b["k_n_m2_a2"]) * gap_m / (1.0 - b["b1_per_m"] * gap_m) + b["c1_a"]


def chapter5(out: Path) -> dict[str, Any]:
    """Run both identifications into ``out`` (bags, identified.yaml, figures); the section's summary."""
    from maglev_experiments.identification.plots import coil_figures
    from maglev_experiments.identification.workflow import identify_coil
    from maglev_experiments.rig.identification import (
        HATA_FREQUENCIES_HZ,
        IdentificationDemoOptions,
        plan_experiments,
        record_experiment,
        run_identification_demo,
        stage_printer,
    )
    from maglev_plant.models.parameter_sets import write_derived_parameter_set

    out.mkdir(parents=True, exist_ok=True)
    options = IdentificationDemoOptions(frequencies_hz=HATA_FREQUENCIES_HZ)
    say = stage_printer("maglev repro hata1998: chapter 5")
    nominal = run_identification_demo(out / "model_A", options, figures_dir=out / "figures", on_stage=say)
    figures = dict(nominal["figures"])
    eddy_params = write_derived_parameter_set("ball_hata", "hata1998", {"coil_model": "eddy"},
                                              out / "eddy" / "hata1998_eddy.yaml",
                                              derived_by="maglev repro hata1998 (chapter 5)")
    eddy_options = IdentificationDemoOptions(params=str(eddy_params), frequencies_hz=HATA_FREQUENCIES_HZ)
    _, _, coil_plan = plan_experiments(eddy_options)
    say(f"coil sine test on the eddy-current coil: {len(coil_plan.frequencies_hz)} frequencies, "
        f"{coil_plan.total_duration_s:.1f} s of plant time")
    eddy_run = record_experiment(coil_plan, out / "eddy" / "coil_sine", eddy_options, eddy_options.coil_rate_hz)
    eddy = identify_coil([out / "eddy" / "coil_sine"])
    figures.update(coil_figures(eddy, out / "figures", prefix="coil_eddy"))
    return {
        "model_A": nominal, "eddy": {"coil": eddy.summary(), "run": eddy_run, "params_file": str(eddy_params)},
        "thesis": {"table_5_1_1": THESIS_TABLE_5_1_1, "table_5_1_5": THESIS_TABLE_5_1_5, "b11": THESIS_B11,
                   "b11_current_at_5mm_a": b11_current_a(5.0e-3)},
        "figures": figures,
    }


def _row(label: str, thesis: float, ours: Any, unit: str, scale: float = 1.0, note: str = "") -> str:
    if isinstance(ours, dict):
        value, (lo, hi) = ours["value"], ours["ci"]
        text = f"{value * scale:.4g} ({lo * scale:.4g} .. {hi * scale:.4g})"
    else:
        text = "-" if ours is None else f"{ours * scale:.4g}"
    return f"| {label} | {thesis * scale:.4g} | {text} | {unit} | {note} |"


def _with_ci(summary: dict[str, Any], key: str) -> dict[str, Any]:
    return {"value": summary[key], "ci": summary[f"{key}_ci"]}


def report_lines(section: dict[str, Any], report_dir: Path) -> list[str]:
    """The chapter-5 section of ``report.md`` (written in ``report_dir``: figure links are relative)."""
    a, eddy, thesis = section["model_A"], section["eddy"]["coil"], section["thesis"]
    fl, coil, truth = a["force_law"], a["coil"], a["truth"]
    t1, t5 = thesis["table_5_1_1"], thesis["table_5_1_5"]
    noise = a["noise"]
    lines = [
        "", "## Chapter 5: the rig identified from its own recordings", "",
        "The force-law test (drop-off currents at 12 shims, 3.0-8.8 mm, 1 kHz) and the coil sine test "
        f"({len(coil['points'])} frequencies, 1-300 Hz through r = {coil['series_resistor_ohm']:g} ohm, 10 kHz) "
        "run through the graph on the simulated `hata1998` rig and are recorded; `maglev identify` reads the bags. "
        f"Sensors: gap quantised by the 16-bit ADC ({noise['gap_quantum_m'] * 1e6:.3g} um) with "
        f"{noise['gap_noise_m'] * 1e6:g} um rms noise, current with {noise['current_noise_a'] * 1e3:g} mA rms. "
        "The simulated rig *is* Table 5.1.1 / 5.1.5 (model A), so the identification must give those values "
        "back; 95 % intervals in brackets.",
        "", "### Table 5.1.1 (force law)", "",
        "| quantity | thesis | identified (95 % CI) | unit | note |", "|---|---|---|---|---|",
        _row("X", t1["operating_gap_m"], fl.get("operating_gap_m"), "mm", 1e3, "the operating gap (set point)"),
        _row("x0", t1["x0_m"], _with_ci(fl, "x0_m"), "mm", 1e3, f"truth {truth['x0_m'] * 1e3:.4g} mm"),
        _row("I", t1["current_a"], _with_ci(fl, "current_a"), "A", 1.0,
             f"truth {truth.get('current_a', math.nan):.4g} A (g = 9.8)"),
        _row("k", t1["k_n_m2_a2"], _with_ci(fl, "k_n_m2_a2"), "N m^2/A^2", 1.0, f"truth {truth['k_n_m2_a2']:.4g}"),
        _row("Kx", t1["kx_n_per_m"], _with_ci(fl, "kx_n_per_m"), "N/m", 1.0,
             f"truth {truth.get('kx_n_per_m', math.nan):.4g}"),
        _row("Ki", t1["ki_n_per_a"], _with_ci(fl, "ki_n_per_a"), "N/A", 1.0,
             f"truth {truth.get('ki_n_per_a', math.nan):.4g}"),
        "", "### Table 5.1.5 (coil)", "",
        "| quantity | thesis | model A (95 % CI) | eddy coil | unit |", "|---|---|---|---|---|",
    ]
    for label, key in (("L0", "inductance_h"), ("L min", "inductance_min_h"), ("L max", "inductance_max_h"),
                       ("R0", "resistance_ohm"), ("R min", "resistance_min_ohm"), ("R max", "resistance_max_ohm")):
        ours = f"{coil[key]:.4g}" + (f" ({coil[key + '_ci'][0]:.4g} .. {coil[key + '_ci'][1]:.4g})"
                                     if key + "_ci" in coil else "")
        lines.append(f"| {label} | {t5[key]:.4g} | {ours} | {eddy[key]:.4g} | {'H' if 'induct' in key else 'ohm'} |")
    n = a["nominal"]
    sel = fl.get("selection", {})
    lines += [
        "",
        f"The errors against the simulated truth: k {a['errors']['k_n_m2_a2'] * 100:+.3f} %, x0 "
        f"{a['errors']['x0_m'] * 100:+.3f} %, L0 {a['errors']['inductance_h'] * 100:+.3f} %, R0 "
        f"{a['errors']['resistance_ohm'] * 100:+.3f} %. Model A's L and R do not depend on frequency, so its "
        "ranges are the scatter of the estimates; R is ill-conditioned at high frequency (the phase nears 90 "
        "degrees), which is where the thesis's spread is widest too. The eddy-current coil (the ladder of "
        "`hata1998`'s notes) brings L down with frequency as Fig. 5.4 does; its L0 is the low-frequency "
        f"inductance, so it stays at 0.859 H. Its ladder was chosen (those notes) to give Table 5.1.5's L_min "
        f"at 300 Hz, and does ({eddy['inductance_min_h']:.3g} H against 0.652 H), but it also puts the "
        f"eddy losses into R: {eddy['resistance_max_ohm']:.3g} ohm at the top of the sweep against the "
        "thesis's 32.0 ohm. The thesis's R range says the real coil's eddy currents are far weaker in R than "
        "this ladder; fitting the ladder to both L(f) and R(f) of a real recording is the next step, not done "
        "here.",
        "", "### Gnom (5.6) from the identified parameter set", "",
        "| | poles (rad/s) | gain |", "|---|---|---|",
        f"| thesis (5.6) | {', '.join(f'{p:g}' for p in n['thesis_eq_5_6']['poles_rad_s'])} | "
        f"{n['thesis_eq_5_6']['gain']:g} |",
        f"| identified ({Path(a['params_file']).name}, linearised) | "
        f"{', '.join(f'{p:.2f}' for p in n['identified']['poles_rad_s'])} | {n['identified']['gain']:.4g} |",
        "",
        f"Poles within {n['against_thesis']['max_pole_relative_error'] * 100:.2f} % and gain within "
        f"{n['against_thesis']['gain_relative_error'] * 100:.2f} % of (5.6) (the thesis rounds R0/L0 = 28.87 "
        "to 28.8 and uses I = 0.789 A where g = 9.8 gives 0.791 A).",
        "", "### The non-ideal law of appendix B", "",
        f"On these points: {sel.get('message', 'not fitted (fewer than 4 gaps)')}. The simulated magnet follows "
        "the ideal law, so the data support it; Hata's measured curve (Fig. 5.2) bends, which is why he fitted a "
        "tangent at X and derived (B.11). Appendix B's printed example (f = 10.15 N, k = 1.71e-4, b1 = 60 1/m, "
        f"C1 = 0.1805 A) gives {thesis['b11_current_at_5mm_a']:.3g} A at 5 mm against Table 5.1.1's 0.789 A: it "
        "shows the curve's shape, not the rig's values, so it is not a parameter set we could simulate.",
        "",
    ]
    lines += [f"![{name}]({Path(path).resolve().relative_to(report_dir.resolve())})"
              for name, path in section["figures"].items()]
    return lines
