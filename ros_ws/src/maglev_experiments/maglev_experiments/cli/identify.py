"""``maglev identify force-law | coil | model | demo``: a rig's parameters from its own recordings
(Hata 1998, chapter 5). Input in SI from the bags; options in the units their names say."""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    CliError,
    bag_directory,
    emit,
    load_plant,
    output_directory,
    output_file,
    progress_option,
    real,
)


def _ci(d: Mapping[str, Any], key: str, scale: float = 1.0, digits: int = 4) -> str:
    lo, hi = d[f"{key}_ci"]
    return f"{d[key] * scale:.{digits}g} (95 % CI {lo * scale:.{digits}g} .. {hi * scale:.{digits}g})"

def force_law_command(bags: Sequence[Path], *, mass_kg: float | None = None, operating_gap_m: float | None = None,
                      gap_noise_m: float | None = None, plots: Path | None = None) -> tuple[Any, dict[str, Any]]:
    """Identify the force law; the result and its summary (with ``figures`` when ``plots``)."""
    from maglev_experiments.identification.workflow import identify_force_law

    result = identify_force_law(bags, mass_kg=mass_kg, operating_gap_m=operating_gap_m, gap_noise_m=gap_noise_m)
    summary = result.summary()
    if plots is not None:
        from maglev_experiments.identification.plots import force_law_figures

        summary["figures"] = force_law_figures(result, plots)
    return result, summary


def coil_command(bags: Sequence[Path], *, nominal_below_hz: float = 10.0, hold: str = "zoh_rl",
                 plots: Path | None = None) -> tuple[Any, dict[str, Any]]:
    """Identify the coil; the result and its summary (with ``figures`` when ``plots``)."""
    from maglev_experiments.identification.workflow import identify_coil

    result = identify_coil(bags, nominal_below_hz=nominal_below_hz, hold=hold)  # type: ignore[arg-type]
    summary = result.summary()
    if plots is not None:
        from maglev_experiments.identification.plots import coil_figures

        summary["figures"] = coil_figures(result, plots)
    return result, summary


def force_law_text(s: Mapping[str, Any]) -> str:
    lines = [f"force law (Hata 5.1.1, eq. 5.2) from {sum(p['success'] for p in s['points'])} of "
             f"{len(s['points'])} drop-offs, weight {s['weight_n']:.4g} N ({s['constants_from']}):",
             f"  k   = {_ci(s, 'k_n_m2_a2')} N m^2/A^2",
             f"  x0  = {_ci(s, 'x0_m', 1e3)} mm"]
    if "current_a" in s:
        lines += [f"  at X = {s['operating_gap_m'] * 1e3:.3f} mm: I = {_ci(s, 'current_a')} A, "
                  f"Kx = {_ci(s, 'kx_n_per_m')} N/m, Ki = {_ci(s, 'ki_n_per_a')} N/A"]
    if "tangent" in s:
        t = s["tangent"]
        lines.append(f"  Hata's tangent at X: k = {t['k_n_m2_a2']:.4g} N m^2/A^2, x0 = {t['x0_m'] * 1e3:.4g} mm")
    if "selection" in s:
        lines.append(f"  ideal law against appendix B (B.11): {s['selection']['message']}")
    for p in s["points"]:
        if not p["success"]:
            lines.append(f"  {p['shim_gap_m'] * 1e3:.3f} mm: no drop-off ({p['message']})")
    lines += [f"  figure: {path}" for path in s.get("figures", {}).values()]
    return "\n".join(lines)


def coil_text(s: Mapping[str, Any]) -> str:
    lines = [f"coil (Hata 5.1.3, eq. 5.3) through r = {s['series_resistor_ohm']:g} ohm, "
             f"{len(s['points'])} frequencies:",
             f"  L0 = {_ci(s, 'inductance_h')} H, R0 = {_ci(s, 'resistance_ohm')} ohm "
             f"(mean of {s['n_nominal']} points at or below {s['nominal_below_hz']:g} Hz)",
             f"  over all frequencies: L {s['inductance_min_h']:.4g} .. {s['inductance_max_h']:.4g} H, "
             f"R {s['resistance_min_ohm']:.4g} .. {s['resistance_max_ohm']:.4g} ohm"]
    if not s["success"]:
        lines.append(f"  warning: {s['message']}")
    lines += [f"  {p['frequency_hz']:8.3f} Hz: L {p['inductance_h']:.4g} H, R {p['resistance_ohm']:.4g} ohm"
              for p in s["points"]]
    lines += [f"  figure: {path}" for path in s.get("figures", {}).values()]
    return "\n".join(lines)


def _split_bags(bags: Sequence[Path]) -> tuple[list[Path], list[Path]]:
    """The force-law bags and the coil bags among ``bags`` (by the protocol their metadata names)."""
    from maglev_experiments.analysis.bag_analysis import bag_metadata

    force, coil = [], []
    for bag in bags:
        meta = bag_metadata(bag).experiment
        protocol = meta.protocol if meta is not None else None
        if protocol == "force_law":
            force.append(bag)
        elif protocol == "coil_sine":
            coil.append(bag)
        else:
            raise CliError(f"{bag}: a {protocol or 'non-experiment'} bag; identify model takes force_law and "
                           "coil_sine recordings")
    return force, coil


def model_command(bags: Sequence[Path], out: Path, *, base: str | None = None, name: str | None = None,
                  mass_kg: float | None = None) -> dict[str, Any]:
    """Write the identified parameter set ``out`` from force-law and/or coil bags; what went in."""
    from maglev_experiments.analysis.bag_analysis import bag_metadata
    from maglev_experiments.identification.errors import IdentificationInputError
    from maglev_experiments.identification.parameter_file import identified_parameter_set, write_parameter_set
    from maglev_experiments.identification.workflow import identify_coil, identify_force_law

    force_bags, coil_bags = _split_bags(bags)
    meta = bag_metadata(bags[0]).experiment
    assert meta is not None  # (_split_bags refused bags without experiment metadata)
    force = identify_force_law(force_bags, mass_kg=mass_kg) if force_bags else None
    coil = identify_coil(coil_bags) if coil_bags else None
    base_set = base or meta.param_set
    if not base_set:
        raise CliError("--base: the bag names no parameter set; give the set to start from")
    if base is not None:
        load_plant(meta.model, base, params_option="--base")  # (a bad --base named as such)
    try:
        content = identified_parameter_set(base_set, model=meta.model, force_law=force, coil=coil, name=name)
    except IdentificationInputError as exc:
        if exc.argument != "base":
            raise
        raise CliError(f"--base {base_set}: {str(exc).removeprefix('base: ')}") from None
    written = write_parameter_set(content, out)
    keys = (["force_constant_n_m2_a2", "gap_offset_m"] if force is not None else []) + (
        ["resistance_ohm", "inductance_h"] if coil is not None else [])
    return {"params_file": str(written), "model": meta.model, "base": base_set, "name": content["name"],
            "force_law": None if force is None else force.summary(), "coil": None if coil is None else coil.summary(),
            "changed": {key: content["parameters"][key] for key in keys}}


def model_text(r: Mapping[str, Any]) -> str:
    changed = ", ".join(f"{k} = {v:.5g}" for k, v in r["changed"].items())
    return (f"wrote {r['params_file']} ({r['model']}, from {r['base']}): {changed}\n"
            f"use it with --params {r['params_file']}")


def demo_text(r: Mapping[str, Any]) -> str:
    truth, err = r["truth"], r["errors"]
    lines = [f"identify demo: {r['model']} ({r['params']}), gap noise {r['noise']['gap_noise_m'] * 1e6:g} um rms "
             f"+ ADC {r['noise']['gap_quantum_m'] * 1e6:.3g} um, current noise {r['noise']['current_noise_a'] * 1e3:g} "
             "mA rms; estimate (95 % CI) against the truth:"]
    for label, section, key, scale, unit in (("k", "force_law", "k_n_m2_a2", 1.0, "N m^2/A^2"),
                                             ("x0", "force_law", "x0_m", 1e3, "mm"),
                                             ("L0", "coil", "inductance_h", 1.0, "H"),
                                             ("R0", "coil", "resistance_ohm", 1.0, "ohm")):
        lines.append(f"  {label:3s} {_ci(r[section], key, scale, 5)} {unit}; truth {truth[key] * scale:.5g} "
                     f"({err.get(key, math.nan) * 100:+.3f} %)")
    n = r["nominal"]
    lines.append(f"  nominal model from {r['params_file']}: poles "
                 f"{', '.join(f'{p:.2f}' for p in n['identified']['poles_rad_s'])} rad/s, gain "
                 f"{n['identified']['gain']:.4g}; against Gnom (5.6): poles within "
                 f"{n['against_thesis']['max_pole_relative_error'] * 100:.2f} %, gain "
                 f"{n['against_thesis']['gain_relative_error'] * 100:.2f} %")
    if "against_truth" in n:
        lines.append(f"  against the truth's linearisation: poles within "
                     f"{n['against_truth']['max_pole_relative_error'] * 100:.3f} %, gain "
                     f"{n['against_truth']['gain_relative_error'] * 100:.3f} %")
    lines += [f"  bag: {run['bag']} ({run['plant_time_s']:.1f} s of plant time at {run['rate_hz']:g} Hz, "
              f"{run['wall_s']:.1f} s)" for run in r["runs"].values()]
    lines += [f"  figure: {path}" for path in r.get("figures", {}).values()]
    return "\n".join(lines)


def _handle_force_law(args: argparse.Namespace) -> int:
    gap = None if args.operating_gap_mm is None else args.operating_gap_mm * 1e-3
    noise = None if args.gap_noise_um is None else args.gap_noise_um * 1e-6
    _, summary = force_law_command(args.bags, mass_kg=args.mass_kg, plots=args.plots, operating_gap_m=gap,
                                   gap_noise_m=noise)
    emit(summary, args.json, force_law_text)
    return 0 if summary["success"] else 1


def _handle_coil(args: argparse.Namespace) -> int:
    _, summary = coil_command(args.bags, nominal_below_hz=args.nominal_below_hz, hold=args.hold, plots=args.plots)
    emit(summary, args.json, coil_text)
    return 0 if summary["success"] else 1


def _handle_model(args: argparse.Namespace) -> int:
    emit(model_command(args.bags, args.out, base=args.base, name=args.name, mass_kg=args.mass_kg), args.json,
         model_text)
    return 0


def _handle_demo(args: argparse.Namespace) -> int:
    import tempfile

    from maglev_experiments.rig.identification import (
        IdentificationDemoOptions,
        run_identification_demo,
        stage_printer,
    )

    plant = load_plant(args.model, args.params)  # (a bad --model or --params named as such)
    if plant.command_mode != "voltage":
        raise CliError(f"--model {args.model}: is current-driven; the coil sine test needs a voltage-driven "
                       "coil (ball_hata)")
    quick = {"gaps_m": (3.0e-3, 4.5e-3, 6.0e-3, 7.5e-3, 8.8e-3), "frequencies_hz": (1.0, 2.0, 5.0, 20.0, 50.0),
             "coil_rate_hz": 2000.0} if args.quick else {}
    options = IdentificationDemoOptions(model=args.model, params=args.params or "",
                                        gap_noise_m=args.gap_noise_um * 1e-6,
                                        current_noise_a=args.current_noise_ma * 1e-3, noise_seed=args.seed,
                                        **quick)  # type: ignore[arg-type]
    out = args.out or Path(tempfile.mkdtemp(prefix="maglev-identify-"))
    for sub in ("force_law", "coil_sine"):
        if (out / sub).exists():
            raise CliError(f"--out {out}: holds {sub}/ already; a bag is never overwritten: give a new directory")
    result = run_identification_demo(out, options, on_stage=stage_printer("maglev identify demo"),
                                     figures_dir=None if args.no_plots else out / "figures")
    emit(result, args.json, demo_text)
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "identify", help=help_of("identify"),
        description="Hata (1998) chapter 5 from recordings: the force law from drop-off currents at fixed gaps "
        "(maglev experiment force_law), the coil's L and R from a sine test through a series resistor "
        "(maglev experiment coil_sine), and a parameter set built from them.")
    sub = p.add_subparsers(dest="identify_command", metavar="SUBCOMMAND", required=True)

    def common(q: argparse.ArgumentParser, plots: bool = True) -> None:
        q.add_argument("bags", nargs="+", type=bag_directory, metavar="BAG", help="recorded bag directories")
        if plots:
            q.add_argument("--plots", type=output_directory, metavar="DIR", help="write PNG figures into DIR")
        q.add_argument("--json", action="store_true", help="print JSON for scripts")

    def mass(q: argparse.ArgumentParser) -> None:
        q.add_argument("--mass-kg", type=real("kg", gt=0), default=None,
                       help="the body's mass, kg (default: the recorded rig's parameter set's)")

    f = sub.add_parser("force-law", help="k and x0 (Table 5.1.1) from force_law bags",
                       description="Drop-off current of every shim (release found by a fit of the gap's departure), "
                       "the ideal law (5.2) by weighted least squares with 95 % intervals, Hata's tangent at the "
                       "operating gap, and the non-ideal law of appendix B (B.11) with the choice between them.")
    common(f)
    mass(f)
    f.add_argument("--operating-gap-mm", type=real("mm", gt=0), default=None,
                   help="X for I, Kx and Ki, mm (default: the parameter set's set point)")
    f.add_argument("--gap-noise-um", type=real("um", ge=0), default=None,
                   help="the gap sensor's noise rms, um (default: estimated from the held record)")
    f.set_defaults(handler=_handle_force_law)

    c = sub.add_parser("coil", help="L0 and R0 (Table 5.1.5) from coil_sine bags",
                       description="Gain and phase of the voltage across the series resistor against the coil "
                       "voltage at every frequency, L and R by eq. (5.3), L0 and R0 as their means at or below "
                       "--nominal-below-hz with 95 % intervals.")
    common(c)
    c.add_argument("--nominal-below-hz", type=real("Hz", gt=0), default=10.0,
                   help="L0, R0 are the means of the points at or below this frequency, Hz (Hata: 10)")
    c.add_argument("--hold", choices=("zoh_rl", "half_sample", "none"), default="zoh_rl",
                   help="how the sampled voltage is read: zoh_rl undoes the zero-order hold of an R-L coil "
                   "exactly (default), half_sample shifts by half a sample, none takes the samples as they are")
    c.set_defaults(handler=_handle_coil)

    m = sub.add_parser("model", help="write a parameter set (--params FILE) from force_law and coil_sine bags",
                       description="The recorded rig's parameter set with k, x0 (force law) and R0, L0 (coil, "
                       "coil_model A) replaced by the identified values; the notes say what came from where.")
    common(m, plots=False)
    mass(m)
    m.add_argument("--out", type=output_file, required=True, metavar="FILE", help="the parameter set to write (YAML)")
    m.add_argument("--base", default=None, help="parameter set to start from (default: the one the bags name)")
    m.add_argument("--name", default=None, help="the set's name (default: <base>_identified)")
    m.set_defaults(handler=_handle_model)

    d = sub.add_parser("demo", help="identify the simulated rig through the graph and compare with the truth",
                       description="Runs force_law then coil_sine on the simulated rig (lock-step graph, recorded), "
                       "identifies both, writes identified.yaml and compares its nominal model with Gnom (5.6).")
    d.add_argument("--model", default="ball_hata", help="plant model (voltage-driven: ball_hata)")
    d.add_argument("--params", default=None, help="parameter set name or YAML file (default: the model's)")
    d.add_argument("--out", type=output_directory, default=None, metavar="DIR",
                   help="where the bags, identified.yaml and figures go (default: a new temporary directory)")
    d.add_argument("--gap-noise-um", type=real("um", ge=0), default=1.0, help="gap sensor noise rms, um (default 1)")
    d.add_argument("--current-noise-ma", type=real("mA", ge=0), default=1.0,
                   help="current sensor noise rms, mA (default 1)")
    d.add_argument("--seed", type=int, default=1, help="noise seed (default 1)")
    d.add_argument("--quick", action="store_true", help="5 shims and 5 frequencies at 2 kHz: a shorter run")
    d.add_argument("--no-plots", action="store_true", help="write no figures")
    d.add_argument("--json", action="store_true", help="print JSON for scripts")
    progress_option(d)
    d.set_defaults(handler=_handle_demo)
