"""``maglev trials run``: randomised impulse trials of any model and law (success rate, settling time)."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    CliError,
    check_law_settings,
    count,
    emit,
    input_file,
    load_plant,
    output_file,
    parse_assignments,
    progress_option,
    real,
)
from maglev_experiments.progress import progress_enabled
from maglev_experiments.simulation.trials import (
    ImpulseSpec,
    Randomisation,
    SchedulerError,
    TrialSpec,
    TrialSpecError,
    get_scheduler,
    run_trials,
)

# TrialSpec fields whose option is not ``--`` + the field name with dashes.
_OPTION = {"impulse": "--impulse", "parameter_set": "--params", "overrides": "--set", "law_settings": "--law-set",
           "design_overrides": "--design-set", "design_parameter_set": "--design-params",
           "success_criterion": "--success",
           "sensor_noise_std_m": "--noise-m", "initial_gap_offset_m": "--offset-m",
           "impulse_jitter_samples": "--jitter", "rest_gap_jitter_m": "--rest-jitter-m"}


def scheduler_name(text: str) -> str:
    """An argparse type: a registered scheduler (``local``, ``serial``) or a Dask address (``host:port``)."""
    if ":" not in text:
        try:
            get_scheduler(text)  # (a named scheduler is built cheaply; nothing connects or starts)
        except SchedulerError as exc:
            raise argparse.ArgumentTypeError(str(exc).removeprefix("scheduler: ")) from None
    return text


def option_of(field: str) -> str:
    """The CLI option of a ``TrialSpecError`` field (``"randomisation.sensor_noise_std_m"`` -> ``--noise-m``)."""
    head, _, tail = field.partition(".")
    if head in ("overrides", "law_settings", "design_overrides"):
        return f"{_OPTION[head]} {tail}".rstrip()
    name = tail or head
    return _OPTION.get(name, "--" + name.replace("_", "-"))


def trials_run(*, model: str, params: str | None, overrides: Mapping[str, float], law: str,
               law_settings: Mapping[str, float], controller_file: str | None, impulse: float, pulse_s: float,
               at_s: float, target: str, band_m: float, hold_s: float, duration_s: float, rate_hz: float, n: int,
               noise_m: float, offset_m: float, jitter: bool, resistance_drift: float,
               resistance_field: str | None, seed: int, scheduler: str, workers: int | None,
               csv: Path | None, quiet: bool, design_overrides: Mapping[str, float] | None = None,
               bias: str = "levitated", success_criterion: str = "setpoint", start: str = "setpoint",
               rest_jitter_m: float = 0.0, design_params: str | None = None) -> dict[str, Any]:
    """Run ``n`` trials (units as the option names say) and return the summary with the spec and wall time."""
    spec = TrialSpec(
        model=model, law=law, rate_hz=rate_hz, duration_s=duration_s,
        impulse=ImpulseSpec(impulse, pulse_s=pulse_s, at_s=at_s, target=target),  # type: ignore[arg-type]
        band_m=band_m, hold_s=hold_s, parameter_set=params, overrides=dict(overrides),
        law_settings=dict(law_settings), controller_file=controller_file,
        design_overrides=None if design_overrides is None else dict(design_overrides),
        design_parameter_set=design_params, bias=bias,
        success_criterion=success_criterion, start=start,
        randomisation=Randomisation(sensor_noise_std_m=noise_m, initial_gap_offset_m=offset_m,
                                    impulse_jitter_samples=1.0 if jitter else 0.0,
                                    resistance_drift=resistance_drift, resistance_field=resistance_field,
                                    rest_gap_jitter_m=rest_jitter_m),
        seed=seed,
    )
    ts = run_trials(spec, n, scheduler=scheduler, workers=workers, progress=(lambda *a: None) if quiet else None)
    out: dict[str, Any] = {"summary": ts.summary.to_dict(), "scheduler": ts.scheduler, "wall_s": ts.wall_s,
                           "spec": spec.to_dict()}
    if csv is not None:
        out["csv"] = str(ts.write_csv(csv))
    return out


def _text(r: Mapping[str, Any]) -> str:
    s = r["summary"]

    def sec(v: float | None) -> str:
        return "-" if v is None else f"{v:.4f} s"

    lines = [f"trials: {s['n_trials']} on {r['scheduler']} in {r['wall_s']:.1f} s",
             f"success_rate: {s['success_rate']:.3f} ({s['n_success']}/{s['n_trials']}); failures "
             + ", ".join(f"{k} {v}" for k, v in s["failures"].items()),
             f"settling median {sec(s['settling_median_s'])}, q1 {sec(s['settling_q1_s'])}, "
             f"q3 {sec(s['settling_q3_s'])}"]
    offset = s.get("final_offset_median_m")
    lines.append(f"steady levitation anywhere: {s.get('n_steady', 0)}/{s['n_trials']}"
                 + ("" if offset is None else f", median |final gap - set point| {offset * 1e3:.4f} mm"))
    if s["peak_deviation_median_m"] is not None:
        lines.append(f"peak deviation median {s['peak_deviation_median_m'] * 1e3:.4f} mm")
    if "csv" in r:
        lines.append(f"csv: {r['csv']}")
    return "\n".join(lines)


def _handle(args: argparse.Namespace) -> int:
    if args.resistance_drift and not args.resistance_field:
        raise CliError("--resistance-field: needed with --resistance-drift (the model's coil-resistance parameter)")
    check_trial_inputs(args)
    try:
        result = _run(args)
    except TrialSpecError as exc:
        message = str(exc).partition(": ")[2] or str(exc)
        raise CliError(f"{option_of(exc.field)}: {message}") from None
    except SchedulerError as exc:
        raise CliError(f"--{exc}" if str(exc).startswith("scheduler:") else str(exc)) from None
    emit(result, args.json, _text)
    return 0


def check_trial_inputs(args: argparse.Namespace) -> None:
    """The model, parameter set, law and its settings, checked here (a worker process must never be
    the first to find them bad: its error would come back as a broken pool, not as this message)."""
    plant = load_plant(args.model, args.params, parse_assignments(args.set))
    designed_on = parse_assignments(args.design_set, option="--design-set") if args.design_set else None
    if designed_on is not None or args.design_params is not None:
        params, params_option = ((args.params, "--params") if args.design_params is None
                                 else (args.design_params, "--design-params"))
        load_plant(args.model, params, parse_assignments(args.set) if designed_on is None else designed_on,
                   params_option=params_option, set_option="--design-set" if designed_on is not None else "--set")
    check_law_settings(plant, args.law, {args.law: parse_assignments(args.law_set, option="--law-set")},
                       controller_option="--law", set_option="--law-set")


def _run(args: argparse.Namespace) -> dict[str, Any]:
    return trials_run(
        model=args.model, params=args.params, overrides=parse_assignments(args.set),
        law=args.law, law_settings=parse_assignments(args.law_set, option="--law-set"),
        controller_file=None if args.controller_file is None else str(args.controller_file),
        impulse=args.impulse, pulse_s=args.pulse_s, at_s=args.at_s,
        target=args.target, band_m=args.band_m, hold_s=args.hold_s, duration_s=args.duration_s,
        rate_hz=args.rate_hz, n=args.n, noise_m=args.noise_m, offset_m=args.offset_m, jitter=args.jitter,
        resistance_drift=args.resistance_drift, resistance_field=args.resistance_field, seed=args.seed,
        scheduler=args.scheduler, workers=args.workers, csv=None if args.csv is None else Path(args.csv),
        quiet=not progress_enabled(),
        design_overrides=None if args.design_set is None else parse_assignments(args.design_set, option="--design-set"),
        bias=args.bias, success_criterion=args.success, start=args.start, rest_jitter_m=args.rest_jitter_m,
        design_params=args.design_params,
    )


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("trials", help=help_of("trials"),
                              description="Randomised impulse trials of a closed loop (Hasegawa et al. 2006, "
                              "sec. 6.3): success = no contact or drop and every gap settled into the band.")
    sub = p.add_subparsers(dest="trials_command", metavar="SUBCOMMAND", required=True)
    r = sub.add_parser("run", help="run N trials and print the summary",
                       description="Design LAW once on the nominal MODEL, then run N trials, trial i with "
                       "conditions drawn from default_rng([seed, i]); identical results on every scheduler.")
    r.add_argument("--model", required=True, help="registered plant model (e.g. ball_hata, plate_hasegawa)")
    r.add_argument("--params", help="parameter set name or YAML path (default: the model's)")
    r.add_argument("--set", action="append", metavar="FIELD=VALUE",
                   help="model parameter override in SI units (repeatable), e.g. thickness_m=0.18e-3")
    r.add_argument("--design-set", action="append", metavar="FIELD=VALUE",
                   help="design the law on the model with these overrides instead of --set's (repeatable, SI), "
                   "e.g. --set thickness_m=0.18e-3 --design-set thickness_m=0.3e-3")
    r.add_argument("--design-params", metavar="SET",
                   help="design the law on this parameter set (name or YAML path) instead of the --params set, e.g. "
                   "--params hasegawa2006_rig --design-params hasegawa2006: the paper's model flown on the rig's")
    r.add_argument("--bias", choices=("levitated", "design"), default="levitated",
                   help="with --design-set or --design-params: run the law at the flown plant's equilibrium "
                   "(levitated, default) or at the design plant's")
    r.add_argument("--law", required=True, help="registered control law (pd, lqr, hinf, mu, ...)")
    r.add_argument("--law-set", action="append", metavar="K=V",
                   help="law setting (repeatable; units as `maglev controller laws` lists them)")
    r.add_argument("--controller-file", type=input_file, help="controller file for the file laws (hinf, mu)")
    r.add_argument("--impulse", type=real("V s, A s or N s"), required=True, metavar="V_S",
                   help="pulse area on every actuator input, in the command's unit times s (V s or A s); "
                   "with --target voice_coil a force impulse in N s")
    r.add_argument("--pulse-s", type=real("s", gt=0), default=0.002, metavar="S",
                   help="pulse length, s (default 0.002)")
    r.add_argument("--at-s", type=real("s", ge=0), default=0.1, metavar="S", help="pulse start, s (default 0.1)")
    r.add_argument("--target", choices=("actuators", "voice_coil"), default="actuators",
                   help="where the pulse acts (default actuators)")
    r.add_argument("--band-m", type=real("m", gt=0), required=True, metavar="M",
                   help="settling band half-width around every set-point gap, m")
    r.add_argument("--success", choices=("setpoint", "steady"), default="setpoint",
                   help="success = inside the band around the set point for good (default), or steady "
                   "levitation wherever it hangs (inside the band around its own final gaps)")
    r.add_argument("--hold-s", type=real("s", gt=0), default=0.2, metavar="S",
                   help="required final stay inside the band, s (default 0.2)")
    r.add_argument("--duration-s", type=real("s", gt=0), required=True, metavar="S", help="plant time per trial, s")
    r.add_argument("--rate-hz", type=real("Hz", gt=0), required=True, metavar="HZ", help="loop sample rate, Hz")
    r.add_argument("--n", type=count(1, what="trials"), required=True, metavar="N", help="number of trials (count)")
    r.add_argument("--noise-m", type=real("m", ge=0), default=0.0, metavar="M",
                   help="gap sensor noise std, m (default 0)")
    r.add_argument("--offset-m", type=real("m", ge=0), default=0.0, metavar="M",
                   help="half-width of the uniform initial gap offsets, m (default 0)")
    r.add_argument("--start", choices=("setpoint", "rest"), default="setpoint",
                   help="where a trial starts: levitated at the set point (default), or at rest on the supports "
                   "(the model's drop_gap_m; --set drop_gap_m=... moves them) with the coils off, so the law lifts it")
    r.add_argument("--rest-jitter-m", type=real("m", ge=0), default=0.0, metavar="M",
                   help="--start rest: half-width of the uniform variation of the supports' gap per trial, m "
                   "(default 0)")
    r.add_argument("--jitter", action="store_true", help="delay the pulse by U[0, 1) sample periods")
    r.add_argument("--resistance-drift", type=real("", ge=0, le=0.05), default=0.0, metavar="F",
                   help="half-width of the uniform relative coil-resistance drift, fraction <= 0.05 (default 0)")
    r.add_argument("--resistance-field", metavar="NAME",
                   help="model parameter holding the coil resistance, ohm (e.g. resistance_ohm)")
    r.add_argument("--seed", type=count(0, what="seed"), default=0, metavar="N", help="campaign seed, >= 0 (default 0)")
    r.add_argument("--scheduler", type=scheduler_name, default="local", metavar="local|serial|ADDRESS",
                   help="'local' process pool (default), 'serial', or a Dask address (tcp://host:8786)")
    r.add_argument("--workers", type=count(1, what="processes"), metavar="N",
                   help="processes of the local pool (count; default CPUs)")
    r.add_argument("--csv", type=output_file, metavar="FILE", help="write one row per trial to FILE")
    r.add_argument("--json", action="store_true", help="print the result as JSON (no progress bar unless --progress)")
    progress_option(r)
    r.set_defaults(handler=_handle)
