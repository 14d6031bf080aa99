"""``maglev repro hata1998``: the design and analysis part of Hata (1998), chapters 5, 7 and 9.

Recomputes ``Gnom`` (eq. 5.6) from the ``ball_hata`` linearisation; designs ``K_add``
(additive model, D-K), ``K_mu`` (structured model, D-K with complex mu) and its
balanced-truncation reduction, ``K_mu-mix`` (D-scales from the mixed bound) and a D,G-K
design (which the thesis could not run); the ``+-1.2 mm`` variant; their robust
stability / performance mu plots (complex and mixed, both bounds), crossover frequencies
(Table 7.5.2) and the worst-case gain curve (Fig. 9.1). Each controller is written as a
controller file under ``controllers/``; ``K_add``, ``K_mu`` (reduced to 18), ``K_mu-mix`` and the
D,G-K design are then flown on the ``ball_hata`` plant node through the ROS graph
(:mod:`maglev_experiments.repro.hata1998.flights`: chapter 8's set points and 2.85 x weight steps,
bags under ``bags/``). ``report.md`` puts the thesis's numbers next to ours.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.progress import iteration_bar

THESIS_GNOM = {"gain": -28.9, "poles": [-77.8, 77.8, -28.8]}  # eq. (5.6)


def _gnom(problem: Any) -> dict[str, Any]:
    import control as ct

    tf = ct.tf(problem.nominal)
    num = np.ravel(tf.num[0][0])
    num = num[np.abs(num) > 1e-9 * np.max(np.abs(num))]
    return {"gain": float(num[-1]), "poles": sorted(float(p.real) for p in tf.poles())}


def _analyses(problem: Any, k: Any) -> dict[str, Any]:
    from maglev_control.robust import analyze

    out = {}
    for mode in ("complex", "mixed"):
        res = analyze(problem, k, mixed=(mode == "mixed"))
        out[mode] = res
    return out


def _summary(an: dict[str, Any]) -> dict[str, Any]:
    return {mode: res.summary() for mode, res in an.items()}


def _save(path: Path, problem: Any, k: Any, design: dict[str, Any]) -> str:
    from maglev_control.robust.synthesis import save_design

    save_design(path, problem, k, design)
    return str(path)


def _design(problem: Any, method: str, **kw: Any) -> Any:
    from maglev_control.robust import get_method

    with iteration_bar(f"{method} {problem.name}") as callback:
        res = get_method(method).run(problem, callback=callback, **kw)
    if not res.success or res.controller is None:
        raise RuntimeError(f"{method} on {problem.name} failed: {res.message}")
    return res


FLOWN = ("K_add", "K_mu_18", "K_mu_mix", "K_dgk")  # chapter 8 flew K_add, K_mu (reduced), K_mu-mix


def _fly_all(results: dict[str, Any], out: Path, timings: dict[str, float]) -> dict[str, Any]:
    import sys

    from maglev_experiments.repro.hata1998.flights import THESIS_TABLE_8_2, FlightOptions, fly

    flights: dict[str, Any] = {"thesis_K_mu": THESIS_TABLE_8_2, "options": FlightOptions().__dict__}
    for name in FLOWN:
        t = time.perf_counter()
        print(f"[hata1998] flying {name} on the ball_hata plant node ...", file=sys.stderr, flush=True)
        flights[name] = fly(results[name]["file"], out / "bags" / name, name=name).to_dict()
        timings[f"flight_{name}"] = time.perf_counter() - t
    return flights


def run(out_dir: Path, *, flights: bool = True, identification: bool = True) -> dict[str, Any]:
    """Run the reproduction into ``out_dir``; returns the report's summary (JSON-able).

    ``flights=False`` skips the plant-node flights (the design and analysis take about a minute,
    the four flights, at 10 kHz with every topic recorded, about fifteen more here);
    ``identification=False`` skips chapter 5 (:mod:`.identification`: three recorded runs through
    the graph and their identification).
    """
    from maglev_control.robust import (
        DGKOptions,
        crossover_frequency,
        dgk_iteration,
        freq_grid,
        get_problem,
        reduce_controller,
        smallest_robust_order,
        worst_case_gain,
    )
    from maglev_control.robust.plots import plot_bounds, plot_worst_case
    from maglev_experiments.repro.hata1998.problem import THESIS_REFERENCE

    out = Path(out_dir)
    (out / "controllers").mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    add = get_problem("hata1998-additive")
    st = get_problem("hata1998-structured")
    st12 = get_problem("hata1998-structured-1.2mm")
    summary: dict[str, Any] = {"gnom": {"ours": _gnom(st), "thesis": THESIS_GNOM}}

    designs: dict[str, tuple[Any, Any, Any]] = {}  # name -> (problem, controller, synthesis result)
    t = time.perf_counter()
    r = _design(add, "dk")
    designs["K_add"] = (add, r.controller, r)
    timings["K_add"] = time.perf_counter() - t
    t = time.perf_counter()
    r = _design(st, "dk")
    designs["K_mu"] = (st, r.controller, r)
    timings["K_mu"] = time.perf_counter() - t
    red = reduce_controller(st, r.controller, 18)
    designs["K_mu_18"] = (st, red.controller, r)
    t = time.perf_counter()
    r = _design(st, "dk-mixed")
    designs["K_mu_mix"] = (st, r.controller, r)
    timings["K_mu_mix"] = time.perf_counter() - t
    t = time.perf_counter()
    with iteration_bar(f"dgk {st.name}") as callback:
        r = dgk_iteration(st, DGKOptions(initial_controller=designs["K_mu"][1]), callback=callback)
    designs["K_dgk"] = (st, r.controller, r)
    timings["K_dgk"] = time.perf_counter() - t
    t = time.perf_counter()
    r = _design(st12, "dk")
    designs["K_mu_1.2mm"] = (st12, r.controller, r)
    timings["K_mu_1.2mm"] = time.perf_counter() - t
    small = smallest_robust_order(st12, r.controller)
    designs["K_mu_1.2mm_reduced"] = (st12, small.controller, r)

    results: dict[str, Any] = {}
    w = freq_grid(1e-1, 1e5, 400)
    for name, (prob, k, res) in designs.items():
        an = _analyses(prob, k)
        entry = {
            "problem": prob.name,
            "order": int(k.nstates),
            "analysis": _summary(an),
            "crossover_rad_s": crossover_frequency(prob.nominal, k, w),
            "synthesis": {
                "method": res.method,
                "message": res.message,
                "peak_mu": res.peak_mu,
                "history_peak_mu": [h.peak_mu for h in res.history],
            },
        }
        entry["file"] = _save(out / "controllers" / f"{name}.npz", prob, k, entry)
        fig_rs = plot_bounds(
            {"complex": an["complex"].rs, "mixed": an["mixed"].rs},
            out / "figures" / f"{name}_rs.png",
            title=f"{name}: robust stability",
        )
        fig_rp = plot_bounds(
            {"complex": an["complex"].rp, "mixed": an["mixed"].rp},
            out / "figures" / f"{name}_rp.png",
            title=f"{name}: robust performance",
        )
        entry["figures"] = [str(fig_rs), str(fig_rp)]
        results[name] = entry
    summary["controllers"] = results
    t = time.perf_counter()
    alphas = np.array([0.25, 0.5, 0.75, 1.0, 1.25, 1.5])
    wc = worst_case_gain(st, designs["K_mu"][1], alphas, freq_rad_s=freq_grid(1e-1, 1e4, 60), bisections=10)
    timings["worst_case"] = time.perf_counter() - t
    plot_worst_case({"K_mu": wc}, out / "figures" / "worst_case.png", title="worst-case gain (Fig. 9.1)")
    summary["worst_case"] = {"alpha": wc.alpha, "upper": wc.upper, "lower": wc.lower}
    summary["flights"] = _fly_all(results, out, timings) if flights else {}
    if identification:
        from maglev_experiments.repro.hata1998.identification import chapter5

        t = time.perf_counter()
        summary["chapter5"] = chapter5(out / "chapter5")
        timings["chapter5"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    summary["timings_s"] = timings
    summary["comparison"] = _comparison(results, THESIS_REFERENCE, summary["gnom"])
    summary["report_dir"] = str(out)
    (out / "report.md").write_text(_report(summary), encoding="utf-8")
    summary["report"] = str(out / "report.md")
    return _plain(summary)


def _comparison(results: dict[str, Any], ref: dict[str, float], gnom: dict[str, Any]) -> list[dict[str, Any]]:
    def peak(name: str, mode: str, which: str) -> float:
        return float(results[name]["analysis"][mode][which]["upper_peak"])

    peaks = [  # (controller, structure, test, thesis key, note); tables 9.2.x
        ("K_mu", "complex", "RS", "K_mu.rs_complex_peak", "our own D-K run (fits, grid, LFT normalisation differ)"),
        ("K_mu", "mixed", "RS", "K_mu.rs_mixed_peak",
         "thesis: option 'u' bound, lower bound ~0 (not tight); ours is certified by our lower bound"),
        ("K_mu", "complex", "RP", "K_mu.rp_complex_peak", ""),
        ("K_mu", "mixed", "RP", "K_mu.rp_mixed_peak", ""),
        ("K_mu_mix", "complex", "RS", "K_mu_mix.rs_complex_peak", ""),
        ("K_mu_mix", "mixed", "RS", "K_mu_mix.rs_mixed_peak", ""),
        ("K_mu_mix", "complex", "RP", "K_mu_mix.rp_complex_peak", ""),
        ("K_mu_mix", "mixed", "RP", "K_mu_mix.rp_mixed_peak", ""),
    ]
    which = {"RS": "robust_stability", "RP": "robust_performance"}
    label = {"K_mu": "K_mu", "K_mu_mix": "K_mu-mix"}
    rows = [("Gnom gain (5.6)", -28.9, gnom["ours"]["gain"], "g = 9.8 and unrounded k, x0 in the plant model")]
    rows += [(f"{label[name]} {test} peak, {mode}" + (" (9.2.1)" if i == 0 else ""), ref[key],
              peak(name, mode, which[test]), note) for i, (name, mode, test, key, note) in enumerate(peaks)]
    rows += [(f"{label.get(name, name)} crossover rad/s" + (" (7.5.2)" if name == "K_add" else ""),
              ref[f"{name}.crossover_rad_s"], results[name]["crossover_rad_s"], "")
             for name in ("K_add", "K_mu", "K_mu_mix")]
    rows += [
        ("K_mu order (full)", ref["K_mu.order_full"], results["K_mu"]["order"],
         "D-scale fit orders chosen automatically"),
        ("K_mu order (reduced)", ref["K_mu.order_reduced"], results["K_mu_18"]["order"], "truncated to 18 as in 7.5"),
        ("K_mu 1.2 mm order (full)", ref["K_mu_1.2mm.order_full"], results["K_mu_1.2mm"]["order"], ""),
        ("K_mu 1.2 mm order (reduced)", ref["K_mu_1.2mm.order_reduced"], results["K_mu_1.2mm_reduced"]["order"],
         "lowest order keeping the RP peak within 2 %"),
    ]
    return [{"quantity": q, "thesis": t, "ours": o, "note": n} for q, t, o, n in rows]


def _report(summary: dict[str, Any]) -> str:
    lines = [
        "# Hata (1998) reproduction: design and analysis",
        "",
        "Thesis numbers next to ours (mu peaks are upper bounds; ours come with a certified lower bound).",
        "",
        "| quantity | thesis | ours | note |",
        "|---|---|---|---|",
    ]
    for row in summary["comparison"]:
        lines.append(f"| {row['quantity']} | {row['thesis']:.4g} | {row['ours']:.4g} | {row['note']} |")
    lines += [
        "",
        "## Controllers",
        "",
        "| controller | problem | order | RS c | RS m | RP c | RP m | crossover rad/s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, e in summary["controllers"].items():
        a = e["analysis"]
        lines.append(
            f"| {name} | {e['problem']} | {e['order']} | "
            f"{a['complex']['robust_stability']['upper_peak']:.3f} | "
            f"{a['mixed']['robust_stability']['upper_peak']:.3f} | "
            f"{a['complex']['robust_performance']['upper_peak']:.3f} | "
            f"{a['mixed']['robust_performance']['upper_peak']:.3f} | {e['crossover_rad_s']:.0f} |"
        )
    wc = summary["worst_case"]
    lines += [
        "",
        "## Worst-case gain (Fig. 9.1), K_mu, complex structure",
        "",
        "| alpha | upper | lower |",
        "|---|---|---|",
    ]
    lines += [
        f"| {a:.2f} | {u:.4g} | {lo:.4g} |"
        for a, u, lo in zip(wc["alpha"], wc["upper"], wc["lower"], strict=True)
    ]
    lines += [
        "",
        "## Why the numbers differ",
        "",
        "* The thesis's Fig. 4.7 / 6.1 did not survive; our LFT (real deltas on Kx, Ki, 1/M, an additive "
        "complex coil delta, output disturbance with Wperf S) is a reconstruction, so its first H-infinity "
        "step (D = I) is poorly scaled and K_mu1 is not comparable.",
        "* D-scale fits: ours are real-pole lead/lag fits of automatically chosen order (<= 4), not the "
        "Toolbox's autofit; D-K is not convex, so controllers differ even for the same problem.",
        "* The thesis's mixed bounds used option 'u' (lower bound ~0, upper bound loose); ours minimise the "
        "D,G bound and certify it with a mixed lower bound, so K_mu's mixed RS peak is much closer to its "
        "complex peak than 0.192.",
        "* Eq. (7.13) is printed with gain 1.13e-8, which makes the coil uncertainty of the 1.2 mm model "
        "negligible; we use it as printed.",
        "* D,G-K: our G fits (stable G_h, G_N on the jw axis) are approximate and SB10AD struggles with the "
        "augmented plants; the iteration keeps the best controller, which is the D-K warm start when no "
        "step improves the mixed peak.",
        "",
    ]
    lines += _flight_report(summary["flights"])
    if summary.get("chapter5"):
        from maglev_experiments.repro.hata1998.identification import report_lines

        lines += report_lines(summary["chapter5"], Path(summary["report_dir"]))
    return "\n".join(lines)


def _flight_report(flights: dict[str, Any]) -> list[str]:
    """Tables 8.2.1 / 8.2.2: the thesis's K_mu on the rig next to each design on our plant node."""
    if not flights:
        return ["## Flights", "", "Not flown (run without flights).", ""]
    thesis = flights["thesis_K_mu"]
    lines = [
        "## Flights on the ball_hata plant node (Tables 8.2.1 / 8.2.2)",
        "",
        "Lock-step ROS graph at 10 kHz, every topic recorded (bags/). Per set point: steady average, mean",
        "absolute error and standard deviation over the last 0.2 s of a 0.8 s hold; peak displacement",
        "('width') under a 2.85 x weight voltage step towards the magnet (up) and towards gravity (down),",
        "settling time into +-0.05 mm while the step is held. mm and s. Thesis: K_mu on the real rig.",
        "",
        "| controller | set point | average | abs. error | std | width up | width down | settle up | settle down |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def mm(v: Any) -> str:
        return "-" if v is None else f"{v * 1e3:.3g}"

    def s_(v: Any) -> str:
        return "-" if v is None else f"{v:.3f}"

    for gap_mm, ref in thesis.items():
        lines.append(f"| thesis K_mu | {float(gap_mm):.2f} | {ref['average_mm']} | {ref['mean_abs_error_mm']} | "
                     f"{ref['std_mm']} | {ref['width_up_mm']} | {ref['width_down_mm']} | - | - |")
    for name in FLOWN:
        flight = flights.get(name)
        if flight is None:
            continue
        if not flight["success"]:
            lines.append(f"| {name} | - | failed: {flight['message']} | | | | | | |")
            continue
        for row in flight["rows"]:
            lines.append(
                f"| {name} | {row['setpoint_m'] * 1e3:.2f} | {mm(row['average_m'])} | {mm(row['mean_abs_error_m'])} | "
                f"{mm(row['std_m'])} | {mm(row['width_up_m'])} | {mm(row['width_down_m'])} | "
                f"{s_(row['settling_up_s'])} | {s_(row['settling_down_s'])} |")
    lines += [
        "",
        "Why they differ: the simulated rig has no sensor noise and no leakage-flux change with the gap, so",
        "our standard deviations are far below the rig's 0.014-0.018 mm and the rig's set-point errors at",
        "4.10 mm (stronger force than modelled, Sec. 8.2) do not appear. The disturbance is the voltage whose",
        "steady force is 2.85 weights (27.95 V), added ahead of the DAC with the controller unclipped, as in",
        "the thesis's DSP; with the controller clipped at +-50 V itself the downward step leaves 2.4 V of",
        "headroom and drops the ball (tests/maglev_experiments/test_hata_flights.py).",
        "",
    ]
    return lines


def _plain(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj
