"""``report.md`` of the Hasegawa (2006) reproduction, from the summary :func:`.hasegawa2006.run` returns."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from maglev_plant.models.plate_layout import SHIPPED_PAIR_PITCH_M

__all__ = ["report_text"]


def _s(v: float | None, unit: str = "s", digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}f} {unit}"


def _mm(v: float | None) -> str:
    return "-" if v is None else f"{v * 1e3:.3f} mm"


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.0f} %"


def _design_lines(d: Mapping[str, Any]) -> list[str]:
    lines = ["## Designs (0.3 mm plate)", "",
             f"mu-synthesis (eq. 10, Wzm eq. 11, Wza eq. 12, structure f5x5 f5x5): {d['message']} "
             f"(order {d['full_order']} -> {d['order']} by balanced truncation); design {d['design_s']:.1f} s; "
             f"file `{d['controller_file']}`.", "",
             "| D-K iteration | gamma | peak mu | controller order |", "|---|---|---|---|"]
    lines += [f"| {h['iteration']} | {h['gamma']:.4g} | {h['peak_mu']:.4g} | {h['controller_order']} |"
              for h in d["history"]]
    lines += ["", "gamma is the H-infinity norm of the D-scaled loop over every frequency, the peak mu the bound on "
              "the analysis grid (0.1 to 1e5 rad/s): the printed Wza1..4 reach 1 only at their pole, 5e7 rad/s, "
              "so gamma has a floor of about 1 there that no controller changes and the D scales fitted on the "
              "grid extrapolate it; the peak mu is the figure for a loop sampled at 1 kHz (README, the units "
              "of the weights)."]
    lines += ["", "Eq. (14) cover check |P_h - P_0.3| <= |Wza| (ratio <= 1 holds):", "",
              "| h (mm) | max entry ratio | max sigma ratio | worst at (rad/s) | holds |", "|---|---|---|---|---|"]
    lines += [f"| {c['thickness_m'] * 1e3:.3f} | {c['entry_ratio']:.3g} | {c['sigma_ratio']:.3g} | "
              f"{c['worst_freq_rad_s']:.3g} | {c['holds']} |" for c in d["cover_check"]]
    lines += ["", "LQR: the `lqr` law with Q = I, R = I (q_gap = q_velocity = q_current = r = 1, SI) on the "
              "0.3 mm plate in the paper's form (eq. 19, `estimator: difference`): the continuous gain (eq. 20) "
              "on the modal coordinates read from the gaps (Phi_s^-1, eq. 8), their sampled derivative and the "
              "measured currents; no estimator.", ""]
    m = d.get("lqr_std_matching")
    if m:
        pf = m.get("paper_form", {})
        paper_form = (f"In the paper's form no command weight r in [1e-6, 1e6] reaches it (closest: r = "
                      f"{pf['value']:.3g}, {pf['std_lqr_m'] * 1e6:.3g} um; as r grows the law tends to the "
                      "minimum-energy one, as r falls the sampled loop is lost), " if pf and not pf["success"]
                      else "")
        lines += [f"Sec. 6.2, LQR matched to mu's 0.3 mm plate-centre standard deviation under the same sensor "
                  f"noise ({m['std_mu_m'] * 1e6:.3g} um). {paper_form}the `lqr` law with its Kalman estimator "
                  f"reaches it through the estimator's assumed force noise: `{m['knob']}` = {m['value']:.4g} "
                  f"gives {m['std_lqr_m'] * 1e6:.4g} um ({m['message']}). The rows `lqr-matched` fly that LQR.", ""]
    return lines


def _table(summary: Mapping[str, Any]) -> list[str]:
    paper = summary["paper"]
    lines = ["| case | paper settling | ours nominal | ours trials median [q1, q3] | paper success | "
             "ours at 5 mm | ours steady anywhere (median offset) | ours steady gaps (nominal) |",
             "|---|---|---|---|---|---|---|---|"]
    for name, c in summary["cases"].items():
        t, n = c["trials"], c["nominal"]
        q = "-" if t["settling_median_s"] is None else (
            f"{t['settling_median_s']:.3f} s [{t['settling_q1_s']:.3f}, {t['settling_q3_s']:.3f}]")
        gaps = ", ".join(f"{g * 1e3:.3f}" for g in n["final_gap_m"])
        lines.append(f"| {name} | {_s(paper['settling_s'].get(name), digits=1)} | {_s(n['settling_time_s'])} | {q} | "
                     f"{_pct(paper['success_rate'].get(name))} | {_pct(t['success_rate'])} "
                     f"({t['n_success']}/{t['n_trials']}) | {_pct(t.get('steady_rate'))} "
                     f"({_mm(t.get('final_offset_median_m'))}) | {gaps} mm |")
    return lines


def _failures(cases: Mapping[str, Any]) -> str:
    parts = []
    for name, c in cases.items():
        t = c["trials"]
        kinds = ", ".join(f"{k} {v}" for k, v in t["failures"].items() if v) or "none"
        ok, bad = t.get("max_drift_success"), t.get("min_drift_failure")
        drift = "" if bad is None else (f"; successes had |resistance drift| <= {_pct3(ok)}, failures "
                                        f">= {_pct3(bad)}")
        lifted = t.get("n_levitated")
        lift = "" if lifted is None else (f"; {lifted}/{t['n_trials']} lifted to the set point"
                                          + ("" if t.get("levitated_median_s") is None
                                             else f" (median {t['levitated_median_s']:.3f} s after the start)"))
        parts.append(f"{name}: failures {kinds}{drift}{lift}")
    return ("; ".join(parts) + ". Neither law has integral action, so a coil-resistance drift (fixed bias "
            "voltage: the current and the force change with it), where the trials draw one, moves the steady "
            "gaps, by more than the band beyond a drift of a few per cent. The paper's LQR difficulty at "
            "0.18 mm (30 %) is not reproduced by the lift-off itself: the five-mode plate is lifted by both "
            "laws. Where the rig's modes make the difference, see 'Which of the rig's physics matter'.")


def _start_text(o: Mapping[str, Any]) -> str:
    """How the trials start: a lift-off from the supports (sec. 6.3) or at the set point."""
    if o.get("start", "setpoint") == "rest":
        return (f"each a levitation: the plate lies on its supports at {o['rest_gap_m'] * 1e3:.3g} mm "
                f"+- {o['rest_gap_jitter_m'] * 1e3:.3g} mm with the coils off, the law lifts it, the impulse follows")
    return f"starting levitated, initial gap offsets +-{o['offset_m'] * 1e3:.3g} mm"


def _pct3(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.1f} %"


def _decay_text(summary: Mapping[str, Any]) -> str:
    """The decay rate a settling time implies, the paper's next to ours (trial medians)."""
    rate = math.log(1e-3 / summary["options"]["band_m"])  # a 1 mm excursion into the band: e-foldings
    parts = []
    for name, settle in summary["paper"]["settling_s"].items():
        ours = (summary["cases"].get(name) or {}).get("trials", {}).get("settling_median_s")
        if ours:
            parts.append(f"{name}: paper {settle} s, about {rate / settle:.2g} 1/s; ours {ours:.3g} s, about "
                         f"{rate / ours:.3g} 1/s")
    if not parts:
        return ""
    return ("A 1 mm excursion that falls into the band in a settling time t decays at about ln(1 mm / band) / t; "
            "the paper's loops decayed an order of magnitude slower than ours: " + "; ".join(parts) + ".")


def _differ(summary: Mapping[str, Any]) -> list[str]:
    o, cases = summary["options"], summary["cases"]
    other = "design" if o["bias"] == "levitated" else "levitated"
    alt = {k: c[f"nominal_bias_{other}"] for k, c in cases.items() if f"nominal_bias_{other}" in c}
    alt_text = "; ".join(
        f"{k}: {'settles ' + _s(a['settling_time_s']) if a['settling_time_s'] is not None else 'never settles'}"
        f" ({', '.join(a['events']) or 'no contact/drop'}; final gaps "
        f"{', '.join(f'{g * 1e3:.2f}' for g in a['final_gap_m'])} mm)" for k, a in alt.items())
    return [
        "## Where and why they differ", "",
        "* Settling times: ours are the time after the impulse until every sensor gap stays within "
        f"5 mm +- {o['band_m'] * 1e3:.3g} mm. " + _decay_text(summary) + " None of the physics the 5-mode "
        "model leaves out slows them (section 'Which of the rig's physics matter'): the amplifier lag, the "
        "sensor filter, the eddy-current drag and the internal damping move the settling by hundredths of a "
        "second, and the rig's elastic modes, where a law holds them, by tenths; from (2,2) on none of these "
        "laws holds them (an LQR of the paper's form with more gain does: 'More gain'). The Fig. 9/10 traces "
        "did not survive, so the paper's band is unknown.",
        "* Robustness at 0.18 mm: with the controllers re-centred on the levitated plate's equilibrium "
        "(bias = 'levitated': the bias voltages of the plate on the rig, as the toolkit's file laws do) the "
        "linear loops of both controllers stay stable and well damped on the 0.18 mm plate (nominal runs "
        "above; mu RS peak " f"{summary['mu_design']['rs_peak']:.3g}: the 0.18 mm plate is well inside the "
        "covered set). Our trials, case by case: " + _failures(cases),
        f"* Fixed bias (bias = '{other}'): {alt_text}. With the 0.3 mm bias voltages the 40 % lighter plate "
        "is pulled up; neither law has integral action, so it settles away from 5 mm or reaches the magnets "
        "(contact at a 0.5 mm magnet gap, our choice). By the paper's definition (steady state = every gap "
        "5 mm, sec. 6.3) such a run never reaches steady levitation.",
        "* Our choices, not the paper's: magnet and sensor positions (the figure did not survive), the contact "
        f"gap (0.5 mm), the supports the plate lies on before a lift-off ({o.get('rest_gap_m', 0.012) * 1e3:.3g} mm: "
        "the gap sensors' range; on the shipped 12 mm catcher the amplifier cannot lift the 0.3 mm plate), "
        "the +-30 V amplifier and 12-bit DAC, the 16-bit ADC, the voltage-"
        "driven plant with the current loop (k_i = 82.4 V/A) inside the mu controller, the impulse on all "
        "pair voltages (V s over "
        f"{o['pulse_s'] * 1e3:.3g} ms) rather than on the control currents, and the trial randomisation "
        f"(sensor noise {o['noise_std_m'] * 1e6:.3g} um std, {_start_text(o)}, "
        f"one-sample jitter, resistance +-{100 * o['resistance_drift']:.3g} %).",
        "* The LQR rows are Q = I, R = I in SI units as printed (eq. 18), in the paper's form (eq. 19); the "
        "paper also says its LQR's 0.3 mm standard deviation matched mu's (sec. 6.2), which ours does not: the "
        "`lqr-matched` rows are the Kalman-form LQR tuned to match (`tune_lqr_to_match_std`, on the "
        "estimator's force-noise level).",
        "",
    ]


def report_text(summary: Mapping[str, Any]) -> str:
    """Markdown report: designs, impulse sizing, the paper-vs-ours table, the differences."""
    o = summary["options"]
    lines = ["# Hasegawa et al. (2006) reproduction: thin steel plate, mu-synthesis vs LQR", "",
             f"Wall time {summary['wall_s']:.1f} s. Loop {o['rate_hz']:.0f} Hz, {o['duration_s']} s per run, "
             f"impulse at {o['at_s']} s; settling band 5 mm +- {o['band_m'] * 1e3:.3g} mm on every sensor "
             f"gap, held {o['hold_s']} s; bias = '{o['bias']}'.", ""]
    lines += _design_lines(summary["mu_design"])
    figs = summary["figures"]
    lines += [f"Fig. 7 (Wzm): `{figs['fig7']}`; Fig. 8 (Wza): `{figs['fig8']}`.", ""]
    if summary.get("message") != "ok":
        return "\n".join([*lines, f"**Stopped: {summary.get('message')}**", ""])
    imp = summary["impulse"]
    lqr = summary["cases"]["lqr 0.30 mm"]["nominal"]["peak_centre_m"]
    lines += ["## Impulse (sec. 6.3)", "",
              f"Sized by bisection on the 0.3 mm plate with mu for a 1.0 mm plate-centre half amplitude: "
              f"{imp['impulse_v_s']:.5g} V s on every pair voltage over {imp['pulse_s'] * 1e3:.3g} ms at "
              f"{imp['at_s']} s (peak {_mm(imp['peak_m'])}; {imp['message']}). The same impulse is used for "
              f"every case; with it the LQR's 0.3 mm centre peak is {_mm(lqr)}.", "",
              "## Paper vs ours", "",
              f"Trials: {o['trials']} per case, seed {o['seed']}, sensor noise {o['noise_std_m'] * 1e6:.3g} um "
              f"std (eddy-current sensors, < 1 % error over 5 mm, sec. 2), {_start_text(o)}, "
              f"impulse jitter < 1 sample, coil resistance "
              f"+-{100 * o['resistance_drift']:.3g} %. 'At 5 mm' = no contact or drop and every gap inside the band "
              "around 5 mm for good (the paper's steady state, sec. 6.3; settling statistics over these); "
              "'steady anywhere' = no contact or drop and every gap inside the band around its own final "
              "value (steady levitation wherever it hangs; the median |final gap - 5 mm| in brackets).", ""]
    lines += _table(summary)
    lines += ["", f"Figs. 9 / 10: `{figs.get('fig9')}`, `{figs.get('fig10')}`; CSV per case: "
              + ", ".join(f"`{c['trials']['csv']}`" for c in summary["cases"].values()), ""]
    lines += _recorded(summary.get("recorded") or {})
    lines += _mu_units(summary.get("mu_units") or [])
    lines += _pair_pitch(summary.get("pair_pitch") or [])
    lines += _rig_modes(summary.get("rig_modes") or {})
    lines += _single_modes(summary.get("single_modes") or {})
    lines += _lqr_gain(summary.get("lqr_gain") or [])
    lines += _effects(summary.get("effects") or {})
    lines += _differ(summary)
    return "\n".join(lines)


def _mu_units(rows: list[Mapping[str, Any]]) -> list[str]:
    """The D-K peak against the unit eq. (10)-(12)'s weights act in (``mu_units``)."""
    if not rows:
        return []
    lines = ["## Units of the weights (eq. 10-12)", "",
             "The measurement input w of eq. (10) enters the modal measurement unweighted and Wzm weighs the "
             "modal error as printed, so the unit the DSP read the modal coordinates in decides how active the "
             "weights are; the paper does not give it. 4 D-K iterations at each unit (the report's own design "
             "uses mm: a 0-10 V over 0-10 mm gap sensor); transients (lift-off, then the impulse sized for "
             "1 mm) for the unit whose peak is nearest 1.", "",
             "| unit | output_scale | final peak mu | gamma | reduced RP peak | settling 0.30 / 0.18 mm |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        settle = r["settling_s"]
        text = " / ".join("never" if v is None else f"{v:.3g} s" for v in settle.values()) if settle else ""
        rp = "" if r["rp_peak"] is None else f"{r['rp_peak']:.3g}"
        lines.append(f"| {r['unit']} | {r['output_scale']:g} | {r['peak_mu']:.3g} | {r['gamma']:.3g} | {rp} | {text} |")
    return [*lines, ""]


def _pair_pitch(rows: list[Mapping[str, Any]]) -> list[str]:
    """Whether any law can hold the rig plate, against the pair pitch (``pair_pitch``)."""
    if not rows:
        return []
    lines = ["## The pair pitch: can any law hold the rig plate?", "",
             "A pair's one current and its one sensor between the two magnets neither see nor resist the plate "
             "rotating under the pair, and the magnets pull on that rotation (about 2 F d^2 / g per pair, d half "
             "the pitch). Where they win, the plant from the 5 pair voltages to the 5 gaps of the 21-mode rig "
             "plate has a right-half-plane zero, and every stabilising law's sensitivity peak is at least the "
             "pole-zero bound (Skogestad & Postlethwaite ch. 6, one zero and one pole, output directions "
             "included; the largest over the pairs). The paper gives no positions; the shipped layout has a "
             f"{SHIPPED_PAIR_PITCH_M * 1e3:.0f} mm pitch (earlier releases 100 mm). Figure: `pair_pitch.png`.", "",
             "| pitch | plate | RHP poles (rad/s) | RHP zeros (rad/s) | bound on peak S |", "|---|---|---|---|---|"]
    for r in rows:
        poles = ", ".join(f"{p:.1f}" for p in r["rhp_poles_rad_s"])
        zeros = ", ".join(f"{z:.2f}" for z in r["rhp_zeros_rad_s"]) or "none"
        lines.append(f"| {r['pitch_m'] * 1e3:.0f} mm | {r['thickness_m'] * 1e3:.2f} mm | {poles} | {zeros} | "
                     f"{r['sensitivity_bound']:.3g} |")
    return [*lines, ""]


def _rig_modes(study: Mapping[str, Any]) -> list[str]:
    """The modes the 5-mode design leaves out (``rig_modes``): net stiffness and the laws' loops."""
    if not study:
        return []
    lines = ["## The modes the design leaves out", "",
             f"The plate of `{study['parameter_set']}` with its modes added one at a time (the design's 5 "
             "first). Net stiffness = the plate's bending stiffness minus the magnets' negative stiffness "
             "(-dF/dg = 2F/g per magnet) on that mode, 1/s^2, mass-normalised: negative, the mode diverges "
             "unless a loop holds it. 'loop' = the 5-mode law re-centred on this plant, sampled; its least "
             "stable pole (real part, rad/s).", ""]
    for plate, rows in study["plates"].items():
        laws = sorted(rows[0]["stable"]) if rows else []
        lines += [f"**{plate}**", "",
                  "| modes | added | f (Hz) | plate stiffness | net stiffness | "
                  + " | ".join(f"{law} loop" for law in laws) + " |",
                  "|---|---|---|---|---|" + "---|" * len(laws)]
        for r in rows:
            pole = r["worst_pole_real_rad_s"]
            loops = " | ".join(f"{'stable' if r['stable'][law] else 'UNSTABLE'} ({pole[law]:+.3g})" for law in laws)
            lines.append(f"| {r['n_modes']} | ({r['mode'][0]},{r['mode'][1]}) | {r['frequency_hz']:.2f} | "
                         f"{r['plate_stiffness_s2']:.0f} | {r['net_stiffness_s2']:.0f} | {loops} |")
        lines.append("")
    return lines


def _single_modes(plates: Mapping[str, Any]) -> list[str]:
    """Each left-out mode alone (``single_modes``): eq. (14)'s cover of it, the unstable poles, the loops."""
    if not plates:
        return []
    lines = ["### Each left-out mode alone", "",
             "The design's 5 modes plus one. Cover = max over frequency of sigma((P_M - P) Wza^-1), eq. (14)'s "
             "condition for that mode (P: the design plant with the current loop, in the design's units); "
             "shift = the largest move of the design plant's unstable poles (rad/s). A cover below 1 certifies "
             "the mu loop (robust-stability peak below 1) only for a stable P_M - P, i.e. unchanged unstable "
             "poles; a mode that moves them is not certified by it, and the loops say which ones a law holds "
             "all the same.", ""]
    for plate, rows in plates.items():
        laws = sorted(rows[0]["stable"]) if rows else []
        lost = {law: [f"({r['mode'][0]},{r['mode'][1]})" for r in rows if not r["stable"][law]] for law in laws}
        covered_lost = [f"({r['mode'][0]},{r['mode'][1]})" for r in rows
                        if r["cover_ratio"] < 1 and not all(r["stable"].values())]
        lines += [f"**{plate}**", "", "| added | f (Hz) | shift (rad/s) | cover | " +
                  " | ".join(f"{law} loop" for law in laws) + " |", "|---|---|---|---|" + "---|" * len(laws)]
        lines += [f"| ({r['mode'][0]},{r['mode'][1]}) | {r['frequency_hz']:.2f} | {r['pole_shift_rad_s']:.3g} | "
                  f"{r['cover_ratio']:.3g} | " + " | ".join("stable" if r["stable"][law] else "UNSTABLE"
                                                            for law in laws) + " |" for r in rows]
        moved = sum(r["pole_shift_rad_s"] > 1e-6 for r in rows)
        lines += ["", f"{moved} of the {len(rows)} modes move the unstable poles. Lost: "
                  + "; ".join(f"{law} {', '.join(m) or 'none'}" for law, m in lost.items())
                  + f". Covered (ratio < 1) and still lost by some law: {', '.join(covered_lost) or 'none'}.", ""]
    return lines


def _lqr_gain(rows: list[Mapping[str, Any]]) -> list[str]:
    """The paper-form LQR with smaller command weights r on the whole rig plate (``lqr_gain``)."""
    if not rows:
        return []
    plates = list(rows[0]["stable"])
    holds = [f"{r['r']:.0e}" for r in rows if all(r["stable"].values())]
    lines = ["### More gain", "",
             "The LQR in the paper's form (Q = I, eq. 19) with a smaller command weight r, designed on the "
             "0.3 mm 5-mode plate as before, flown (linear, sampled) on the whole rig plate: least stable "
             "pole, rad/s.", "",
             "| r | " + " | ".join(plates) + " |", "|---|" + "---|" * len(plates)]
    lines += [f"| {r['r']:.0e} | " + " | ".join(
        f"{'holds' if r['stable'][p] else 'loses it'} ({r['worst_pole_rad_s'][p]:+.3g})" for p in plates) + " |"
        for r in rows]
    lines += ["", "Holds both plates: " + (f"r = {', '.join(holds)}" if holds else "no r") + ". A 5-mode law of "
              "the paper's structure can hold every mode of the rig, at a gain the printed weights do not "
              "ask for, and only just (its slowest poles are the plate's lightly held elastic modes).", ""]
    return lines


def _effects(effects: Mapping[str, Any]) -> list[str]:
    """Each effect the paper's model leaves out, alone, then the rig (``effects``)."""
    rows = effects.get("rows") or []
    if not rows:
        return []
    names = list(dict.fromkeys(r["effect"] for r in rows))
    cases = list(dict.fromkeys(r["case"] for r in rows))
    cell = {(r["effect"], r["case"]): r for r in rows}

    def text(r: Mapping[str, Any]) -> str:
        settle = "-" if r["settling_median_s"] is None else f"{r['settling_median_s']:.3f} s"
        return f"{100 * r['success_rate']:.0f} % / {settle}"

    base = names[0]
    moved = [n for n in names[1:] if any(
        abs(cell[(n, c)]["success_rate"] - cell[(base, c)]["success_rate"]) >= 0.25 for c in cases)]
    lines = ["## Which of the rig's physics matter", "",
             f"Every case's trials ({effects['trials']} a case, the same lift-off, impulse, randomisation and "
             "seed as above) on the paper's 5-mode plate, with one effect of `hasegawa2006_rig` switched on "
             "(or the internal damping off), then on the rig with all of them. The laws are the same 0.3 mm "
             "designs throughout. Cell: success rate / median settling after the impulse. Figure: "
             "`effects.png`.", "",
             "| plant | " + " | ".join(cases) + " |", "|---|" + "---|" * len(cases)]
    lines += [f"| {n} | " + " | ".join(text(cell[(n, c)]) for c in cases) + " |" for n in names]
    def lost(n: str) -> str:
        cases_lost = [c for c in cases if cell[(base, c)]["success_rate"] - cell[(n, c)]["success_rate"] >= 0.25]
        return f"{n} ({', '.join(cases_lost) or 'none lost'})"

    lines += ["", "Effects that move some case's success rate by 25 points or more, with the cases they cost: "
              + ("; ".join(lost(n) for n in moved) if moved else "none") + ".", ""]
    return lines


def _recorded(recorded: Mapping[str, Any]) -> list[str]:
    """The impulse experiments recorded through the ROS graph (``hasegawa_bags``)."""
    if not recorded:
        return []
    lines = ["## Recorded through the ROS graph", "",
             "Plate plant node + controller node in lock-step with the experiment and recorder nodes, the "
             "impulse protocol on all pair voltages, every topic in an MCAP bag; the recorded gaps against "
             "the ROS-free run of the same cores.", "",
             "| case | bag | samples | lost | max |gap difference| vs ROS-free | centre peak |",
             "|---|---|---|---|---|---|"]
    for name, r in recorded.items():
        if not r["success"]:
            lines.append(f"| {name} | `{r['bag']}` | failed: {r['message']} | | | |")
            continue
        lines.append(f"| {name} | `{r['bag']}` | {r['recorded_gap_samples']} | {r['messages_lost']} | "
                     f"{r['max_gap_difference_vs_ros_free_m']:.3g} m | {_mm(r['peak_centre_m'])} |")
    return [*lines, ""]
