"""In which units do eq. (10)-(12)'s weights act? The D-K peak against the measurement's unit (issue 13, item 3).

Eq. (10) adds the measurement input ``w`` to the modal measurement unweighted, and ``Wzm`` (11)
weighs the modal error as printed: both act on the modal coordinates in whatever unit the rig's
DSP read them. The paper does not say which. ``PlateMuOptions.output_scale`` is that unit
(1: m sqrt(kg), about the gap in m; 1e3: mm; 1e2: cm), and it is not a conditioning detail: a
unit ten times smaller is a measurement input ten times smaller, and the D-K peak moves with it.
:func:`units_study` runs the paper's 4 D-K iterations at each unit and, for the unit whose peak is
nearest 1 (a design whose weights are active, as a performance-tuned design's are), the impulse
transients on both plates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from maglev_experiments.repro.hasegawa2006 import cases as hc
from maglev_experiments.repro.hasegawa2006 import problem as hz

__all__ = ["UNIT_NAMES", "UnitRow", "units_study"]

#: The unit each ``output_scale`` puts the modal coordinates in (m sqrt(kg) scaled; about the gap's unit).
UNIT_NAMES = {1.0: "m", 10.0: "dm", 100.0: "cm", 1000.0: "mm", 10000.0: "0.1 mm"}


@dataclass(frozen=True)
class UnitRow:
    """One unit: its ``output_scale``, the D-K history's final peak mu and gamma, the reduced design's
    RS / RP peaks (None if it failed) and, for the chosen unit, the settling after the impulse per
    plate (s; None: did not settle)."""

    output_scale: float
    unit: str
    peak_mu: float
    gamma: float
    success: bool
    rp_peak: float | None
    settling_s: dict[str, float | None]


def units_study(out_dir: str | Path, scales: Sequence[float] = tuple(UNIT_NAMES), *, rate_hz: float = 1000.0,
                at_s: float = 3.0, duration_s: float = 10.0, band_m: float = 1e-4, hold_s: float = 0.2,
                rest_gap_m: float = 10e-3) -> list[UnitRow]:
    """The D-K peak at each unit of ``scales``; transients (lift-off from ``rest_gap_m``, the impulse
    sized for 1 mm at ``at_s``) for the unit whose final peak mu is nearest 1. Controller files go to
    ``out_dir``."""
    from maglev_control.robust.dk import DKOptions, SynthesisResult, dk_iteration
    from maglev_experiments.simulation.runner import design

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    peaks: list[tuple[float, float, float]] = []
    results: dict[float, SynthesisResult] = {}
    for scale in scales:
        if not scale > 0:
            raise ValueError(f"scales: each must be positive, not {scale!r}")
        res = results[float(scale)] = dk_iteration(
            hz.hasegawa_problem(hz.PlateMuOptions(output_scale=float(scale))), DKOptions(max_iter=4, patience=4))
        last = res.history[-1] if res.history else None
        peaks.append((float(scale), float("inf") if last is None else last.peak_mu,
                      float("inf") if last is None else last.gamma))
    chosen = min(peaks, key=lambda p: abs(p[1] - 1.0))[0]
    rows: list[UnitRow] = []
    for scale, peak, gamma in peaks:
        settling: dict[str, float | None] = {}
        success, rp = True, None
        if scale == chosen:
            made = hz.design_plate_mu(out / f"plate_mu_scale{scale:g}.npz",
                                      options=hz.PlateMuOptions(output_scale=scale), rate_hz=rate_hz,
                                      dk_result=results[scale])
            success, rp = made.success, made.rp_peak
            if made.success and made.path is not None:
                nominal = hc.plate(hc.DESIGN_THICKNESS_M)
                mu = design(nominal, "mu", rate_hz, {"controller_file": str(made.path)})
                sizing = hc.size_impulse(nominal, mu, pulse_s=0.005, at_s=at_s, window_s=min(1.0, duration_s - at_s),
                                         rate_hz=rate_hz)
                for h in (hc.DESIGN_THICKNESS_M, hc.TEST_THICKNESS_M):
                    model = hc.plate(h, rest_gap_m)
                    tr = hc.transient(model, hc.recentre(mu, model), impulse_v_s=sizing.impulse_v_s, pulse_s=0.005,
                                      at_s=at_s, duration_s=duration_s, rate_hz=rate_hz, band_m=band_m,
                                      hold_s=hold_s, start="rest")
                    settling[f"{h * 1e3:.2f} mm"] = tr.settling_time_s
        rows.append(UnitRow(scale, UNIT_NAMES.get(scale, f"1/{scale:g} m"), peak, gamma, success, rp, settling))
    return rows
