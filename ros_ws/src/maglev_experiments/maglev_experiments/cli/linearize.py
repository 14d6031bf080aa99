"""``maglev linearize``: the open (and closed) loop at the equilibrium, from the model code."""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from maglev_control import check_nominal_stability, get_law
from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    CliError,
    check_law_settings,
    emit,
    load_plant,
    parse_assignments,
    real,
    split_law_settings,
)


def linearize(model_name: str, params: str | None, assignments: Mapping[str, float],
              controller: str | None, rate_hz: float) -> dict[str, Any]:
    """The JSON result of ``maglev linearize`` (SI units; poles as [re, im] in rad/s)."""
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise CliError(f"--rate: must be a finite sample rate > 0 Hz, not {rate_hz!r}")
    model_overrides, law_settings = split_law_settings(assignments)
    for law_name in law_settings:
        if law_name != controller:
            given = f"--controller is {controller!r}" if controller else "no --controller is given"
            setting = next(iter(law_settings[law_name]))
            raise CliError(f"--set {law_name}.{setting}: a setting of law {law_name!r}, but {given}")
    model = load_plant(model_name, params, model_overrides, model_option="MODEL")
    check_law_settings(model, controller, law_settings)
    lin = model.linearize()
    out: dict[str, Any] = {
        "model": model_name,
        "params": model.source,
        "state_names": list(lin.state_names),
        "input_names": list(lin.input_names),
        "output_names": list(lin.output_names),
        "x_eq": lin.x_eq, "u_eq": lin.u_eq,
        "A": lin.A, "B": lin.B, "C": lin.C, "D": lin.D,
        "poles": sorted(lin.poles(), key=lambda z: (z.real, z.imag)),
    }
    if controller is not None:
        law = get_law(controller)
        settings = law.make_settings(lin, law_settings.get(controller, {}))
        ctrl = law.design(lin, 1.0 / rate_hz, settings)
        report = check_nominal_stability(lin, ctrl)
        out.update({
            "controller": controller,
            "settings": settings.as_dict(),
            "rate_hz": rate_hz,
            "closed_loop_poles": sorted(report.closed_loop_poles_continuous, key=lambda z: (z.real, z.imag)),
            "stable": bool(report.stable_continuous),
            "closed_loop_poles_discrete": sorted(report.closed_loop_poles_discrete, key=lambda z: (-abs(z), z.imag)),
            "stable_discrete": bool(report.stable_discrete),
        })
    return out


def _text(r: Mapping[str, Any]) -> str:
    def fmt(z: Any) -> str:
        z = complex(z)
        return f"{z.real:12.4f} {z.imag:+12.4f}j"

    lines = [f"{r['model']} ({r['params']}) at x_eq = {np.round(r['x_eq'], 6).tolist()} "
             f"({', '.join(r['state_names'])}), u_eq = {np.round(r['u_eq'], 6).tolist()}",
             "A =", np.array2string(np.asarray(r["A"]), precision=5), "B =",
             np.array2string(np.asarray(r["B"]), precision=5), "open-loop poles (rad/s):"]
    lines += ["  " + fmt(z) for z in r["poles"]]
    if "controller" in r:
        lines.append(f"closed loop with {r['controller']} (continuous form): "
                     f"{'stable' if r['stable'] else 'UNSTABLE'}")
        lines += ["  " + fmt(z) for z in r["closed_loop_poles"]]
        lines.append(f"sampled at {r['rate_hz']:g} Hz: {'stable' if r['stable_discrete'] else 'UNSTABLE'} "
                     f"(max |z| = {max(abs(complex(z)) for z in r['closed_loop_poles_discrete']):.6f})")
    return "\n".join(lines)


def _handle(args: argparse.Namespace) -> int:
    result = linearize(args.model, args.params, parse_assignments(args.set), args.controller, args.rate)
    emit(result, args.json, _text)
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "linearize", help=help_of("linearize"),
        description="Prints A, B, C, D (SI: states gap m, velocity m/s, current A; input A or V) and the "
        "open-loop poles; with --controller also the closed-loop poles of the law's continuous form and "
        "of its sampled form at --rate.")
    p.add_argument("model", metavar="MODEL", help="plant model: ball_inoue | ball_hata | plate_hasegawa")
    p.add_argument("--params", default=None, help="parameter set name or YAML file (default: the model's)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a model parameter (e.g. alpha_s=0.0125) or a law setting (e.g. pd.kp=1400)")
    p.add_argument("--controller", default=None, help="close the loop with this law (pd, lqr, ...)")
    p.add_argument("--rate", type=real("Hz", gt=0), default=1000.0,
                   help="sample rate of the sampled form, Hz (default 1000)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    p.set_defaults(handler=_handle)
