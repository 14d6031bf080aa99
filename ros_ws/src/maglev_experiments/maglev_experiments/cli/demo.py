"""``maglev demo``: the ball levitates in lock-step, takes an impulse, and switches PD -> LQR."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np

from maglev_experiments.analysis_transient import settling_time_s
from maglev_experiments.cli.common import emit, progress
from maglev_experiments.forcing import ForcingNode
from maglev_experiments.graph import GraphOptions, Switch, run_graph
from maglev_experiments.protocols import ImpulseProtocol


def demo(model: str = "ball_inoue", rate_hz: float = 1000.0, duration_s: float = 4.0,
         impulse_n_s: float = 0.005, band_m: float = 0.05e-3, show_progress: bool = False) -> dict[str, Any]:
    """Impulse at 0.5 s (PD), switch to LQR at half time, second impulse after the switch."""
    half = duration_s / 2
    protocol = ImpulseProtocol(impulse=impulse_n_s, pulse_s=0.002, at_s=0.5, count=2, period_s=half,
                               duration_s=duration_s)
    options = GraphOptions(model=model, controller="pd", rate_hz=rate_hz, duration_s=duration_s)
    t0 = time.monotonic()
    run = run_graph(
        options, switches=[Switch(half, "lqr")],
        extra_nodes=lambda ctx: [ForcingNode(protocol, rate_hz, context=ctx)],
        on_progress=(lambda t, T: progress("demo", t, T, started_s=t0, now_s=time.monotonic()))
        if show_progress else None)
    t = run.sample_index / rate_hz
    gap = run.gap_m
    setpoint = gap[0]
    phases = []
    for name, start, stop in (("pd", 0.5, half), ("lqr", half + 0.5, duration_s)):
        sel = (t >= start) & (t < stop)
        dev = gap[sel] - setpoint
        phases.append({
            "law": name, "impulse_at_s": start, "impulse_n_s": impulse_n_s,
            "max_deviation_m": float(np.max(np.abs(dev))),
            "settling_time_s": settling_time_s(t[sel] - start, dev, band_m),
        })
    return {"model": model, "rate_hz": rate_hz, "samples": run.samples, "wall_s": run.wall_s,
            "steps_per_s": run.steps_per_s, "switches": [{"sample": s[0], "law": s[1], "accepted": s[2],
                                                         "reason": s[3]} for s in run.switches],
            "band_m": band_m, "phases": phases, "faulted": run.faulted}


def _text(r: dict[str, Any]) -> str:
    lines = [f"maglev demo: {r['model']} in lock-step at {r['rate_hz']:g} Hz through the ROS 2 graph "
             f"(plant, controller, forcing nodes)"]
    for sw in r["switches"]:
        lines.append(f"  switched to {sw['law']} at sample {sw['sample']}: "
                     + ("accepted" if sw["accepted"] else f"REJECTED ({sw['reason']})"))
    band = f"settling (±{r['band_m'] * 1e3:g} mm)"
    lines.append(f"  {'law':5s} {'impulse':>10s} {'max deviation':>14s} {band:>20s}")
    for ph in r["phases"]:
        st = ph["settling_time_s"]
        lines.append(f"  {ph['law']:5s} {ph['impulse_n_s'] * 1e3:7.2f} mNs {ph['max_deviation_m'] * 1e3:11.3f} mm "
                     f"{(format(st, '.3f') + ' s') if st == st else 'not settled':>20s}")
    lines.append(f"  {r['samples']} samples in {r['wall_s']:.2f} s wall = {r['steps_per_s']:.0f} steps/s "
                 f"({r['steps_per_s'] / r['rate_hz']:.1f}x real time)" + ("; PLANT FAULTED" if r["faulted"] else ""))
    return "\n".join(lines)


def _handle(args: argparse.Namespace) -> int:
    result = demo(args.model, args.rate, args.duration, args.impulse_mns * 1e-3, args.band_mm * 1e-3,
                  show_progress=not args.json and sys.stderr.isatty())
    emit(result, args.json, _text)
    return 1 if result["faulted"] else 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("demo", help="levitate, impulse, switch PD -> LQR, summary",
                              description="Brings up the ball graph in lock-step, applies a voice-coil impulse "
                              "under PD, switches to LQR halfway through the controller parameter, applies a "
                              "second impulse and prints max deviation, settling time and steps/s.")
    p.add_argument("--model", default="ball_inoue", help="ball_inoue | ball_hata")
    p.add_argument("--rate", type=float, default=1000.0, help="sample rate, Hz")
    p.add_argument("--duration", type=float, default=4.0, help="simulated time, s")
    p.add_argument("--impulse-mns", type=float, default=5.0, help="voice-coil impulse, mN s")
    p.add_argument("--band-mm", type=float, default=0.05, help="settling band around the set point, mm")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    p.set_defaults(handler=_handle)
