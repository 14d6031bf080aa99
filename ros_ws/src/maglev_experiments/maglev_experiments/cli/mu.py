"""``maglev mu bounds|design|analyze``: structured singular values and mu-synthesis.

* ``mu bounds --npz FILE --blocks SPEC [--json]``: both bounds of a user's frequency
  response. FILE holds ``M`` (n_z x n_w, or F x n_z x n_w with ``freq_rad_s`` (F,)); SPEC
  lists the blocks in order (``r1 r1 r1 c1 c1``, ``r2 c1 f2x2``: rK real scalar repeated
  K times, cK complex scalar repeated K times, fPxQ full complex P x Q block).
* ``mu design PROBLEM --method dk|dk-mixed|dgk [--order N] [--reduce N] --out FILE``:
  mu-synthesis on a named problem (``hata1998-additive``, ``hata1998-structured``,
  ``hata1998-structured-1.2mm``); ``--order`` fixes the D-scale fit order (default:
  automatic), ``--reduce`` truncates the controller; writes a controller file.
* ``mu analyze --controller FILE PROBLEM [--mu mixed|complex] [--json] [--plots DIR]``:
  robust stability / performance peaks of a controller file on a problem.

The handlers are typed functions returning JSON-able dicts; argument parsing stays here.
"""

from __future__ import annotations

import argparse
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.cli.commands import help_of
from maglev_experiments.cli.common import (
    CliError,
    count,
    emit,
    input_file,
    output_directory,
    output_file,
    progress_option,
)
from maglev_experiments.progress import iteration_bar


def mu_bounds_file(npz: Path, blocks: str) -> dict[str, Any]:
    """Bounds of the matrices in ``npz`` for the block ``blocks`` spec (JSON-able)."""
    from maglev_control.robust import BlockStructure, mu_bounds
    from maglev_control.robust.errors import BlockStructureError, DimensionError

    try:
        data = np.load(npz, allow_pickle=False)
    except FileNotFoundError:
        raise CliError(f"--npz {npz}: no such file") from None
    except OSError as exc:
        raise CliError(f"--npz {npz}: not readable ({exc.strerror or exc})") from None
    except (ValueError, zipfile.BadZipFile):  # (numpy's message speaks of pickles: not what a user gave)
        raise CliError(f"--npz {npz}: not an .npz archive of numeric arrays") from None
    with data:
        if "M" not in data.files:
            raise CliError(f"--npz {npz}: has no array 'M' (found {sorted(data.files)})")
        m = np.asarray(data["M"])
        freq = np.asarray(data["freq_rad_s"], dtype=float) if "freq_rad_s" in data.files else None
    if m.ndim == 3 and freq is None:
        raise CliError(f"--npz {npz}: a stack of {m.shape[0]} matrices needs 'freq_rad_s'")
    try:
        structure = BlockStructure.from_spec(blocks)
    except BlockStructureError as exc:
        raise CliError(f"--blocks {blocks!r}: {exc}") from None
    if not np.all(np.isfinite(m)):
        raise CliError(f"--npz {npz}: M has non-finite entries (nan or inf)")
    if freq is not None and not np.all(np.isfinite(freq)):
        raise CliError(f"--npz {npz}: freq_rad_s has non-finite entries (nan or inf)")
    try:
        b = mu_bounds(m, structure, freq_rad_s=freq)
    except (BlockStructureError, DimensionError) as exc:  # M does not fit the structure
        raise CliError(f"--npz {npz}: {exc}") from None
    out: dict[str, Any] = {
        "blocks": structure.spec,
        "upper": b.upper,
        "lower": b.lower,
        "upper_peak": b.upper_peak,
        "lower_peak": b.lower_peak,
        "max_gap": float(np.max(b.gap)),
    }
    if freq is not None:
        out["freq_rad_s"] = freq
        out["peak_freq_rad_s"] = b.peak_freq_rad_s
    return out


def mu_design(
    problem: str, method: str, out: Path, order: int | None, reduce_to: int | None, max_iter: int | None
) -> dict[str, Any]:
    """Run a synthesis method on a named problem and write the controller file."""
    from maglev_control.robust import design_controller_file

    if out.is_dir():
        raise CliError(f"--out {out}: is a directory, not a controller file")
    if not out.absolute().parent.is_dir():
        raise CliError(f"--out {out}: no directory {out.absolute().parent}")

    with iteration_bar(f"{method} {problem}") as callback:
        res = design_controller_file(problem, method, out, fit_order=order, reduce_to=reduce_to,
                                     max_iter=max_iter, callback=callback)
    if not res.get("success"):
        raise CliError(f"design of {problem} by {method} failed: {res.get('message')}")
    return res


def mu_analyze(controller: Path, problem: str, mu: str, plots: Path | None) -> dict[str, Any]:
    """Robust stability / performance of a controller file on a named problem."""
    from maglev_control.robust import analyze, get_problem, load_controller_file
    from maglev_control.robust.errors import ControllerFileError
    from maglev_control.robust.plots import plot_bounds

    prob = get_problem(problem)
    try:
        cf = load_controller_file(controller)
    except ControllerFileError as exc:
        raise CliError(f"--controller: {exc}") from None
    k = cf.controller()
    if k.ninputs != prob.nmeas or k.noutputs != prob.ncon:
        raise CliError(
            f"--controller {controller}: is {k.noutputs}x{k.ninputs}, {problem} needs "
            f"{prob.ncon}x{prob.nmeas}"
        )
    res = analyze(prob, k, mixed=(mu == "mixed"))
    out = dict(res.summary())
    out.update({"problem": problem, "controller": str(controller), "mu": mu})
    if plots is not None:
        plots.mkdir(parents=True, exist_ok=True)
        out["plots"] = [
            str(
                plot_bounds(
                    {"RS": res.rs},
                    plots / "robust_stability.png",
                    title=f"{problem}: robust stability ({mu} mu)",
                )
            ),
            str(
                plot_bounds(
                    {"RP": res.rp},
                    plots / "robust_performance.png",
                    title=f"{problem}: robust performance ({mu} mu)",
                )
            ),
        ]
    return out


def _text_bounds(r: dict[str, Any]) -> str:
    lines = [
        f"blocks {r['blocks']}: upper peak {r['upper_peak']:.6g}, lower peak {r['lower_peak']:.6g}, "
        f"max gap {r['max_gap']:.3g}"
    ]
    if "peak_freq_rad_s" in r:
        lines.append(f"peak at {r['peak_freq_rad_s']:.6g} rad/s")
    return "\n".join(lines)


def _text_analysis(r: dict[str, Any]) -> str:
    rs, rp = r["robust_stability"], r["robust_performance"]
    return (
        f"{r.get('problem', '')} ({r.get('mu', r.get('mixed'))} mu), order {r['order']}, "
        f"nominally stable: {r['nominal_stable']}\n"
        f"robust stability:   upper {rs['upper_peak']:.4g}, lower {rs['lower_peak']:.4g} at "
        f"{rs['freq_rad_s']:.4g} rad/s\n"
        f"robust performance: upper {rp['upper_peak']:.4g}, lower {rp['lower_peak']:.4g} at "
        f"{rp['freq_rad_s']:.4g} rad/s"
    )


def _text_design(r: dict[str, Any]) -> str:
    return (
        f"wrote {r['path']}: {r['method']} on {r['problem']}, order {r['order']}\n"
        + _text_analysis({**r["complex"], "problem": r["problem"], "mu": "complex"})
        + "\n"
        + _text_analysis({**r["mixed"], "problem": r["problem"], "mu": "mixed"})
    )


def _handle_bounds(args: argparse.Namespace) -> int:
    emit(mu_bounds_file(Path(args.npz), args.blocks), args.json, _text_bounds)
    return 0


def _handle_design(args: argparse.Namespace) -> int:
    res = mu_design(args.problem, args.method, Path(args.out), args.order, args.reduce, args.max_iter)
    emit(res, args.json, _text_design)
    return 0


def _handle_analyze(args: argparse.Namespace) -> int:
    res = mu_analyze(Path(args.controller), args.problem, args.mu, Path(args.plots) if args.plots else None)
    emit(res, args.json, _text_analysis)
    return 0


def _problems() -> list[str]:
    from maglev_control.robust import list_problems

    return list_problems()


def _methods() -> list[str]:
    from maglev_control.robust import list_methods

    return list_methods()


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``mu`` and its sub-commands; each sets a ``handler(args) -> int`` default."""
    p = subparsers.add_parser(
        "mu",
        help=help_of("mu"),
        description=__doc__.split("\n\n")[1] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="mu_command", metavar="SUBCOMMAND", required=True)

    b = sub.add_parser("bounds", help="upper and lower mu bounds of matrices in an .npz file")
    b.add_argument("--npz", required=True, type=input_file, help="file with M (and freq_rad_s for a stack)")
    b.add_argument(
        "--blocks", required=True, help="block spec in order, e.g. 'r1 r1 r1 c1 c1' or 'r2 c1 f2x2'"
    )
    b.add_argument("--json", action="store_true", help="print JSON {upper: [...], lower: [...], ...}")
    b.set_defaults(handler=_handle_bounds)

    d = sub.add_parser("design", help="mu-synthesis on a named problem; writes a controller file")
    d.add_argument("problem", choices=_problems())
    d.add_argument("--method", choices=_methods(), default="dk")
    d.add_argument("--order", type=count(0, what="D-scale fit order"), default=None,
                   help="D-scale fit order (default: automatic)")
    d.add_argument("--reduce", type=count(1, what="controller order"), default=None,
                   help="balanced-truncate the controller to this order")
    d.add_argument("--max-iter", type=count(1, what="iterations"), default=None,
                   help="bound on the synthesis iterations")
    d.add_argument("--out", required=True, type=output_file, help="controller file to write (.npz)")
    d.add_argument("--json", action="store_true")
    progress_option(d)
    d.set_defaults(handler=_handle_design)

    a = sub.add_parser("analyze", help="robust stability / performance of a controller file")
    a.add_argument("problem", choices=_problems())
    a.add_argument("--controller", required=True, type=input_file, help="controller file (.npz)")
    a.add_argument(
        "--mu",
        choices=("mixed", "complex"),
        default="mixed",
        help="treat real parameters as real (mixed, default) or complex",
    )
    a.add_argument("--plots", type=output_directory, default=None, help="directory for the mu plots (PNG)")
    a.add_argument("--json", action="store_true")
    a.set_defaults(handler=_handle_analyze)
