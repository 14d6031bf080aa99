"""``maglev bag info|analyze|repair|play``: typed command functions, then their argparse front.

``play`` lives in :mod:`maglev_experiments.cli.bag_play` (the one that needs ROS).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from maglev_experiments.analysis.bag_analysis import AnalyzeOptions, analyze_bag, bag_metadata
from maglev_experiments.analysis.errors import AnalysisInputError
from maglev_experiments.analysis.plots import write_figures
from maglev_experiments.analysis.response import SweepOptions
from maglev_experiments.analysis.tables import write_tables
from maglev_experiments.analysis.transient import TransientOptions
from maglev_experiments.bags.errors import BagError
from maglev_experiments.bags.info import bag_info
from maglev_experiments.bags.repair import repair_bag
from maglev_experiments.cli.bag_play import add_play_parser
from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    CliError,
    bag_directory,
    count,
    emit,
    output_directory,
    progress_option,
    real,
)
from maglev_experiments.progress import ProgressLine, progress_enabled
from maglev_experiments.protocols import HarmonicProtocol, protocol_from_recorded


def info_command(path: Path) -> dict[str, Any]:
    """``maglev bag info DIR``: see :func:`maglev_experiments.bags.info.bag_info`."""
    return bag_info(path)


def analyze_command(
    path: Path,
    *,
    options: AnalyzeOptions | None = None,
    plots_dir: Path | None = None,
    tables_dir: Path | None = None,
    show_progress: bool = False,
) -> dict[str, Any]:
    """``maglev bag analyze DIR``: the analysis dict, plus ``files`` written (PNG/CSV/JSON)."""
    line = ProgressLine(enabled=True) if show_progress else None
    prog = line.update if line is not None else None
    try:
        analysis = analyze_bag(path, options=options, progress=prog)
    except AnalysisInputError as exc:
        if line is not None:
            line.finish(f"{path}: not analysed")
        shortfall = harmonic_shortfall(path, exc, options)
        if shortfall is not None:
            raise CliError(f"{path}: {shortfall}") from None
        raise
    result = analysis.to_dict()
    files: list[Path] = []
    if plots_dir is not None:
        files += write_figures(analysis.result, plots_dir, progress=prog)
    if tables_dir is not None:
        files += write_tables(analysis.result, tables_dir)
    if files:
        result["files"] = [str(f) for f in files]
    if line is not None:
        line.finish(f"{path}: analysed" + (f", {len(files)} files written" if files else ""))
    return result


def harmonic_shortfall(path: Path, exc: AnalysisInputError, options: AnalyzeOptions | None) -> str | None:
    """For a harmonic bag whose dwell is too short (the analysis says "step"): why, in the protocol's fields."""
    if exc.argument != "step":
        return None
    try:
        meta = bag_metadata(path)
    except (BagError, ValueError, OSError):
        return None
    if meta.experiment is None or meta.experiment.protocol != HarmonicProtocol.name:
        return None
    params = dict(meta.experiment.protocol_params)
    if params.get("n_periods") is not None:  # the metadata adds the duration_s it implies
        params.pop("duration_s", None)
    try:
        protocol = protocol_from_recorded(HarmonicProtocol.name, params)
    except (TypeError, ValueError):
        return None
    assert isinstance(protocol, HarmonicProtocol)
    min_periods = (options or AnalyzeOptions()).sweep.min_periods
    return protocol.analysis_shortfall(min_periods)


def repair_command(path: Path, *, force: bool = False) -> dict[str, Any]:
    """``maglev bag repair DIR``: see :func:`maglev_experiments.bags.repair.repair_bag`."""
    return repair_bag(path, force=force).to_dict()


def _mm(value: float | None) -> str:
    return "-" if value is None else f"{value * 1e3:.4g}"


def info_text(r: Mapping[str, Any]) -> str:
    """Human-readable ``bag info``."""
    lines = [f"bag      {r['path']}", f"status   {'OK' if r['healthy'] else 'PROBLEM'}: {r['message']}"]
    if "topics" not in r:
        return "\n".join(lines)
    exp = r.get("experiment") or {}
    lines += [
        f"format   rosbag2 v{r['version']} ({r['storage']}), {r['message_count']} messages, "
        f"{r['duration_s']:.3f} s",
        f"protocol {exp.get('protocol', '-')}  "
        f"model {exp.get('model') or '-'}/{exp.get('param_set') or '-'}  "
        f"controller {exp.get('controller') or '-'}  rate {exp.get('sample_rate_hz', '-')} Hz  "
        f"version {exp.get('software_version', '-')}  sweep steps {r['sweep_steps']}",
        f"{'topic':<28}{'type':<44}{'messages':>10}",
    ]
    lines += [f"{t['name']:<28}{t['type']:<44}{t['message_count']:>10}" for t in r["topics"]]
    return "\n".join(lines)


def analyze_text(r: Mapping[str, Any]) -> str:
    """Human-readable ``bag analyze``."""
    if "transient" in r:
        m = r["transient"]
        settle = "not settled" if m["settling_time_s"] is None else f"{m['settling_time_s']:.4g} s"
        lines = [
            f"{r['protocol']} response: peak deviation {_mm(m['peak_deviation_m'])} mm "
            f"at {m['peak_time_s']:.4g} s",
            f"settling time {settle} (band +-{_mm(m['band_m'])} mm)",
            f"steady state {_mm(m['final_m'])} mm, error {_mm(m['steady_state_error_m'])} mm, "
            f"std {_mm(m['steady_state_std_m'])} mm",
        ]
    else:
        lines = [
            f"{'freq_hz':>9} {'dir':<5}{'ampl_mm':>9} {'period':>9}  lines (mm): const w/2 w 3w/2 2w ..."
        ]
        for s in r["steps"]:
            period = "aperiodic" if s["period"] is None else f"{s['period']}T"
            spec = " ".join(f"{ln['amplitude_m'] * 1e3:.3g}" for ln in s["spectrum"])
            lines.append(
                f"{s['freq_hz']:>9.3f} {s['direction']:<5}{s['amplitude_m'] * 1e3:>9.4f} {period:>9}  {spec}"
            )
        lines += [f"jump     {j['direction']:<5} sweep at {j['freq_hz']:.3f} Hz" for j in r["jumps"]]
        lines += [f"hysteresis band {lo:.3f} .. {hi:.3f} Hz" for lo, hi in r.get("hysteresis_bands_hz", [])]
    lines += [f"wrote {f}" for f in r.get("files", [])]
    return "\n".join(lines)


def repair_text(r: Mapping[str, Any]) -> str:
    """Human-readable ``bag repair``."""
    lines = [f"{r['path']}: {r['message']}"]
    lines += [f"  {t:<28}{n:>10}" for t, n in r["recovered"].items()]
    if r.get("backup"):
        lines.append(f"original kept as {r['backup']}")
    return "\n".join(lines)


def _run_info(args: argparse.Namespace) -> int:
    result = info_command(args.dir)
    emit(result, args.json, info_text)
    return 0 if result["healthy"] else 1


def _run_analyze(args: argparse.Namespace) -> int:
    options = AnalyzeOptions(
        topic=args.topic,
        channel=args.channel,
        reference_gap_m=args.reference_gap_m,
        sweep=SweepOptions(jump_ratio=args.jump_ratio, max_multiple=args.max_multiple),
        transient=TransientOptions(band_m=args.band_m, band_fraction=args.band_fraction, tail_s=args.tail_s),
    )
    result = analyze_command(
        args.dir,
        options=options,
        plots_dir=args.plots,
        tables_dir=args.tables,
        show_progress=progress_enabled(),
    )
    emit(result, args.json, analyze_text)
    return 0


def _run_repair(args: argparse.Namespace) -> int:
    emit(repair_command(args.dir, force=args.force), args.json, repair_text)
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``bag info|analyze|repair|play`` (each sets ``handler``)."""
    bag = subparsers.add_parser("bag", help=help_of("bag"))
    sub = bag.add_subparsers(dest="bag_command", metavar="SUBCOMMAND", required=True)

    info = sub.add_parser("info", help="topics, counts, experiment metadata, completeness")
    info.add_argument("dir", type=bag_directory, metavar="DIR", help="bag directory")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(handler=_run_info)

    an = sub.add_parser("analyze", help="response curve, periods, spectra, jumps; or transient metrics")
    an.add_argument("dir", type=bag_directory, metavar="DIR", help="bag directory")
    an.add_argument("--json", action="store_true", help="print JSON")
    an.add_argument("--plots", type=output_directory, metavar="OUTDIR", help="write PNG figures here")
    an.add_argument("--tables", type=output_directory, metavar="OUTDIR", help="write CSV/JSON tables here")
    an.add_argument("--topic", help="GapMeasurement topic when the bag has several")
    an.add_argument("--channel", type=count(0, what="sensor index"), default=0, help="gap sensor index (default 0)")
    an.add_argument("--reference-gap-m", type=real("m", gt=0), help="equilibrium gap for deviations, m")
    an.add_argument(
        "--jump-ratio", type=real("", gt=1), default=SweepOptions.jump_ratio,
        help=f"adjacent-step amplitude ratio (> 1) of a jump (default {SweepOptions.jump_ratio:g})",
    )
    an.add_argument(
        "--max-multiple", type=count(1), default=SweepOptions.max_multiple,
        help=f"spectrum up to this x w/2 (default {SweepOptions.max_multiple})",
    )
    an.add_argument("--band-m", type=real("m", gt=0), help="settling band half-width, m")
    an.add_argument(
        "--band-fraction",
        type=real("", gt=0, lt=1),
        default=TransientOptions.band_fraction,
        help="settling band as a fraction (0..1) of the peak deviation (when --band-m is not given; "
        f"default {TransientOptions.band_fraction:g})",
    )
    an.add_argument(
        "--tail-s", type=real("s", gt=0), default=TransientOptions.tail_s,
        help=f"steady-state tail length, s (default {TransientOptions.tail_s:g})",
    )
    progress_option(an)
    an.set_defaults(handler=_run_analyze)

    rep = sub.add_parser("repair", help="rebuild the MCAP summary and metadata.yaml of a crashed recording")
    rep.add_argument("dir", type=bag_directory, metavar="DIR", help="bag directory")
    rep.add_argument("--force", action="store_true", help="rewrite even an intact bag")
    rep.add_argument("--json", action="store_true", help="print JSON")
    rep.set_defaults(handler=_run_repair)

    add_play_parser(sub)


__all__ = ["add_parser", "analyze_command", "harmonic_shortfall", "info_command", "repair_command"]
