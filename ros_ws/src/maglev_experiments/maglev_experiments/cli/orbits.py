"""``maglev orbits``: periodic orbits of the forced closed loop (response curves, brute-force diagrams,
the linear stability limit). The handlers are typed functions returning JSON-able dicts."""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from maglev_experiments.cli import common
from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    CliError,
    check_law_settings,
    count,
    emit,
    load_plant,
    output_directory,
    parse_assignments,
    power_of_two,
    real,
    split_law_settings,
)
from maglev_experiments.progress import continuation_bar
from maglev_experiments.simulation.orbits import (
    DiagramOptions,
    LoopSpec,
    build_loop,
    diagram,
    response_curve,
    stability_limit,
)
from maglev_experiments.simulation.orbits.errors import UnknownNameError
from maglev_experiments.simulation.orbits.output import (
    curve_to_csv,
    diagram_to_csv,
    plot_diagram,
    plot_multipliers,
    plot_response,
    write_json,
)


def parse_range(text: str, option: str, unit: str = "Hz", *, positive: bool = True) -> tuple[float, float]:
    """``"8:16"`` -> (8.0, 16.0): finite, FROM < TO, FROM > 0 when ``positive``; the error names the option."""
    return common.parse_range(text, option, unit, positive=positive)


def loop_spec(
    model: str,
    params: str | None,
    controller: str,
    assignments: Mapping[str, float],
    f0_n: float,
    form: str,
    rate_hz: float,
) -> LoopSpec:
    """The :class:`LoopSpec` of the common options (``--set law.name=v`` goes to the law's settings).

    The model, parameter set, law and every setting are checked here, so a bad one is named by
    its option before any orbit is computed.
    """
    overrides, laws = split_law_settings(assignments)
    unknown = sorted(set(laws) - {controller})
    if unknown:
        raise CliError(
            f"--set {unknown[0]}.*: settings for law {unknown[0]!r}, but --controller is {controller!r}"
        )
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise CliError(f"--rate: must be a finite sample rate > 0 Hz, not {rate_hz!r}")
    spec = LoopSpec(
        model,
        params,
        controller,
        overrides,
        laws.get(controller, {}),
        f0_n,
        form,  # type: ignore[arg-type]
        1.0 / rate_hz,
    )
    plant = load_plant(model, params, spec.overrides, model_option="MODEL")
    check_law_settings(plant, controller, {controller: spec.settings} if spec.settings else {})
    return spec


def response_curve_command(
    spec: LoopSpec, freq_hz: tuple[float, float], period: int, plots: Path | None
) -> dict[str, Any]:
    """Branches (up to ``period``-T by period-doubling branch switching) and bifurcations over ``freq_hz``."""
    with continuation_bar("response curve") as callback:
        curve = response_curve(build_loop(spec), *freq_hz, max_period=period, callback=callback)
    out = curve.to_dict()
    if plots is not None:
        out["files"] = [
            str(plot_response(curve, plots / "response_curve.png")),
            str(curve_to_csv(curve, plots / "response_curve.csv")),
            str(write_json(out, plots / "response_curve.json")),
        ]
        out["files"] += [
            str(plot_multipliers(b, plots / f"multipliers_{i}_{b.period}T.png"))
            for i, b in enumerate(curve.branches)
        ]
    return out


def diagram_command(
    spec: LoopSpec,
    freq_hz: tuple[float, float],
    step_hz: float,
    direction: Literal["up", "down"],  # argparse choices; DiagramOptions checks it again
    transient: int,
    record: int,
    plots: Path | None,
) -> dict[str, Any]:
    """Brute-force sweep (direct integration, carried state) over ``freq_hz``."""
    diag = diagram(
        build_loop(spec),
        *freq_hz,
        step_hz,
        DiagramOptions(direction=direction, transient_periods=transient, record_periods=record),
    )
    out = diag.to_dict()
    if plots is not None:
        out["files"] = [
            str(plot_diagram(diag, plots / f"diagram_{direction}.png")),
            str(diagram_to_csv(diag, plots / f"diagram_{direction}.csv")),
        ]
    return out


def stability_limit_command(
    spec: LoopSpec, param: str, value_range: tuple[float, float] | None, n_scan: int
) -> dict[str, Any]:
    """Parameter values where the unforced equilibrium changes stability."""
    system = build_loop(spec)
    name = param.partition(".")[2] if "." in param else param
    from maglev_experiments.simulation.orbits.maglev import ALIASES

    name = ALIASES.get(name, name)
    try:
        current = system.value(name)
    except UnknownNameError as exc:
        raise CliError(f"--param {param}: {exc}") from None
    lo, hi = value_range if value_range is not None else (0.2 * current, 3.0 * current)
    out = stability_limit(system, name, lo, hi, n_scan).to_dict()
    out["current_value"] = current
    return out


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", metavar="MODEL", help="plant model: ball_inoue | ball_hata")
    p.add_argument("--params", default=None, help="parameter set name or YAML file (default: the model's)")
    p.add_argument("--controller", default="pd", help="control law (default pd)")
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="model parameter (e.g. current_lag_s=0.008) or law setting (e.g. pd.kp=1400), SI",
    )
    p.add_argument("--f0", type=real("N", ge=0), default=0.98, help="forcing amplitude f0, N (default 0.98)")
    p.add_argument(
        "--form",
        choices=("continuous", "sampled"),
        default="continuous",
        help="controller form: continuous (analysis) or the node's discrete law with a held command",
    )
    p.add_argument("--rate", type=real("Hz", gt=0), default=1000.0,
                   help="controller sample rate, Hz (sampled form; default 1000)")
    p.add_argument("--json", action="store_true", help="print JSON for scripts")
    common.progress_option(p)


def _spec(args: argparse.Namespace) -> LoopSpec:
    return loop_spec(
        args.model, args.params, args.controller, parse_assignments(args.set), args.f0, args.form, args.rate
    )


def _text_curve(r: Mapping[str, Any]) -> str:
    lines = [f"{len(r['branches'])} branch(es), {r['message']}"]
    for b in r["branches"]:
        pts = b["points"]
        amp = max(p["amplitude_m"] for p in pts) * 1e3 if pts else float("nan")
        lines.append(f"  {b['period']}T: {len(pts)} points, max amplitude {amp:.4f} mm")
    for f in r["bifurcations"]:
        lines.append(
            f"  {f['kind']:16s} {f['period']}T at {f['freq_hz']:.6f} Hz, "
            f"amplitude {f['amplitude_m'] * 1e3:.4f} mm"
        )
    return "\n".join(lines + [f"  wrote {f}" for f in r.get("files", [])])


def _text_diagram(r: Mapping[str, Any]) -> str:
    lines = [
        f"{len(r['points'])} frequencies ({r['direction']} sweep); period per frequency (0: none found):"
    ]
    lines += [
        f"  {p['freq_hz']:8.3f} Hz  period {p['period']:2d}  "
        f"peak {max(p['peaks_m'], default=float('nan')) * 1e3:.4f} mm"
        for p in r["points"]
    ]
    return "\n".join(lines + [f"  wrote {f}" for f in r.get("files", [])])


def _text_limit(r: Mapping[str, Any]) -> str:
    return f"{r['parameter']} = {r['current_value']:g}: {r['message']}; limits {r['limits']}"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``maglev orbits response-curve | diagram | stability-limit``."""
    top = subparsers.add_parser(
        "orbits",
        help=help_of("orbits"),
        description="Periodic orbits of the closed loop forced by f0 cos(wt) on the body.",
    )
    sub = top.add_subparsers(dest="orbits_command", metavar="SUBCOMMAND")
    top.set_defaults(handler=lambda args: (top.print_help(), 2)[1])

    rc = sub.add_parser("response-curve", help="all branches and bifurcations over a frequency range")
    _common(rc)
    rc.add_argument("--freq", required=True, metavar="FROM:TO", help="frequency range, Hz")
    rc.add_argument(
        "--period", type=power_of_two, default=1,
        help="follow period doublings up to this period (1, 2, 4, ... forcing periods)"
    )
    rc.add_argument("--plots", type=output_directory, default=None, metavar="DIR", help="write PNG/CSV/JSON here")
    rc.set_defaults(
        handler=lambda a: _emit(
            response_curve_command(_spec(a), parse_range(a.freq, "--freq"), a.period, a.plots),
            a.json,
            _text_curve,
        )
    )

    dg = sub.add_parser("diagram", help="brute-force bifurcation diagram by direct integration")
    _common(dg)
    dg.add_argument("--freq", required=True, metavar="FROM:TO", help="frequency range, Hz")
    dg.add_argument("--step", type=real("Hz", gt=0), default=0.05, help="frequency step, Hz (default 0.05)")
    dg.add_argument("--direction", choices=("up", "down"), default="down", help="sweep direction")
    dg.add_argument("--transient", type=count(0, what="forcing periods"), default=200,
                    help="periods discarded per frequency (default 200)")
    dg.add_argument("--record", type=count(1, what="forcing periods"), default=32,
                    help="periods recorded per frequency (default 32)")
    dg.add_argument("--plots", type=output_directory, default=None, metavar="DIR", help="write PNG/CSV here")
    dg.set_defaults(
        handler=lambda a: _emit(
            diagram_command(
                _spec(a), parse_range(a.freq, "--freq"), a.step, a.direction, a.transient, a.record, a.plots
            ),
            a.json,
            _text_diagram,
        )
    )

    sl = sub.add_parser("stability-limit", help="linear stability boundary of the equilibrium in a parameter")
    _common(sl)
    sl.add_argument("--param", required=True, help="parameter (alpha = current_lag_s, pd.kp, ...)")
    sl.add_argument(
        "--range", default=None, metavar="LO:HI", help="scan interval (default 0.2x .. 3x the value)"
    )
    sl.add_argument("--scan", type=count(2, what="points"), default=41,
                    help="scan points before refinement (default 41)")
    sl.set_defaults(
        handler=lambda a: _emit(
            stability_limit_command(
                _spec(a),
                a.param,
                parse_range(a.range, "--range", "SI units", positive=False) if a.range else None,
                a.scan,
            ),
            a.json,
            _text_limit,
        )
    )


def _emit(result: dict[str, Any], as_json: bool, text: Any) -> int:
    emit(result, as_json, text)
    return 0
