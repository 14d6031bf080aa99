"""``maglev experiment PROTOCOL``: run one recorded experiment, show progress, summarise, analyse."""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from maglev_experiments.analysis.bag_analysis import AnalyzeOptions
from maglev_experiments.analysis.errors import AnalysisError
from maglev_experiments.analysis.response import SweepOptions
from maglev_experiments.cli.bag import analyze_command, analyze_text
from maglev_experiments.cli.common import CliError, emit, progress
from maglev_experiments.graph import GraphOptions
from maglev_experiments.protocols import get_protocol, list_protocols, protocol_from_dict
from maglev_experiments.session import SessionOptions, SessionResult, run_experiments


def parse_params(items: Sequence[str] | None, params_json: str | None = None) -> dict[str, Any]:
    """``--params-json`` then ``--param name=value`` items (a value is JSON when it parses, else text)."""
    out: dict[str, Any] = {}
    if params_json:
        try:
            loaded = json.loads(params_json)
        except json.JSONDecodeError as exc:
            raise CliError(f"--params-json: not valid JSON: {exc}") from None
        if not isinstance(loaded, dict):
            raise CliError("--params-json: must be a JSON object")
        out.update(loaded)
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise CliError(f"--param {item!r}: expected name=value")
        try:
            out[name.strip()] = json.loads(text)
        except json.JSONDecodeError:
            out[name.strip()] = text
    return out


def split_settings(items: Sequence[str] | None) -> tuple[dict[str, float], dict[str, float]]:
    """``--set`` items: ``law.setting=value`` (controller) and ``field=value`` (plant parameter)."""
    law: dict[str, float] = {}
    plant: dict[str, float] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        try:
            value = float(text)
        except ValueError:
            raise CliError(f"--set {item!r}: expected name=number") from None
        if not sep or not name.strip():
            raise CliError(f"--set {item!r}: expected name=number")
        (law if "." in name else plant)[name.strip()] = value
    return law, plant


def derived_parameter_set(
    model: str, params: str | None, overrides: Mapping[str, float], outdir: Path
) -> Path:
    """Write the parameter set ``params`` (shipped name or YAML; default: the model's) with ``overrides``.

    The file is validated by loading the model from it; its ``name`` says what was changed.
    """
    from maglev_plant.models import load_model, model_class
    from maglev_plant.params import parameter_set_path

    base = params or model_class(model).default_parameter_set
    path = Path(base) if ("/" in base or base.endswith((".yaml", ".yml"))) else parameter_set_path(base)
    content = yaml.safe_load(path.read_text(encoding="utf-8"))
    unknown = [k for k in overrides if k not in content["parameters"]]
    if unknown:
        raise CliError(
            f"--set {unknown[0]}: not a parameter of {content['name']} (law settings are written law.setting)"
        )
    content["parameters"].update(overrides)
    changes = ", ".join(f"{k}={v:g}" for k, v in overrides.items())
    content["name"] = f"{content['name']}+{changes}"
    content["notes"] = f"{content.get('notes', '')}\nDerived by maglev experiment --set: {changes}."
    outdir.mkdir(parents=True, exist_ok=True)
    out = outdir / "plant_params.yaml"
    out.write_text(yaml.safe_dump(content, sort_keys=False), encoding="utf-8")
    load_model(model, str(out))  # raises ParameterError naming the field
    return out


def progress_printer(durations_s: Sequence[float], label: str) -> Callable[[int, Any], None]:
    """Feedback -> one progress bar over all goals (weighted by their plant time), ETA on stderr."""
    total = sum(durations_s)
    before = [sum(durations_s[:i]) for i in range(len(durations_s))]
    started, last = time.monotonic(), [0.0]

    def show(index: int, feedback: Any) -> None:
        now = time.monotonic()
        if now - last[0] < 0.2 and feedback.progress < 1.0:
            return
        last[0] = now
        done = before[index] + feedback.progress * durations_s[index]
        step = f" step {feedback.sweep_step}" if feedback.sweep_step >= 0 else ""
        where = f"{label}{step} {feedback.freq_hz:6.3f} Hz {feedback.amplitude_m * 1e3:6.3f} mm"
        # (kept below 100 %: the caller ends the line when the session is over)
        progress(where, min(done, 0.9999 * total), total, started_s=started, now_s=now)

    return show


def experiment_command(
    goals: Sequence[tuple[str, dict[str, Any]]],
    bag: Path,
    *,
    graph: GraphOptions,
    plant_overrides: Mapping[str, float] | None = None,
    attach: str = "auto",
    timeout_s: float | None = None,
    analyze: bool = True,
    plots_dir: Path | None = None,
    jump_ratio: float = SweepOptions.jump_ratio,
    show_progress: bool = False,
) -> dict[str, Any]:
    """Run ``goals`` into ``bag`` and analyse it; the dict ``--json`` prints."""
    for name, params in goals:
        protocol_from_dict(name, params)  # ProtocolError names the field before anything starts
    if bag.exists():
        raise CliError(f"--bag {bag}: exists already; a bag is never overwritten")
    scratch = Path(tempfile.mkdtemp(prefix="maglev_params_"))
    label = graph.params or "default set"
    if plant_overrides:
        derived = derived_parameter_set(graph.model, graph.params or None, plant_overrides, scratch)
        label = yaml.safe_load(derived.read_text(encoding="utf-8"))["name"]
        graph = dataclasses.replace(graph, params=str(derived))
    durations = [protocol_from_dict(n, p).total_duration_s for n, p in goals]
    feedback = progress_printer(durations, goals[0][0]) if show_progress else None
    try:
        session = run_experiments(
            goals, bag, SessionOptions(graph=graph, attach=attach, timeout_s=timeout_s), on_feedback=feedback
        )
    finally:
        if show_progress:
            sys.stderr.write("\n")
        if plant_overrides and bag.is_dir():
            shutil.copy(scratch / "plant_params.yaml", bag / "plant_params.yaml")
        shutil.rmtree(scratch, ignore_errors=True)
    result = session_dict(session, graph, label)
    if analyze and session.samples > 0:
        try:
            options = AnalyzeOptions(sweep=SweepOptions(jump_ratio=jump_ratio))
            result["analysis"] = analyze_command(bag, options=options, plots_dir=plots_dir)
        except (AnalysisError, ValueError) as exc:
            result["analysis_error"] = str(exc)
    return result


def session_dict(session: SessionResult, graph: GraphOptions, param_set: str) -> dict[str, Any]:
    """The run part of the ``--json`` output (``param_set``: how to name the rig's parameter set)."""
    out = session.to_dict()
    rec = session.recording
    out["messages_recorded"] = sum(t["written"] for t in rec["topics"].values())
    out["rig"] = (
        "attached to the running graph"
        if session.attached
        else f"in-process lock-step graph: {graph.model} ({param_set}), "
        f"{graph.controller}, {graph.rate_hz:g} Hz"
    )
    return out


def experiment_text(r: Mapping[str, Any]) -> str:
    """Human-readable summary."""
    rec = r["recording"]
    lost = "nothing lost" if rec["complete"] else f"LOST {rec['lost']}, mismatched {rec['mismatched']}"
    lines = [f"rig      {r['rig']}"]
    for g in r["goals"]:
        state = "succeeded" if g["success"] else f"{g['outcome'].upper()}: {g['message']}"
        lines.append(
            f"goal     {g['protocol']}: {state}; {g['samples']} samples in {g['wall_s']:.1f} s "
            f"({g['steps_per_s']:.0f} samples/s)"
        )
    lines.append(f"bag      {r['bag_dir']}: {r['messages_recorded']} messages, {lost}")
    if "analysis" in r:
        lines.append(analyze_text(r["analysis"]))
    if "analysis_error" in r:
        lines.append(f"analysis not possible: {r['analysis_error']}")
    return "\n".join(lines)


def _protocol_help() -> str:
    lines = ["protocols and their parameters (SI units in the names; --param name=value):"]
    for name in list_protocols():
        cls = get_protocol(name)
        fields = []
        for f in dataclasses.fields(cls):
            default = "" if f.default is dataclasses.MISSING else f"={f.default!r}"
            fields.append(f"{f.name}{default}")
        lines.append(f"  {name}: {', '.join(fields)}")
    return "\n".join(lines)


def _handle(args: argparse.Namespace) -> int:
    law_settings, plant_overrides = split_settings(args.set)
    graph = GraphOptions(
        model=args.model,
        params=args.params or "",
        controller=args.controller,
        rate_hz=args.rate,
        controller_settings=law_settings,
    )
    params = parse_params(args.param, args.params_json)
    result = experiment_command(
        [(args.protocol, params)],
        args.bag,
        graph=graph,
        plant_overrides=plant_overrides,
        attach=args.attach,
        timeout_s=args.timeout,
        analyze=not args.no_analysis,
        plots_dir=args.plots,
        jump_ratio=args.jump_ratio,
        show_progress=not args.json and (args.progress or sys.stderr.isatty()),
    )
    emit(result, args.json, experiment_text)
    if not result["success"]:
        print(f"maglev experiment: {result['message']}", file=sys.stderr)
        return 1
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``experiment``."""
    p = subparsers.add_parser(
        "experiment",
        help="run a protocol on the rig, record every topic into a bag, analyse it",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Brings up plant, controller, experiment and recorder in this process (lock-step), "
        "unless a plant node already runs on this ROS_DOMAIN_ID: then only the experiment and recorder "
        "nodes start and the goal goes to the running graph through the run_experiment action. Shows a "
        "progress bar with ETA, prints the result and the bag analysis; exits 1 with the reason when the "
        "plant faults (CONTACT, DROP) or the goal fails, 2 on a bad parameter (named).",
        epilog=_protocol_help(),
    )
    p.add_argument("protocol", choices=list_protocols(), help="experiment protocol")
    p.add_argument(
        "--param",
        action="append",
        metavar="NAME=VALUE",
        help="protocol parameter (JSON value or text), e.g. freq_hz=12.2",
    )
    p.add_argument("--params-json", metavar="JSON", help="protocol parameters as one JSON object")
    p.add_argument("--bag", type=Path, required=True, help="bag directory to create (must not exist)")
    p.add_argument("--model", default="ball_inoue", help="plant model (in-process rig)")
    p.add_argument("--params", default=None, help="parameter set name or YAML file (in-process rig)")
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="plant parameter override (e.g. command_min_a=-10) or law setting (pd.kp=1400)",
    )
    p.add_argument("--controller", default="pd", help="control law (in-process rig)")
    p.add_argument("--rate", type=float, default=1000.0, help="sample rate, Hz (in-process rig)")
    p.add_argument(
        "--attach",
        choices=("auto", "never", "always"),
        default="auto",
        help="use a running plant: auto (if one is found), never, always (fail without one)",
    )
    p.add_argument("--timeout", type=float, default=None, help="cancel the goal after this wall time, s")
    p.add_argument("--plots", type=Path, metavar="DIR", help="write the analysis figures here")
    p.add_argument("--no-analysis", action="store_true", help="skip the bag analysis")
    p.add_argument(
        "--jump-ratio",
        type=float,
        default=SweepOptions.jump_ratio,
        help="adjacent-step amplitude ratio that counts as a jump",
    )
    p.add_argument("--progress", action="store_true", help="progress bar even when stderr is not a terminal")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    p.set_defaults(handler=_handle)


__all__ = ["add_parser", "derived_parameter_set", "experiment_command", "parse_params", "split_settings"]
