"""``maglev repro hasegawa2006``: Hasegawa et al. (2006) sec. 6 on the toolkit's ``plate_hasegawa`` model.

:func:`run` designs the mu controller (eq. 10, Wzm 11, Wza 12, 4 D-K iterations; controller file under
``controllers/``) and the LQR (Q = I, R = I, eq. 19's form) on the 0.3 mm plate, checks the additive cover (14), plots
the weights (Figs. 7, 8), sizes the impulse on all pair voltages for a 1.0 mm plate-centre half amplitude
(sec. 6.3) on the 0.3 mm plate with mu, and runs both controllers on the 0.3 and 0.18 mm plates: one
nominal transient each (Figs. 9, 10) and ``trials`` randomised trials each (success rate, settling time;
CSV per case). Then the studies of the rig the paper's model leaves out: its modes one at a time and
alone (:mod:`.rig_modes`), the paper-form LQR with more gain, the pair pitch (:mod:`.holding`), the units
of the weights (:mod:`.units`) and the effects table (:mod:`.effects`). ``report.md`` puts the paper's
numbers next to ours; ``report.json`` holds the summary.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.progress import iteration_bar
from maglev_experiments.repro.hasegawa2006 import cases as hc
from maglev_experiments.repro.hasegawa2006 import problem as hz
from maglev_experiments.repro.hasegawa2006 import study
from maglev_experiments.repro.hasegawa2006.effects import case_spec, effect_study
from maglev_experiments.repro.hasegawa2006.plots import plot_effects, plot_pair_pitch, plot_transients, plot_weights
from maglev_experiments.repro.hasegawa2006.report_text import report_text
from maglev_experiments.simulation.runner import design
from maglev_experiments.simulation.trials import ImpulseSpec, ProgressBar, Randomisation, get_scheduler, run_trials
from maglev_plant.models.plate_layout import SHIPPED_PAIR_PITCH_M

__all__ = ["PAPER", "run"]

#: Sec. 6.3: settling times read from Figs. 9, 10 (s) and the share of trials reaching steady levitation.
PAPER = {
    "settling_s": {"mu 0.30 mm": 1.4, "lqr 0.30 mm": 1.6, "mu 0.18 mm": 1.6, "lqr 0.18 mm": 4.7},
    "success_rate": {"mu 0.18 mm": 1.0, "lqr 0.18 mm": 0.3},
}
THICKNESSES_M = (hc.DESIGN_THICKNESS_M, hc.TEST_THICKNESS_M)
#: Where the plate lies before a trial's lift-off (the supports: the plant's catcher), m. The paper does
#: not say; 10 mm is the end of the gap sensors' range (a rig's sensors see the plate it is to lift),
#: and the shipped catcher at 12 mm is out of reach: there the +-30 V amplifier cannot lift the 0.3 mm
#: plate (the LQR's lift-off trials all end on the supports), which the paper levitated.
REST_GAP_M = 10e-3


def _case(law: str, thickness_m: float) -> str:
    return f"{law} {thickness_m * 1e3:.2f} mm"


def _designs(out: Path, dk_iterations: int, rate_hz: float) -> tuple[dict[str, Any], dict[str, Any]]:
    path = out / "controllers" / "plate_mu.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    with iteration_bar("D-K plate mu") as callback:
        mu = hz.design_plate_mu(path, max_iter=dk_iterations, rate_hz=rate_hz, callback=callback)
    info: dict[str, Any] = {
        "success": mu.success, "message": mu.message, "full_order": mu.full_order, "order": mu.order,
        "rs_peak": mu.rs_peak, "rp_peak": mu.rp_peak, "design_s": time.perf_counter() - started,
        "history": [{"iteration": h.iteration, "peak_mu": h.peak_mu, "gamma": h.gamma,
                     "controller_order": h.controller_order} for h in mu.history],
        "controller_file": None if mu.path is None else str(mu.path),
        "cover_check": [{"thickness_m": c.thickness_m, "entry_ratio": c.entry_ratio, "sigma_ratio": c.sigma_ratio,
                         "worst_freq_rad_s": c.worst_freq_rad_s, "holds": c.holds}
                        for c in hz.uncertainty_check()],
    }
    nominal = hc.plate(hc.DESIGN_THICKNESS_M)
    controllers = {"lqr": design(nominal, "lqr", rate_hz, hc.LQR_SETTINGS)}
    info["law_settings"] = {"mu": {"controller_file": info["controller_file"]}, "lqr": dict(hc.LQR_SETTINGS)}
    if mu.success and mu.path is not None:
        controllers["mu"] = design(nominal, "mu", rate_hz, {"controller_file": str(mu.path)})
        # sec. 6.2: an LQR whose 0.3 mm centre std equals mu's. The paper's form (eq. 19) has r as its knob,
        # but no r reaches mu's std (measured here, kept in the report); the Kalman form's estimator does.
        lin = nominal.linearize()
        paper_form = study.tune_lqr_to_match_std(lin, controllers["mu"], knob="r",
                                                 bounds=(1e-6, 1e6), rate_hz=rate_hz, base_settings=hc.LQR_SETTINGS)
        kalman = {**hc.LQR_SETTINGS, "estimator": "kalman"}
        tuning = study.tune_lqr_to_match_std(lin, controllers["mu"], knob="force_noise_n",
                                             bounds=(1e-4, 1e4), rate_hz=rate_hz, base_settings=kalman)
        info["lqr_std_matching"] = {"success": tuning.success, "message": tuning.message, "knob": tuning.knob,
                                    "value": tuning.value, "std_lqr_m": tuning.std_lqr_m,
                                    "std_mu_m": tuning.std_target_m, "estimator": "kalman",
                                    "paper_form": {"success": paper_form.success, "message": paper_form.message,
                                                   "knob": paper_form.knob, "value": paper_form.value,
                                                   "std_lqr_m": paper_form.std_lqr_m}}
        if tuning.success:
            matched = {**kalman, tuning.knob: tuning.value}
            controllers["lqr-matched"] = design(nominal, "lqr", rate_hz, matched)
            info["law_settings"]["lqr-matched"] = matched
    return info, controllers


def _weights(out: Path) -> dict[str, str]:
    return {
        "fig7": str(plot_weights(out / "fig7_wzm.png", [hz.wzm()[0], hz.wzm()[4]], ["Wzm1..4", "Wzm5"],
                                 "Fig. 7: performance weights Wzm (eq. 11)")),
        "fig8": str(plot_weights(out / "fig8_wza.png", [hz.wza()[0], hz.wza()[4]], ["Wza1..4", "Wza5"],
                                 "Fig. 8: additive-uncertainty weights Wza (eq. 12)")),
    }


def _transient_dict(tr: hc.Transient) -> dict[str, Any]:
    return {"settling_time_s": tr.settling_time_s, "peak_centre_m": tr.peak_centre_m,
            "final_gap_m": tr.final_gap_m.tolist(), "events": [f"{k}:{e}" for k, e in tr.events[:4]]}


def run(out_dir: str | Path, *, trials: int = 20, scheduler: Any = "local", workers: int | None = None,
        seed: int = 0, band_m: float = 1e-4, duration_s: float = 10.0, rate_hz: float = 1000.0,
        at_s: float = 3.0, pulse_s: float = 0.005, hold_s: float = 0.5, dk_iterations: int = 4,
        noise_std_m: float = 5e-6, start: str = "rest", rest_gap_m: float = REST_GAP_M,
        rest_gap_jitter_m: float = 0.2e-3,
        offset_m: float = 0.0, resistance_drift: float = 0.0, effect_trials: int = 4,
        bias: hc.Bias = "levitated", progress: bool = True, record: bool = True) -> dict[str, Any]:
    """Run the reproduction into ``out_dir``; returns the JSON-able summary (numbers and file paths).

    Parameters
    ----------
    trials : int
        Randomised trials per case (4 cases: mu / LQR on the 0.3 / 0.18 mm plate).
    scheduler : {"local", "serial"}, str or distributed.Client
        Where the trials run (a string with ``:`` is a Dask scheduler address); ``workers`` local processes.
    band_m : float
        Settling band around the 5 mm gap (every sensor gap), m. Default 0.1 mm: 10 % of the 1 mm
        impulse half amplitude, 2 % of the gap, 20 x the sensor noise.
    duration_s, rate_hz, at_s, pulse_s, hold_s : float
        Run length (s), loop rate (Hz), impulse start (s: after the lift-off, 3 s: the paper's Figs. 9-10
        show 1 s of steady levitation before it), pulse length (s), final stay in band (s).
    dk_iterations : int
        D-K iterations of the mu design (paper: 4).
    start : {"rest", "setpoint"}
        Sec. 6.3: a trial is a levitation (``"rest"``: the plate lies on its supports, the model's
        ``drop_gap_m``, coils off, and the law lifts it before the impulse); ``"setpoint"``: trials
        start levitated, ``offset_m`` off the set point (the trials of earlier versions).
    rest_gap_m : float
        Gap of the plate lying on its supports (the plant's catcher, ``drop_gap_m``), m; default
        :data:`REST_GAP_M`.
    noise_std_m, rest_gap_jitter_m, offset_m, resistance_drift : float
        Trial randomisation: gap noise std (m; 5 um, about 16 ADC counts: an eddy-current sensor's noise
        at 1 kHz), the supports' gap +-rest_gap_jitter_m (m; 0.2 mm: how a 0.18-0.3 mm sheet set down by
        hand lies on its supports), initial gap offsets +-offset_m (m, set-point starts), coil-resistance
        drift (+- fraction; 0: +-5 % is a +-13 K coil temperature, a cold against a hot rig rather than one
        run against the next, and the paper reports none); the impulse start jitters within one sample.
    effect_trials : int
        Trials per case on each row of the effects table (:mod:`.effects`: each physical effect the
        paper's model leaves out, alone, then the rig with all of them); same randomisation and seed.
    bias : {"levitated", "design"}
        Operating point of the 0.3 mm controllers on the 0.18 mm plate (:mod:`.hasegawa_cases`).
    record : bool
        Also run the impulse experiments through the ROS graph, recorded to bags under ``bags/``
        (:mod:`.hasegawa_bags`), and check them against the ROS-free runs.
    """
    for name, count in (("trials", trials), ("effect_trials", effect_trials)):
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ValueError(f"{name}: must be a whole number >= 1, not {count!r}")
    if not (np.isfinite(band_m) and band_m > 0):
        raise ValueError(f"band_m: must be positive, not {band_m!r}")
    if start not in ("rest", "setpoint"):
        raise ValueError(f"start: must be 'rest' or 'setpoint', not {start!r}")
    if start == "rest" and offset_m:
        raise ValueError("offset_m: a lift-off starts on the supports; offsets apply to start='setpoint'")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    summary: dict[str, Any] = {"paper": PAPER, "options": {
        "trials": trials, "scheduler": str(scheduler), "workers": workers, "seed": seed, "band_m": band_m,
        "duration_s": duration_s, "rate_hz": rate_hz, "at_s": at_s, "pulse_s": pulse_s, "hold_s": hold_s,
        "dk_iterations": dk_iterations, "noise_std_m": noise_std_m, "offset_m": offset_m,
        "resistance_drift": resistance_drift, "bias": bias, "start": start, "rest_gap_jitter_m": rest_gap_jitter_m,
        "rest_gap_m": rest_gap_m, "effect_trials": effect_trials}}
    summary["mu_design"], controllers = _designs(out, dk_iterations, rate_hz)
    summary["figures"] = _weights(out)
    if "mu" not in controllers:
        summary["message"] = f"mu design failed: {summary['mu_design']['message']}"
        return _finish(out, summary, started)
    sizing = hc.size_impulse(hc.plate(hc.DESIGN_THICKNESS_M), controllers["mu"], pulse_s=pulse_s, at_s=at_s,
                             window_s=min(1.0, duration_s - at_s), rate_hz=rate_hz)
    summary["impulse"] = {"success": sizing.success, "message": sizing.message, "impulse_v_s": sizing.impulse_v_s,
                          "peak_m": sizing.peak_m, "pulse_s": pulse_s, "at_s": at_s}
    kw: dict[str, Any] = {"impulse_v_s": sizing.impulse_v_s, "pulse_s": pulse_s, "at_s": at_s, "duration_s": duration_s,
          "rate_hz": rate_hz, "band_m": band_m, "hold_s": hold_s, "start": start}
    cases: dict[str, Any] = {}
    other: hc.Bias = "design" if bias == "levitated" else "levitated"
    for h in THICKNESSES_M:
        model = hc.plate(h, rest_gap_m)
        runs = {law: hc.transient(model, hc.recentre(controllers[law], model, bias), **kw)
                for law in ("mu", "lqr", "lqr-matched") if law in controllers}
        fig = "fig9" if h == hc.DESIGN_THICKNESS_M else "fig10"
        summary["figures"][fig] = str(plot_transients(
            out / f"{fig}_h{h * 1e3:.2f}mm.png", {"mu-synthesis": runs["mu"], "LQR (Q = I, R = I)": runs["lqr"]},
            f"{'Fig. 9' if fig == 'fig9' else 'Fig. 10'}: h = {h * 1e3:.2f} mm, "
            f"{f'lift-off from {rest_gap_m * 1e3:.3g} mm at 0 s, ' if start == 'rest' else ''}impulse "
            f"{sizing.impulse_v_s:.4g} V s at {at_s} s", band_m=band_m))
        for law, tr in runs.items():
            cases[_case(law, h)] = {"law": law, "thickness_m": h, "nominal": _transient_dict(tr)}
            if h != hc.DESIGN_THICKNESS_M:
                alt = hc.transient(model, hc.recentre(controllers[law], model, other), **kw)
                cases[_case(law, h)][f"nominal_bias_{other}"] = _transient_dict(alt)
    randomisation = Randomisation(sensor_noise_std_m=noise_std_m, initial_gap_offset_m=offset_m,
                                  impulse_jitter_samples=1.0, resistance_drift=resistance_drift,
                                  resistance_field="resistance_ohm" if resistance_drift > 0 else None,
                                  rest_gap_jitter_m=rest_gap_jitter_m if start == "rest" else 0.0)
    spec_options: dict[str, Any] = {
        "impulse": ImpulseSpec(sizing.impulse_v_s, pulse_s=pulse_s, at_s=at_s, target="actuators"),
        "randomisation": randomisation, "rest_gap_m": rest_gap_m, "rate_hz": rate_hz, "duration_s": duration_s,
        "band_m": band_m, "hold_s": hold_s, "bias": bias, "seed": seed, "start": start,
        "controller_file": summary["mu_design"]["controller_file"]}
    law_settings = summary["mu_design"]["law_settings"]
    quiet = None if progress else (lambda *a: None)
    with get_scheduler(scheduler, workers) as pool:  # one pool for every case and effect: start-up paid once
        for case in cases.values():
            law, h = case["law"], case["thickness_m"]
            spec = case_spec(law, h, law_settings=law_settings[law], **spec_options)
            bar = quiet or ProgressBar(f"trials {law} {h * 1e3:.2f} mm")
            ts = run_trials(spec, trials, scheduler=pool, progress=bar)
            csv = ts.write_csv(out / f"trials_{law}_h{h * 1e3:.2f}mm.csv")
            drift = {ok: [abs(r.conditions.resistance_scale - 1.0) for r in ts.results if r.success is ok]
                     for ok in (True, False)}
            case["trials"] = {
                **ts.summary.to_dict(), "csv": str(csv), "wall_s": ts.wall_s, "scheduler": ts.scheduler,
                "final_rms_median_m": float(np.median([r.final_rms_m for r in ts.results])),
                "messages": sorted({r.message.split(" at ")[0] for r in ts.results if not r.success}),
                "max_drift_success": max(drift[True], default=None),
                "min_drift_failure": min(drift[False], default=None)}
        summary["cases"] = cases
        case_laws = {name: (c["law"], c["thickness_m"], law_settings[c["law"]]) for name, c in cases.items()}
        summary["effects"] = _effects(case_laws, effect_trials, pool, quiet or ProgressBar("effects table"),
                                      spec_options)
    summary["figures"]["effects"] = str(plot_effects(out / "effects.png", summary["effects"]))
    summary["rig_modes"] = _rig_modes(controllers)
    summary["single_modes"] = _single_modes(controllers)
    summary["lqr_gain"] = _lqr_gain()
    summary["pair_pitch"] = _pair_pitch()
    summary["figures"]["pair_pitch"] = str(plot_pair_pitch(out / "pair_pitch.png", summary["pair_pitch"],
                                                           SHIPPED_PAIR_PITCH_M))
    summary["mu_units"] = _mu_units(out, rate_hz=rate_hz, at_s=at_s, duration_s=duration_s, band_m=band_m,
                                    hold_s=hold_s, rest_gap_m=rest_gap_m)
    if record:
        from maglev_experiments.repro.hasegawa2006.bags import record_all

        summary["recorded"] = record_all(out, spec_options["controller_file"], sizing.impulse_v_s, pulse_s, at_s,
                                         duration_s, rate_hz)
    summary["message"] = "ok"
    return _finish(out, summary, started)


def _effects(cases: dict[str, Any], trials: int, pool: Any, progress: Any,
             spec_options: dict[str, Any]) -> dict[str, Any]:
    """The effects table (:mod:`effects`): every case's trials on each effect alone and on the rig."""
    rows = effect_study(cases, trials, scheduler=pool, progress=progress, **spec_options)
    return {"trials": trials, "rows": [
        {"effect": r.effect, "case": r.case, "success_rate": r.summary["success_rate"],
         "settling_median_s": r.summary["settling_median_s"], "failures": r.summary["failures"],
         "n_trials": r.summary["n_trials"], "wall_s": r.wall_s} for r in rows]}


def _rig_modes(controllers: dict[str, Any]) -> dict[str, Any]:
    """The unmodelled-modes study (:mod:`rig_modes`) of both plates with every law of the report."""
    from maglev_experiments.repro.hasegawa2006.rig_modes import RIG_SET, mode_study

    out: dict[str, Any] = {"parameter_set": RIG_SET, "plates": {}}
    for h in THICKNESSES_M:
        out["plates"][f"{h * 1e3:.2f} mm"] = [
            {"n_modes": r.n_modes, "mode": list(r.mode), "frequency_hz": r.frequency_hz,
             "plate_stiffness_s2": r.plate_stiffness_s2, "net_stiffness_s2": r.net_stiffness_s2,
             "stable": r.stable, "worst_pole_real_rad_s": {k: v.real for k, v in r.worst_pole_rad_s.items()}}
            for r in mode_study(controllers, thickness_m=h)]
    return out


def _single_modes(controllers: dict[str, Any]) -> dict[str, Any]:
    """Each left-out mode alone on the design's five (:func:`rig_modes.single_mode_study`), both plates."""
    from maglev_experiments.repro.hasegawa2006.rig_modes import single_mode_study

    return {f"{h * 1e3:.2f} mm": [
        {"mode": list(r.mode), "frequency_hz": r.frequency_hz, "rhp_poles_rad_s": list(r.rhp_poles_rad_s),
         "pole_shift_rad_s": r.pole_shift_rad_s, "cover_ratio": r.cover_ratio, "stable": r.stable}
        for r in single_mode_study(controllers, thickness_m=h)] for h in THICKNESSES_M}


def _lqr_gain() -> list[dict[str, Any]]:
    """The paper-form LQR with more gain (smaller r) on the whole rig plate (:func:`rig_modes.lqr_gain_study`)."""
    from maglev_experiments.repro.hasegawa2006.rig_modes import lqr_gain_study

    return [{"r": row.r, "stable": {f"{h * 1e3:.2f} mm": v for h, v in row.stable.items()},
             "worst_pole_rad_s": {f"{h * 1e3:.2f} mm": v for h, v in row.worst_pole_rad_s.items()}}
            for row in lqr_gain_study(hc.LQR_SETTINGS)]


def _pair_pitch() -> list[dict[str, Any]]:
    """The rig plate's right-half-plane zeros against the pair pitch (:mod:`holding`)."""
    from maglev_experiments.repro.hasegawa2006.holding import pitch_study

    return [{"pitch_m": r.pitch_m, "thickness_m": r.thickness_m, "rhp_poles_rad_s": list(r.rhp_poles_rad_s),
             "rhp_zeros_rad_s": list(r.rhp_zeros_rad_s), "sensitivity_bound": r.sensitivity_bound,
             "minimum_phase": r.minimum_phase} for r in pitch_study()]


def _mu_units(out: Path, **kw: Any) -> list[dict[str, Any]]:
    """The D-K peak against the unit the weights act in (:mod:`units`)."""
    from maglev_experiments.repro.hasegawa2006.units import units_study

    return [{"output_scale": r.output_scale, "unit": r.unit, "peak_mu": r.peak_mu, "gamma": r.gamma,
             "success": r.success, "rp_peak": r.rp_peak, "settling_s": r.settling_s}
            for r in units_study(out / "controllers", **kw)]


def _finish(out: Path, summary: dict[str, Any], started: float) -> dict[str, Any]:
    summary["wall_s"] = time.perf_counter() - started
    summary["report"] = str(out / "report.md")
    summary["json"] = str(out / "report.json")
    (out / "report.md").write_text(report_text(summary), encoding="utf-8")
    (out / "report.json").write_text(json.dumps(summary, indent=2, default=float), encoding="utf-8")
    return summary
