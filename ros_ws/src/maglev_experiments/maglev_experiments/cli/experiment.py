"""``maglev experiment PROTOCOL``: run one recorded experiment, show progress, summarise, analyse."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import shutil
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from maglev_experiments.analysis.bag_analysis import AnalyzeOptions
from maglev_experiments.analysis.errors import AnalysisError
from maglev_experiments.analysis.response import SweepOptions
from maglev_experiments.cli.bag import analyze_command, analyze_text
from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    CliError,
    check_law_settings,
    check_ros_domain_id,
    emit,
    input_file,
    load_plant,
    new_directory,
    one_line,
    output_directory,
    parse_assignments,
    progress_option,
    real,
    split_law_settings,
)
from maglev_experiments.cli.view import rig_view, rig_view_options
from maglev_experiments.progress import ProgressLine, progress_enabled
from maglev_experiments.protocols import (
    CoilSineProtocol,
    ForceLawProtocol,
    HarmonicProtocol,
    Protocol,
    ProtocolError,
    SweepProtocol,
    get_protocol,
    list_protocols,
    protocol_from_dict,
)
from maglev_experiments.rig.graph import GraphOptions
from maglev_experiments.rig.session import Attach, SessionOptions, SessionResult, run_experiments

#: A number YAML 1.1 (PyYAML) reads as text: an exponent without a dot (``1e-3``), which YAML 1.2 and
#: JSON read as a float.
_BARE_EXPONENT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def _numbers(value: Any) -> Any:
    if isinstance(value, str) and _BARE_EXPONENT.match(value):
        return float(value)
    if isinstance(value, list):
        return [_numbers(v) for v in value]
    return value


def load_params_file(path: Path, protocol: str) -> dict[str, Any]:
    """The protocol parameters in the YAML or JSON file ``path`` (a mapping of field names to values,
    e.g. a protocol's ``describe()``); its ``protocol`` key, if any, must be ``protocol``.

    Raises CliError naming ``--params-file`` and the file when it cannot be read, is not YAML/JSON,
    is not a mapping, or names another protocol.
    """
    where = f"--params-file {path}"
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise CliError(f"{where}: cannot be read: {exc.strerror or exc}") from None
    try:
        loaded = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        kind = "JSON" if path.suffix == ".json" else "YAML"
        raise CliError(f"{where}: not valid {kind}: {one_line(str(exc))}") from None
    if loaded is None:
        loaded = {}
    if not isinstance(loaded, dict) or not all(isinstance(k, str) for k in loaded):
        raise CliError(f"{where}: must be a mapping of {protocol}'s parameters (name: value), "
                       f"not {type(loaded).__name__}")
    named = loaded.pop("protocol", protocol)
    if named != protocol:
        raise CliError(f"{where}: protocol: the file is for {named!r}, not {protocol!r}")
    return {k: _numbers(v) for k, v in loaded.items()}


def goal_params(protocol: str, items: Sequence[str] | None, params_json: str | None = None,
                params_file: Path | None = None) -> dict[str, Any]:
    """The goal's parameters: ``--params-file``, then ``--params-json``, then ``--param`` items (each
    overriding the one before). A bad field given by the file is named with the file."""
    from_file = load_params_file(params_file, protocol) if params_file is not None else {}
    flags = parse_params(items, params_json)
    params = {**from_file, **flags}
    if from_file:
        try:
            protocol_from_dict(protocol, params)
        except ProtocolError as exc:
            if exc.field.split("[", 1)[0] in from_file and exc.field.split("[", 1)[0] not in flags:
                raise CliError(f"--params-file {params_file}: {exc}") from None
            raise
    return params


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
    for name, value in parse_assignments(list(items or [])).items():
        (law if "." in name else plant)[name] = value
    return law, plant


def check_rig(graph: GraphOptions, plant_overrides: Mapping[str, float] | None = None) -> None:
    """Refuse a bad ``--model``, ``--params``, ``--controller`` or ``--set`` before anything starts."""
    plant = load_plant(graph.model, graph.params or None, plant_overrides)
    _, per_law = split_law_settings(graph.controller_settings)
    check_law_settings(plant, graph.controller, per_law)


def derived_parameter_set(
    model: str, params: str | None, overrides: Mapping[str, float], outdir: Path
) -> Path:
    """Write the parameter set ``params`` (shipped name or YAML; default: the model's) with ``overrides``
    into ``outdir/plant_params.yaml`` (:func:`~maglev_plant.models.parameter_sets.write_derived_parameter_set`:
    validated by loading the model from it; its ``name`` says what was changed)."""
    from maglev_plant.errors import ParameterError
    from maglev_plant.models.parameter_sets import write_derived_parameter_set

    try:
        return write_derived_parameter_set(model, params, overrides, outdir / "plant_params.yaml",
                                           derived_by="maglev experiment --set")
    except ParameterError as exc:
        reason = str(exc).split(": ", 1)[-1]
        hint = " (law settings are written law.setting)" if reason.startswith("not a parameter of") else ""
        raise CliError(f"--set {exc.field}: {reason}{hint}") from None


class ExperimentProgress:
    """Feedback of ``goals`` -> one progress line over all of them (weighted by their plant time).

    The line names the protocol, the sweep step (sweeps only), the forcing frequency (while there
    is one) and the response amplitude; :meth:`finish` replaces it by what ran.
    """

    def __init__(self, protocols: Sequence[Protocol], line: ProgressLine | None = None) -> None:
        self.protocols = list(protocols)
        self.durations_s = [p.total_duration_s for p in self.protocols]
        self.before_s = [sum(self.durations_s[:i]) for i in range(len(self.durations_s))]
        self.line = line or ProgressLine(enabled=True)

    def __call__(self, index: int, feedback: Any) -> None:
        protocol = self.protocols[index]
        label = protocol.name
        if isinstance(protocol, SweepProtocol) and feedback.sweep_step >= 0:
            label += f" step {feedback.sweep_step + 1}/{len(protocol.steps())}"
        if feedback.freq_hz > 0:
            label += f" {feedback.freq_hz:.3f} Hz"
        label += f" {feedback.amplitude_m * 1e3:.3f} mm"
        done = self.before_s[index] + feedback.progress * self.durations_s[index]
        self.line.update(label, done, sum(self.durations_s))

    def finish(self, session: SessionResult | None) -> None:
        """End the line with what ran (``None``: the session raised before it had a result)."""
        self.line.finish("experiment stopped" if session is None else run_summary(session, self.protocols))


def describe_protocol(protocol: Protocol) -> str:
    """A few words on what ``protocol`` runs: ``harmonic 25 Hz, 5 periods``."""
    if isinstance(protocol, HarmonicProtocol):
        length = (f"{protocol.n_periods} periods" if protocol.n_periods is not None
                  else f"{protocol.total_duration_s:g} s")
        return f"harmonic {protocol.freq_hz:g} Hz, {length}"
    if isinstance(protocol, SweepProtocol):
        return f"sweep {protocol.from_hz:g} -> {protocol.to_hz:g} Hz, {len(protocol.steps())} steps"
    if isinstance(protocol, ForceLawProtocol):
        return f"force_law {len(protocol.gaps_m)} gaps, {protocol.total_duration_s:g} s"
    if isinstance(protocol, CoilSineProtocol):
        return f"coil_sine {len(protocol.frequencies_hz)} frequencies, {protocol.total_duration_s:g} s"
    return f"{protocol.name}, {protocol.total_duration_s:g} s"


def run_summary(session: SessionResult, protocols: Sequence[Protocol]) -> str:
    """One line on what ran: protocols, outcome, samples, plant and wall time."""
    what = describe_protocol(protocols[0]) if len(protocols) == 1 else f"{len(protocols)} goals"
    state = "done" if session.success else ("stopped: " + one_line(session.message or "no goal ran"))
    plant_s = sum(g.samples / g.summary["rate_hz"] for g in session.goals if g.summary.get("rate_hz"))
    busy_s = sum(g.wall_s for g in session.goals)
    return (f"{what}: {state}; {session.samples} samples ({plant_s:.3g} s of plant time) "
            f"in {busy_s:.1f} s ({session.wall_s:.1f} s with the start-up)")


def harmonic_shortfall(exc: Exception, protocols: Sequence[Protocol]) -> str | None:
    """A too-short dwell (the analysis says "step") of a harmonic run, said in the harmonic's own fields."""
    if getattr(exc, "argument", None) != "step":
        return None
    reasons = (p.analysis_shortfall(SweepOptions.min_periods) for p in protocols if isinstance(p, HarmonicProtocol))
    return next(filter(None, reasons), None)


def experiment_command(
    goals: Sequence[tuple[str, dict[str, Any]]],
    bag: Path,
    *,
    graph: GraphOptions,
    plant_overrides: Mapping[str, float] | None = None,
    attach: Attach = "auto",
    timeout_s: float | None = None,
    analyze: bool = True,
    plots_dir: Path | None = None,
    jump_ratio: float = SweepOptions.jump_ratio,
    show_progress: bool = False,
    view: Callable[[Any], list[Any]] | None = None,
) -> dict[str, Any]:
    """Run ``goals`` into ``bag`` and analyse it; the dict ``--json`` prints. ``view``: a Foxglove
    view's ``nodes(context)`` for this process (``cli.view.rig_view``, ``--view``).

    Every input is checked before anything starts (a bad one raises, naming its option or field).
    """
    if not goals:
        raise CliError("no goal to run")
    protocols = [protocol_from_dict(name, params) for name, params in goals]  # ProtocolError names the field
    if bag.exists():
        raise CliError(f"--bag {bag}: exists already; a bag is never overwritten")
    if timeout_s is not None and not (math.isfinite(timeout_s) and timeout_s > 0):
        raise CliError(f"--timeout: must be a finite wall time > 0 s, not {timeout_s!r}")
    check_rig(graph, plant_overrides)
    check_ros_domain_id()

    scratch = Path(tempfile.mkdtemp(prefix="maglev_params_"))
    label = graph.params or "default set"
    if plant_overrides:
        derived = derived_parameter_set(graph.model, graph.params or None, plant_overrides, scratch)
        label = yaml.safe_load(derived.read_text(encoding="utf-8"))["name"]
        graph = dataclasses.replace(graph, params=str(derived))
    feedback = ExperimentProgress(protocols) if show_progress else None
    session = None
    try:
        session = run_experiments(
            goals, bag, SessionOptions(graph=graph, attach=attach, timeout_s=timeout_s, extra_nodes=view),
            on_feedback=feedback,
        )
    finally:
        if feedback is not None:
            feedback.finish(session)
        if plant_overrides and bag.is_dir():
            shutil.copy(scratch / "plant_params.yaml", bag / "plant_params.yaml")
        shutil.rmtree(scratch, ignore_errors=True)
    result = session_dict(session, graph, label)
    identified = {p.name for p in protocols} & IDENTIFICATION_COMMANDS.keys()
    if analyze and session.samples > 0 and identified:  # (their analysis is maglev identify's)
        name = sorted(identified)[0]
        result["analysis_error"] = (f"{name}: a bag of Hata's identification tests; identify it with "
                                    f"`maglev identify {IDENTIFICATION_COMMANDS[name]} {bag}`")
    elif analyze and session.samples > 0:
        try:
            options = AnalyzeOptions(sweep=SweepOptions(jump_ratio=jump_ratio))
            result["analysis"] = analyze_command(bag, options=options, plots_dir=plots_dir)
        except (AnalysisError, ValueError, CliError) as exc:
            result["analysis_error"] = harmonic_shortfall(exc, protocols) or one_line(str(exc))
    return result


#: The identification protocols and the ``maglev identify`` command that analyses their bags.
IDENTIFICATION_COMMANDS = {"force_law": "force-law", "coil_sine": "coil"}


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
    view = rig_view(args)
    law_settings, plant_overrides = split_settings(args.set)
    graph = GraphOptions(
        model=args.model,
        params=args.params or "",
        controller=args.controller,
        rate_hz=args.rate,
        controller_settings=law_settings,
    )
    params = goal_params(args.protocol, args.param, args.params_json, args.params_file)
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
        show_progress=progress_enabled(),
        view=view,
    )
    emit(result, args.json, experiment_text)
    if not result["success"]:
        goal = next((g for g in result["goals"] if not g["success"]), None)
        why = one_line(result["message"]) or (f"the goal ended {goal['outcome']}" if goal else "no goal ran")
        print(f"maglev experiment: {why}", file=sys.stderr)
        return 1
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``experiment``."""
    p = subparsers.add_parser(
        "experiment",
        help=help_of("experiment"),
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
    p.add_argument("--params-file", type=input_file, metavar="FILE",
                   help="protocol parameters from a YAML or JSON file (a mapping; --params-json and --param "
                   "override it)")
    p.add_argument("--bag", type=new_directory, required=True, help="bag directory to create (must not exist)")
    p.add_argument("--model", default="ball_inoue", help="plant model (in-process rig)")
    p.add_argument("--params", default=None, help="parameter set name or YAML file (in-process rig)")
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="plant parameter override (e.g. command_min_a=-10) or law setting (pd.kp=1400)",
    )
    p.add_argument("--controller", default="pd", help="control law (in-process rig)")
    p.add_argument("--rate", type=real("Hz", gt=0), default=1000.0,
                   help="sample rate, Hz (in-process rig; default 1000)")
    p.add_argument(
        "--attach",
        choices=("auto", "never", "always"),
        default="auto",
        help="use a running plant: auto (if one is found), never, always (fail without one)",
    )
    p.add_argument("--timeout", type=real("s", gt=0), default=None,
                   help="cancel the goal after this wall time, s")
    rig_view_options(p)
    p.add_argument("--plots", type=output_directory, metavar="DIR", help="write the analysis figures here")
    p.add_argument("--no-analysis", action="store_true", help="skip the bag analysis")
    p.add_argument(
        "--jump-ratio",
        type=real("", gt=1),
        default=SweepOptions.jump_ratio,
        help=f"adjacent-step amplitude ratio (> 1) that counts as a jump (default {SweepOptions.jump_ratio:g})",
    )
    progress_option(p)
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    p.set_defaults(handler=_handle)


__all__ = [
    "ExperimentProgress", "add_parser", "check_rig", "derived_parameter_set", "describe_protocol",
    "experiment_command", "goal_params", "harmonic_shortfall", "load_params_file", "parse_params", "run_summary",
    "split_settings",
]
