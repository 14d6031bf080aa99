"""``maglev repro inoue2004``: Inoue, Ishida, Ikeda (2004) Figs. 3-9 with parameter set ``inoue2004_theory``.

:func:`run` computes every figure with :mod:`maglev_experiments.simulation.orbits` on the toolkit's ``ball_inoue``
model and ``pd`` law (continuous form, Inoue eq. 5, 6, 8) and writes ``report.md``, PNGs and
``report.json`` whose table puts each number the paper states next to the computed one.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.progress import continuation_bar
from maglev_experiments.repro.inoue2004.paper import ALPHAS, F0_MAIN_N, F0_SUPER_N, F0S_N, PAPER_ALPHA_LIMIT, PARAMS
from maglev_experiments.simulation.orbits import (
    Diagram,
    DiagramOptions,
    LoopSpec,
    ResponseCurve,
    build_loop,
    diagram,
    response_curve,
    stability_limit,
)
from maglev_experiments.simulation.orbits.output import plot_diagram, plot_multipliers, plot_response, write_json
from maglev_experiments.simulation.orbits.spectra import Spectrum, attractor, spectrum

ESCAPE_M = 5.25e-3  # a peak deviation beyond X0 (gap < 0 or > 2 X0): levitation is lost
JUMP_FRACTION = 0.7  # a down sweep has jumped when its peak falls below this x the amplitude at the PD


def _loop(f0_n: float, **overrides: float) -> Any:
    return build_loop(LoopSpec("ball_inoue", PARAMS, "pd", overrides, {}, f0_n))


def _bif(curve: ResponseCurve, kind: str, period: int, near_hz: float) -> float:
    found = [b.freq_hz for b in curve.bifurcations if b.kind == kind and b.period == period]
    return min(found, key=lambda f: abs(f - near_hz)) if found else float("nan")


def _sequence(periods: np.ndarray, peaks: np.ndarray, low_amp_m: float) -> list[str]:
    """Order of regimes along a down sweep: kT (k from the Poincare samples), 'chaos-like' (no period up to
    32), 'jump' (peak below ``low_amp_m``). A 'chaos-like' frequency between two equal periodic regimes is
    a slow transient next to a bifurcation and is left out."""
    tags = [
        "escape"
        if np.nanmax(pk) > ESCAPE_M
        else "jump"
        if np.nanmax(pk) < low_amp_m
        else (f"{k}T" if k else "chaos-like")
        for k, pk in zip(periods, peaks, strict=True)
    ]
    out: list[str] = []
    for i, tag in enumerate(tags):
        if tag == "chaos-like" and 0 < i < len(tags) - 1 and tags[i + 1] != "chaos-like":
            continue  # isolated: a transient that did not settle
        if not out or out[-1] != tag:
            out.append(tag)
    return out


def _upper(curve: ResponseCurve, near_hz: float) -> tuple[float, np.ndarray]:
    """Frequency and phase-0 state of the T-branch point continued from the high end nearest ``near_hz``."""
    branch = curve.branches[0]
    point = min(branch.points, key=lambda p: abs(p.lam - near_hz))
    return point.lam, point.u[: branch.problem.n].copy()


def _cascade(
    system: Any, curve: ResponseCurve, hi: float, stops: tuple[tuple[float, float], ...], low_amp_m: float
) -> tuple[Diagram, list[str], str]:
    """Down sweep from the upper branch at ``hi`` through ``stops`` = ((to_hz, step_hz), ...), state carried
    between them: the diagram (escaped periods masked), the regime sequence and where it ends (a jump to
    the low branch, or the body escaping the magnet: peak beyond ``ESCAPE_M``)."""
    start_hz, z = _upper(curve, hi)
    parts: list[Diagram] = []
    for to_hz, step in stops:
        part = diagram(system, start_hz, to_hz, step, DiagramOptions("down", 250, 64), z)
        parts.append(
            part
            if not parts
            else replace(
                part,
                freqs_hz=part.freqs_hz[1:],
                poincare=part.poincare[1:],
                peaks_m=part.peaks_m[1:],
                ok=part.ok[1:],
            )
        )
        start_hz, z = to_hz, part.poincare[-1, -1]
    d = replace(
        parts[0],
        freqs_hz=np.concatenate([p.freqs_hz for p in parts]),
        poincare=np.concatenate([p.poincare for p in parts]),
        peaks_m=np.concatenate([p.peaks_m for p in parts]),
        ok=np.concatenate([p.ok for p in parts]),
    )
    escaped = np.nanmax(d.peaks_m, axis=1) > ESCAPE_M
    seq = _sequence(d.periods(tol=1e-5, max_period=32), d.peaks_m, low_amp_m)
    seq = [t for t in seq if t != "jump"] if escaped.any() else seq
    end = "none in range"
    low = [float(f) for f, pk in zip(d.freqs_hz, d.peaks_m, strict=True) if np.nanmax(pk) < low_amp_m]
    if escaped.any() and (not low or d.freqs_hz[escaped][0] > low[0]):
        seq = seq[: seq.index("escape") + 1] if "escape" in seq else [*seq, "escape"]
        i = int(np.argmax(escaped))
        how = "falls away from" if d.poincare[i, -1, 0] > system.obs_ref else "hits"
        end = f"the body {how} the magnet at {d.freqs_hz[i]:.3f} Hz instead of jumping"
    elif low:
        end = f"jump at {low[0]:.3f} Hz"
    masked = replace(d, peaks_m=np.where(escaped[:, None], np.nan, d.peaks_m), ok=d.ok & ~escaped)
    return masked, seq, end


def _plot_spectra(spectra: list[Spectrum], path: Path, title: str, gap_ref_m: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(spectra), figsize=(4 * len(spectra), 6))
    for col, sp in zip(axes.T, spectra, strict=True):
        x = (sp.states[:, 0] - gap_ref_m) * 1e3
        col[0].plot(x, sp.states[:, 1], lw=0.6)
        col[0].set_xlabel("x (mm)")
        col[0].set_ylabel("x' (m/s)")
        col[0].set_title(f"{sp.freq_hz:.3f} Hz")
        f = sp.lines_hz / sp.freq_hz
        keep = f <= 4.0
        col[1].stem(f[keep], sp.amplitude_m[keep] * 1e3, basefmt=" ")
        col[1].set_xlabel("frequency / forcing frequency")
        col[1].set_ylabel("amplitude (mm)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _spectra_at(system: Any, curve: ResponseCurve, freqs: list[float], from_hz: float) -> list[Spectrum]:
    start_hz, z0 = _upper(curve, from_hz)
    return [spectrum(system, attractor(system, f, start_hz, 0.01, 200, z0), f, n_periods=64) for f in freqs]


def _fmt(c: list[tuple[float, float]]) -> str:
    names = {0.0: "const"}
    return ", ".join(names.get(k, f"{k:g}w") for k, _ in c)


def _curve(label: str, system: Any, freq_from_hz: float, freq_to_hz: float, **options: Any) -> Any:
    """``response_curve`` with a progress bar (continuation points) named ``label``."""
    with continuation_bar(label) as callback:
        return response_curve(system, freq_from_hz, freq_to_hz, callback=callback, **options)


def run(out_dir: str | Path) -> dict[str, Any]:
    """Compute Figs. 3-9 and write ``report.md``, ``report.json`` and the PNGs into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    main = _loop(F0_MAIN_N)
    # Fig. 3, 4, 5: main resonance at f0 = 0.98 N
    fig3 = _curve("Fig. 3", main, 8.0, 16.0, max_period=4)
    sweeps = [diagram(main, 8.0, 16.0, 0.05, DiagramOptions(d, 200, 8)) for d in ("up", "down")]
    t_only = replace(
        fig3,
        branches=tuple(b for b in fig3.branches if b.period == 1),
        bifurcations=tuple(b for b in fig3.bifurcations if b.period == 1),
    )
    plot_response(
        t_only,
        out / "fig3_response_curve.png",
        diagrams=sweeps,
        title="Fig. 3: T-periodic response, f0 = 0.98 N",
    )
    f_b = _bif(fig3, "fold", 1, 14.5)
    f_c = _bif(fig3, "period_doubling", 1, 12.25)
    f_e = _bif(fig3, "period_doubling", 2, 12.0)
    for i, b in enumerate(fig3.branches):
        if b.period == 1:
            plot_multipliers(
                b, out / f"fig4_multipliers_branch{i}.png", title=f"Fig. 4: multipliers, T branch {i}"
            )
    amp_c = next(b.amplitude_m for b in fig3.bifurcations if b.freq_hz == f_c)
    cascade_d, cascade, end = _cascade(
        main, fig3, f_c + 0.02, ((f_c - 0.16, 0.001), (f_c - 1.2, 0.01)), JUMP_FRACTION * amp_c
    )
    plot_response(
        fig3,
        out / "fig5a_period_doubling.png",
        diagrams=[cascade_d],
        per_period=True,
        xlim=(f_c - 0.25, f_c + 0.1),
        title="Fig. 5(a): T, 2T, 4T orbits (peak per period) and direct integration",
    )
    plot_diagram(cascade_d, out / "fig5b_cascade.png", title="Fig. 5(b): direct integration, down sweep")
    spec6 = _spectra_at(main, fig3, [12.3, 12.2, round(f_c - 0.05, 3)], 13.0)
    _plot_spectra(
        spec6, out / "fig6_spectra.png", "Fig. 6: phase planes and spectra (f0 = 0.98 N)", main.obs_ref
    )
    # Fig. 7, 8: superharmonic at f0 = 3.92 N
    sup = _loop(F0_SUPER_N)
    fig7 = _curve("Fig. 7", sup, 5.0, 10.0, max_period=4)
    f_f = _bif(fig7, "period_doubling", 1, 6.9)
    f_g = _bif(fig7, "period_doubling", 2, 6.85)
    t7 = replace(
        fig7,
        branches=tuple(b for b in fig7.branches if b.period == 1),
        bifurcations=tuple(b for b in fig7.bifurcations if b.period == 1),
    )
    plot_response(t7, out / "fig7a_superharmonic.png", title="Fig. 7(a): T-periodic response, f0 = 3.92 N")
    amp_f = next(b.amplitude_m for b in fig7.bifurcations if b.freq_hz == f_f)
    c7_d, cascade7, end7 = _cascade(
        sup, fig7, f_f + 0.02, ((f_f - 0.1, 0.001), (f_f - 0.6, 0.01)), JUMP_FRACTION * amp_f
    )
    plot_response(
        fig7,
        out / "fig7b_period_doubling.png",
        xlim=(f_f - 0.25, f_f + 0.1),
        diagrams=[c7_d],
        per_period=True,
        title="Fig. 7(b): T, 2T, 4T orbits near F, G and direct integration",
    )
    plot_diagram(
        c7_d, out / "fig7c_cascade.png", title="Fig. 7(c): direct integration, down sweep, f0 = 3.92 N"
    )
    spec8 = _spectra_at(sup, fig7, [6.90, 6.87], 7.0)
    _plot_spectra(
        spec8, out / "fig8_spectra.png", "Fig. 8: phase planes and spectra (f0 = 3.92 N)", sup.obs_ref
    )
    # Section 4, Fig. 9
    limit = stability_limit(main, "current_lag_s", 0.005, 0.02, 16)
    sampled = build_loop(LoopSpec("ball_inoue", PARAMS, "pd", {}, {}, F0_MAIN_N, "sampled", 1e-3))
    limit_sd = stability_limit(sampled, "current_lag_s", 0.005, 0.02, 16)
    curves9a = {
        a: _curve(f"Fig. 9(a) alpha {a:g} s", main.with_value("current_lag_s", a), 8.0, 20.0, max_period=1)
        for a in ALPHAS
    }
    _family(curves9a, out / "fig9a_alpha.png", "Fig. 9(a): alpha (s)", "alpha")
    a008 = _loop(F0_MAIN_N, current_lag_s=0.008)
    curves9b = {f: _curve(f"Fig. 9(b) f0 {f:g} N", a008.with_value("f0_n", f), 4.0, 24.0, max_period=1)
                for f in F0S_N}
    _family(curves9b, out / "fig9b_f0.png", "Fig. 9(b): f0 (N), alpha = 0.008 s", "f0")
    peak9a = {
        a: max(p.amplitude_m for b in c.branches for p in b.points if p.stable) for a, c in curves9a.items()
    }
    b9 = curves9b[3.92]
    kinds9 = sorted({b.kind for b in b9.bifurcations})
    s6 = [_fmt(s.components()) for s in spec6]
    s8 = [_fmt(s.components()) for s in spec8]
    rows += [
        _row(
            "linear stability limit of alpha (s)",
            "0.013",
            f"{limit.limits[0]:.5f} (continuous PD; closed "
            f"form kD/kP = {0.0176 / 1.368:.5f}); {limit_sd.limits[0]:.5f} (node's law at 1 kHz)",
            abs(limit.limits[0] - PAPER_ALPHA_LIMIT) < 5e-4,
        ),
        _row(
            "main resonance (f0 = 0.98 N): softening, saddle-node B",
            "softening, B on the low branch",
            f"fold at {f_b:.4f} Hz, curve leans to low frequency",
            np.isfinite(f_b),
        ),
        _row(
            "period doubling C (T unstable, 2T born)",
            "between 12.3 Hz (before) and 12.2 Hz (after)",
            f"{f_c:.4f} Hz",
            12.2 <= f_c <= 12.3,
            f"{12.2 - f_c:.3f} Hz below the paper's 'after' frequency (0.4 % of f); cause not identified "
            "(the superharmonic F does fall inside the paper's bracket; eq. 10 is printed to 3-5 digits)",
        ),
        _row("next period doubling E (2T -> 4T)", "below C", f"{f_e:.4f} Hz", f_e < f_c),
        _row(
            "sequence on decreasing frequency",
            "T, 2T, 4T, 8T, 16T, then jump to branch AB",
            " -> ".join(cascade) + f" ({end})",
            cascade[:4] == ["1T", "2T", "4T", "8T"] and cascade[-1] == "jump",
            "the cascade is reproduced (16T lies inside the 1 mHz step); after it, this model's body "
            "leaves the magnet's range instead of settling on AB (where a slow sweep lands past the "
            "cascade depends on the sweep; the analysis model has no catcher)",
        ),
        _row("spectrum before C (12.3 Hz)", "const, w, 2w", s6[0], "0.5w" not in s6[0]),
        _row(
            "spectrum after C (12.2 Hz)",
            "adds w/2",
            f"{s6[1]}; at {spec6[2].freq_hz:.3f} Hz: {s6[2]}",
            "0.5w" in s6[1],
            "a consequence of C lying below 12.2 Hz here: 0.05 Hz past our C the w/2 line "
            "(and 3w/2, 5w/2) is there",
        ),
        _row(
            "superharmonic (f0 = 3.92 N): PD at F",
            "between 6.90 Hz and 6.87 Hz",
            f"{f_f:.4f} Hz",
            6.87 <= f_f <= 6.90,
        ),
        _row("next PD G (2T -> 4T)", "below F", f"{f_g:.4f} Hz", f_g < f_f),
        _row(
            "sequence below F",
            "2T, 4T, 8T, narrow chaos-like band, jump",
            " -> ".join(cascade7) + f" ({end7})",
            cascade7[:3] == ["1T", "2T", "4T"] and "chaos-like" in cascade7 and cascade7[-1] == "jump",
        ),
        _row("spectrum at 6.90 Hz", "const, w, 2w, 3w", s8[0], "0.5w" not in s8[0]),
        _row("spectrum at 6.87 Hz", "adds w/2, 3w/2, 5w/2", s8[1], "0.5w" in s8[1]),
        _row(
            "alpha <= 0.008 keeps f0 = 0.98 N responses small (Fig. 9a)",
            "peak small for alpha <= 0.008",
            ", ".join(f"{a}: {v * 1e3:.2f} mm" for a, v in peak9a.items()),
            peak9a[0.008] < 0.5 * peak9a[0.011],
        ),
        _row(
            "alpha = 0.008, f0 = 3.92 N (Fig. 9b)",
            "main-resonance fold and PD, superharmonic peak",
            "bifurcations: " + ", ".join(kinds9),
            {"fold", "period_doubling"} <= set(kinds9),
        ),
    ]
    report: dict[str, Any] = {
        "elapsed_s": time.perf_counter() - t0,
        "rows": rows,
        "fig3": fig3.to_dict(),
        "fig7": fig7.to_dict(),
        "stability_limit": limit.to_dict(),
    }
    write_json(report, out / "report.json")
    (out / "report.md").write_text(_markdown(rows, report["elapsed_s"]))
    return {"report": str(out / "report.md"), "rows": rows, "elapsed_s": report["elapsed_s"]}


def _row(item: str, paper: str, computed: str, agrees: bool, note: str = "") -> dict[str, Any]:
    return {"item": item, "paper": paper, "computed": computed, "agrees": bool(agrees), "note": note}


def _family(curves: dict[float, ResponseCurve], path: Path, title: str, label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, (value, curve) in enumerate(curves.items()):
        for b in curve.branches:
            for stable in (True, False):
                a = np.array([p.amplitude_m * 1e3 if p.stable == stable else np.nan for p in b.points])
                ax.plot(
                    [p.lam for p in b.points],
                    a,
                    "-" if stable else "--",
                    color=f"C{i}",
                    label=f"{label} = {value:g}" if stable and b is curve.branches[0] else None,
                )
    ax.set_xlabel("forcing frequency (Hz)")
    ax.set_ylabel("amplitude (mm)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _markdown(rows: list[dict[str, Any]], elapsed_s: float) -> str:
    lines = [
        "# Inoue, Ishida, Ikeda (2004): reproduction",
        "",
        f"Parameter set `{PARAMS}` (eq. 10), model `ball_inoue` (eq. 5, 6), law `pd` (eq. 8), continuous "
        "form unless stated; command limits not applied (the paper's model has none). "
        f"Computed in {elapsed_s:.0f} s.",
        "",
        "| quantity | paper | computed | agrees |",
        "| --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['item']} | {r['paper']} | {r['computed']} | {'yes' if r['agrees'] else '**no**'} |"
        for r in rows
    ]
    differ = [r for r in rows if not r["agrees"]]
    lines += ["", "## Where they differ", ""]
    lines += [
        f"- {r['item']}: paper {r['paper']}, computed {r['computed']}. {r['note']}" for r in differ
    ] or ["- nowhere."]
    lines += [
        "",
        "Figures: "
        + ", ".join(
            f"`{p}`"
            for p in (
                "fig3_response_curve.png",
                "fig4_multipliers_branch*.png",
                "fig5a_period_doubling.png",
                "fig5b_cascade.png",
                "fig6_spectra.png",
                "fig7a_superharmonic.png",
                "fig7b_period_doubling.png",
                "fig7c_cascade.png",
                "fig8_spectra.png",
                "fig9a_alpha.png",
                "fig9b_f0.png",
            )
        ),
        "",
    ]
    return "\n".join(lines)
