"""``maglev demo``: Inoue et al.'s main experiment through the ROS 2 graph, recorded and analysed.

The ball of Inoue et al. (2004), theory parameters (eq. 10), PD control (eq. 8), forced by the
voice coil with f0 = 0.98 N (Fig. 3): a stepped sweep down through the main resonance, then up
again, the state carried over from step to step. Everything runs through the lock-step graph
(plant, controller, experiment and recorder nodes in one process) into one MCAP bag, which is
then analysed from the bag alone. ``maglev demo --impulse`` is the earlier demo (impulse under
PD, switch to LQR, second impulse).

The sweep's goals and the choices behind them are Inoue's experiment, in
:mod:`maglev_experiments.repro.inoue2004.demo_goals`.

About 366 000 samples (73 s of plant time): about 2-3 minutes at the 2-3k samples/s the
recorded lock-step graph runs here.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from maglev_experiments.analysis.transient import TransientOptions, transient_metrics
from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    MAX_ROS_DOMAIN_ID,
    CliError,
    count,
    emit,
    load_plant,
    one_line,
    output_directory,
    progress_option,
    real,
)
from maglev_experiments.cli.experiment import experiment_command
from maglev_experiments.nodes.forcing import ForcingNode
from maglev_experiments.progress import ProgressLine, progress_enabled
from maglev_experiments.protocols import ImpulseProtocol
from maglev_experiments.repro.inoue2004.demo_goals import DEMO_RATE_HZ, JUMP_RATIO, UNCLIPPED, sweep_goals
from maglev_experiments.repro.inoue2004.paper import PAPER_PD_HZ
from maglev_experiments.rig.graph import GraphOptions, Switch, run_graph

IMPULSE_AT_S = 0.5  # --impulse: the pulse comes this long after the start of each half, s
PULSE_S = 0.002


def sweep_demo(outdir: Path, *, show_progress: bool = False, rate_hz: float = DEMO_RATE_HZ) -> dict[str, Any]:
    """Run, record and analyse the sweep; the result of ``experiment_command`` plus marks and paths."""
    started = time.perf_counter()
    graph = GraphOptions(
        model="ball_inoue", params="inoue2004_theory", controller="pd", rate_hz=rate_hz, duration_s=1.0
    )
    bag = outdir / "bag"
    if bag.exists():
        raise CliError(f"--out {outdir}: holds a bag already ({bag}); give a new directory")
    result = experiment_command(
        sweep_goals(),
        bag,
        graph=graph,
        plant_overrides=UNCLIPPED,
        attach="never",
        plots_dir=outdir / "figures",
        jump_ratio=JUMP_RATIO,
        show_progress=show_progress,
    )
    result["figures_dir"] = str(outdir / "figures")
    result["demo_wall_s"] = time.perf_counter() - started
    analysis = result.get("analysis", {})
    jumps = {(j["freq_hz"], j["direction"]) for j in analysis.get("jumps", [])}
    for step in analysis.get("steps", []):
        step["jump"] = (step["freq_hz"], step["direction"]) in jumps
    doubled = [
        s["freq_hz"] for s in analysis.get("steps", []) if s["period"] == 2 and s["direction"] == "down"
    ]
    result["first_period_doubling_hz"] = max(doubled) if doubled else None
    return result


def sweep_text(r: dict[str, Any]) -> str:
    """The response-curve table with jumps and period-doubled steps marked."""
    lines = [
        "maglev demo: Inoue et al. 2004, ball_inoue (eq. 10), PD, f0 = 0.98 N, stepped sweep down then up",
        f"rig      {r['rig']}, current command unclipped (command_min_a = -10 A)",
    ]
    for g in r["goals"]:
        state = "ok" if g["success"] else f"{g['outcome'].upper()}: {g['message']}"
        lines.append(
            f"segment  {g['summary'].get('protocol', {}).get('from_hz', '?')} -> "
            f"{g['summary'].get('protocol', {}).get('to_hz', '?')} Hz: {state}, {g['samples']} samples, "
            f"{g['steps_per_s']:.0f} samples/s"
        )
    rec = r["recording"]
    lost = "nothing lost" if rec["complete"] else f"LOST {rec['lost']} {rec['mismatched']}"
    lines.append(f"bag      {r['bag_dir']}: {r['messages_recorded']} messages, {lost}")
    analysis = r.get("analysis")
    if analysis is None:
        lines.append(f"analysis not possible: {r.get('analysis_error', 'no samples')}")
        return "\n".join(lines)
    lines.append(f"{'dir':<5}{'freq_hz':>8} {'ampl_mm':>8} {'period':>9} {'w/2_mm':>8}  marks")
    for s in analysis["steps"]:
        period = "aperiodic" if s["period"] is None else f"{s['period']}T"
        half = s["spectrum"][1]["amplitude_m"] * 1e3 if len(s["spectrum"]) > 1 else 0.0
        marks = []
        if s["jump"]:
            marks.append("<- JUMP")
        if s["period"] == 2:
            marks.append("PERIOD DOUBLED")
        elif s["period"] is not None and s["period"] > 2:
            marks.append(f"period {s['period']}T (cascade)")
        elif s["period"] is None:
            marks.append("aperiodic (cascade or transient)")
        lines.append(
            f"{s['direction']:<5}{s['freq_hz']:>8.3f} {s['amplitude_m'] * 1e3:>8.4f} {period:>9} "
            f"{half:>8.4f}  {' '.join(marks)}"
        )
    for j in analysis["jumps"]:
        lines.append(f"jump     {j['direction']} sweep at {j['freq_hz']:.3f} Hz")
    for lo, hi in analysis.get("hysteresis_bands_hz", []):
        lines.append(f"hysteresis band {lo:.3f} .. {hi:.3f} Hz")
    pd = r.get("first_period_doubling_hz")
    lines.append(
        f"period doubling on the branch from high frequency first at {pd} Hz "
        f"(paper, Fig. 6: between {PAPER_PD_HZ[1]} and {PAPER_PD_HZ[0]} Hz)"
        if pd
        else "no period doubling found"
    )
    lines.append(f"figures  {r['figures_dir']} (response_curve.png and one figure per step)")
    lines.append(f"wall     {r['demo_wall_s']:.1f} s")
    return "\n".join(lines)


def impulse_demo(
    model: str = "ball_inoue",
    rate_hz: float = 1000.0,
    duration_s: float = 4.0,
    impulse_n_s: float = 0.005,
    band_m: float = 0.05e-3,
    show_progress: bool = False,
) -> dict[str, Any]:
    """Impulse at 0.5 s (PD), switch to LQR at half time, second impulse after the switch."""
    shortest_s = 2 * (IMPULSE_AT_S + PULSE_S)
    if not duration_s >= shortest_s:
        raise CliError(f"--duration: must be >= {shortest_s:g} s (an impulse {IMPULSE_AT_S:g} s into each half), "
                       f"not {duration_s:g}")
    half = duration_s / 2
    protocol = ImpulseProtocol(
        impulse=impulse_n_s, pulse_s=PULSE_S, at_s=IMPULSE_AT_S, count=2, period_s=half, duration_s=duration_s
    )
    options = GraphOptions(model=model, controller="pd", rate_hz=rate_hz, duration_s=duration_s)
    line = ProgressLine(enabled=True) if show_progress else None
    run = run_graph(
        options,
        switches=[Switch(half, "lqr")],
        extra_nodes=lambda ctx: [ForcingNode(protocol, rate_hz, context=ctx)],
        on_progress=(lambda t, total: line.update("demo", t, total)) if line is not None else None,
    )
    if line is not None:
        line.finish(f"demo: {run.samples} samples ({run.samples / rate_hz:g} s of plant time) in {run.wall_s:.1f} s")
    t = run.sample_index / rate_hz
    gap = run.gap_m
    setpoint = gap[0]
    phases = []
    for name, start, stop in (("pd", IMPULSE_AT_S, half), ("lqr", half + IMPULSE_AT_S, duration_s)):
        sel = (t >= start - 0.01) & (t < stop)
        metrics = transient_metrics(t[sel], gap[sel], t_event_s=start, target_m=setpoint,
                                    options=TransientOptions(band_m=band_m, tail_s=0.2))
        settling = metrics.settling_time_s
        phases.append(
            {
                "law": name,
                "impulse_at_s": start,
                "impulse_n_s": impulse_n_s,
                "max_deviation_m": abs(metrics.peak_deviation_m),
                "settling_time_s": float("nan") if settling is None else settling,
            }
        )
    return {
        "model": model,
        "rate_hz": rate_hz,
        "samples": run.samples,
        "wall_s": run.wall_s,
        "steps_per_s": run.steps_per_s,
        "switches": [{"sample": s[0], "law": s[1], "accepted": s[2], "reason": s[3]} for s in run.switches],
        "band_m": band_m,
        "phases": phases,
        "faulted": run.faulted,
    }


def impulse_text(r: dict[str, Any]) -> str:
    lines = [
        f"maglev demo --impulse: {r['model']} in lock-step at {r['rate_hz']:g} Hz through the ROS 2 graph "
        f"(plant, controller, forcing nodes)"
    ]
    for sw in r["switches"]:
        lines.append(
            f"  switched to {sw['law']} at sample {sw['sample']}: "
            + ("accepted" if sw["accepted"] else f"REJECTED ({sw['reason']})")
        )
    band = f"settling (±{r['band_m'] * 1e3:g} mm)"
    lines.append(f"  {'law':5s} {'impulse':>10s} {'max deviation':>14s} {band:>20s}")
    for ph in r["phases"]:
        st = ph["settling_time_s"]
        lines.append(
            f"  {ph['law']:5s} {ph['impulse_n_s'] * 1e3:7.2f} mNs {ph['max_deviation_m'] * 1e3:11.3f} mm "
            f"{(format(st, '.3f') + ' s') if st == st else 'not settled':>20s}"
        )
    lines.append(
        f"  {r['samples']} samples in {r['wall_s']:.2f} s wall = {r['steps_per_s']:.0f} steps/s "
        f"({r['steps_per_s'] / r['rate_hz']:.1f}x real time)" + ("; PLANT FAULTED" if r["faulted"] else "")
    )
    return "\n".join(lines)


def _handle(args: argparse.Namespace) -> int:
    # The demo brings up its own graph; on a shared domain a second plant (another demo, a
    # running `maglev up`) would answer on the same topics and break the lock-step.
    from maglev_experiments.rig.session import private_domain_id

    if args.impulse:
        load_plant(args.model)
    elif args.model != "ball_inoue":
        raise CliError(f"--model {args.model}: the sweep demo is Inoue's experiment on ball_inoue; "
                       "other models only with --impulse")
    os.environ["ROS_DOMAIN_ID"] = str(private_domain_id() if args.domain_id is None else args.domain_id)
    show = progress_enabled()
    if args.impulse:
        result = impulse_demo(
            args.model,
            1000.0 if args.rate is None else args.rate,
            args.duration,
            args.impulse_mns * 1e-3,
            args.band_mm * 1e-3,
            show_progress=show,
        )
        emit(result, args.json, impulse_text)
        return 1 if result["faulted"] else 0
    outdir = args.out or Path(tempfile.mkdtemp(prefix="maglev_demo_"))
    result = sweep_demo(outdir, show_progress=show, rate_hz=DEMO_RATE_HZ if args.rate is None else args.rate)
    emit(result, args.json, sweep_text)
    if not result["success"]:
        print(f"maglev demo: {one_line(result['message']) or 'the sweep did not finish'}", file=sys.stderr)
        return 1
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help=help_of("demo"),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=__doc__,
    )
    p.add_argument("--out", type=output_directory,
                   help="directory for the bag and figures (default: a new temp dir)")
    p.add_argument(
        "--rate",
        type=real("Hz", gt=0),
        default=None,
        help=f"sample rate, Hz (default {DEMO_RATE_HZ:g}; --impulse: 1000)",
    )
    progress_option(p)
    p.add_argument(
        "--impulse",
        action="store_true",
        help="the earlier demo: impulse under PD, switch to LQR, impulse, settling times",
    )
    p.add_argument("--model", default="ball_inoue", help="--impulse: ball_inoue | ball_hata")
    p.add_argument("--duration", type=real("s", gt=0), default=4.0,
                   help=f"--impulse: simulated time, s (default 4, at least {2 * (IMPULSE_AT_S + PULSE_S):g})")
    p.add_argument("--impulse-mns", type=real("mN s"), default=5.0, help="--impulse: voice-coil impulse, mN s")
    p.add_argument("--band-mm", type=real("mm", gt=0), default=0.05, help="--impulse: settling band, mm")
    p.add_argument("--domain-id", type=count(0, maximum=MAX_ROS_DOMAIN_ID, what="DDS domain"), default=None,
                   help="ROS domain of the demo's graph (default: a private one, so it cannot collide)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    p.set_defaults(handler=_handle)
