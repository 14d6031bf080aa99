"""PNG figures of the identification (``Figure`` + Agg canvas, as :mod:`maglev_experiments.analysis.plots`).

Each writer returns the path it wrote; gaps are drawn in mm, everything else in SI.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from maglev_experiments.analysis.plots import MM, _save

from .appendix_b import AppendixBForceLawFit
from .coil import CoilParameters
from .force_law import IdealForceLawFit
from .selection import ForceLawSelection
from .workflow import CoilIdentification, ForceLawIdentification

__all__ = ["coil_figure", "coil_figures", "force_law_figure", "force_law_figures", "model_selection_figure"]


def _data(ax: Axes, gap_m: np.ndarray, current_a: np.ndarray, sigma_a: np.ndarray | None) -> None:
    if sigma_a is None:
        ax.plot(gap_m * MM, current_a, "o", ms=3.5, mfc="none", color="k", label="drop-off currents")
    else:
        ax.errorbar(gap_m * MM, current_a, yerr=sigma_a, fmt="o", ms=3.5, mfc="none", color="k",
                    capsize=2, lw=0.8, label="drop-off currents")


def force_law_figure(
    ideal: IdealForceLawFit,
    path: Path,
    *,
    appendix_b: AppendixBForceLawFit | None = None,
    tangent: IdealForceLawFit | None = None,
) -> Path:
    """Drop-off currents against the gap with the ideal line (5.2), the (B.11) curve and the
    tangent at X (``tangent``: a ``method="tangent"`` fit, Hata's Fig. 5.2), residuals below."""
    fig = Figure(figsize=(6.4, 6.0), layout="constrained")
    ax, ax_r = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1.4))
    x = ideal.gap_m
    grid = np.linspace(x.min(), x.max(), 200)
    _data(ax, x, ideal.current_a, ideal.current_sigma_a)
    if ideal.success:
        ax.plot(grid * MM, ideal.current_at(grid), "-", lw=1.2,
                label=f"ideal (5.2): k = {ideal.k_n_m2_a2:.3g}, x0 = {ideal.x0_m * MM:.3g} mm")
    if appendix_b is not None and appendix_b.success:
        ax.plot(grid * MM, appendix_b.current_at(grid), "-", lw=1.2,
                label=f"B.11: b1 = {appendix_b.b1_per_m:.3g} 1/m, C1 = {appendix_b.c1_a:.3g} A")
    if tangent is not None and tangent.success and tangent.operating_point is not None:
        op = tangent.operating_point
        ax.plot(grid * MM, tangent.current_at(grid), ":", lw=1.0, color="grey", label="smooth curve")
        ax.plot(grid * MM, tangent.tangent_at(grid), "--", lw=1.0,
                label=f"tangent at {op.gap_m * MM:.2f} mm: k = {tangent.k_n_m2_a2:.3g}, "
                      f"x0 = {tangent.x0_m * MM:.3g} mm")
        ax.plot([op.gap_m * MM], [op.current_a], "s", ms=5, color="C2")
    ax.set_ylabel("drop-off current [A]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax_r.axhline(0.0, color="k", lw=0.6)
    ax_r.plot(x * MM, ideal.residuals_a, "o", ms=3, label="ideal")
    if appendix_b is not None and appendix_b.success:
        ax_r.plot(x * MM, appendix_b.residuals_a, "x", ms=3, label="B.11")
    ax_r.set_xlabel("gap [mm]")
    ax_r.set_ylabel("residual [A]")
    ax_r.legend(fontsize=7)
    ax_r.grid(alpha=0.3)
    return _save(fig, path)


def model_selection_figure(selection: ForceLawSelection, path: Path) -> Path:
    """Residuals of both laws against the gap, AIC, AICc and BIC of each and the verdict annotated."""
    fig = Figure(figsize=(6.4, 4.6), layout="constrained")
    ax_i, ax_b = fig.subplots(2, 1, sharex=True)
    x = selection.ideal.gap_m * MM
    for ax, fit, name, ic in (
        (ax_i, selection.ideal, "ideal (5.2)", (selection.aic_ideal, selection.aicc_ideal, selection.bic_ideal)),
        (ax_b, selection.appendix_b, "appendix B (B.11)",
         (selection.aic_appendix_b, selection.aicc_appendix_b, selection.bic_appendix_b)),
    ):
        ax.axhline(0.0, color="k", lw=0.6)
        ax.plot(x, fit.residuals_a, "o", ms=3)
        ax.set_ylabel("residual [A]")
        ax.set_title(f"{name}: rms {fit.rms_residual_a:.3g} A, AIC {ic[0]:.1f}, AICc {ic[1]:.1f}, BIC {ic[2]:.1f}",
                     fontsize=8)
        ax.grid(alpha=0.3)
    ax_b.set_xlabel("gap [mm]")
    fig.suptitle(
        f"preferred: {selection.preferred} ({selection.criterion}, {selection.evidence}); "
        f"dAIC = {selection.delta_aic:.3g}, dAICc = {selection.delta_aicc:.3g}, dBIC = {selection.delta_bic:.3g}, "
        f"F-test p = {selection.f_p_value:.2g}",
        fontsize=8,
    )
    return _save(fig, path)


def coil_figure(params: CoilParameters, path: Path) -> Path:
    """L and R against frequency (log axis), the nominal L0, R0 with their intervals and the
    frequency bound below which they are taken (Hata Figs. 5.4, 5.5)."""
    fig = Figure(figsize=(6.4, 5.4), layout="constrained")
    ax_l, ax_r = fig.subplots(2, 1, sharex=True)
    f = params.frequency_hz
    for ax, values, se, nominal, ci, label, unit in (
        (ax_l, params.inductance_per_frequency_h, params.inductance_per_frequency_h_se, params.inductance_h,
         params.inductance_h_ci, "L", "H"),
        (ax_r, params.resistance_per_frequency_ohm, params.resistance_per_frequency_ohm_se, params.resistance_ohm,
         params.resistance_ohm_ci, "R", "ohm"),
    ):
        if se is None:
            ax.plot(f, values, "o", ms=3.5, mfc="none", color="k")
        else:
            ax.errorbar(f, values, yerr=se, fmt="o", ms=3.5, mfc="none", color="k", capsize=2, lw=0.8)
        ax.axhline(nominal, color="C0", lw=1.0, label=f"{label}0 = {nominal:.4g} {unit}")
        ax.axhspan(ci[0], ci[1], color="C0", alpha=0.15)
        ax.axvline(params.nominal_below_hz, color="grey", ls="--", lw=0.8,
                   label=f"{label}0: mean at or below {params.nominal_below_hz:g} Hz")
        ax.set_xscale("log")
        ax.set_ylabel(f"{label} [{unit}]")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, which="both")
    ax_r.set_xlabel("frequency [Hz]")
    return _save(fig, path)


def force_law_figures(result: ForceLawIdentification, directory: Path, prefix: str = "force_law") -> dict[str, str]:
    """The figures of a force-law identification in ``directory``: ``<prefix>.png`` (fits and
    residuals) and, with the appendix-B comparison, ``<prefix>_selection.png``; name -> path."""
    directory.mkdir(parents=True, exist_ok=True)
    sel = result.selection
    out = {prefix: str(force_law_figure(result.line, directory / f"{prefix}.png",
                                        appendix_b=None if sel is None else sel.appendix_b, tangent=result.tangent))}
    if sel is not None:
        out[f"{prefix}_selection"] = str(model_selection_figure(sel, directory / f"{prefix}_selection.png"))
    return out


def coil_figures(result: CoilIdentification, directory: Path, prefix: str = "coil") -> dict[str, str]:
    """The figure of a coil identification, ``<prefix>.png`` in ``directory``; name -> path."""
    directory.mkdir(parents=True, exist_ok=True)
    return {prefix: str(coil_figure(result.parameters, directory / f"{prefix}.png"))}
