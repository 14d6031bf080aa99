"""PNG figures (matplotlib, headless: ``Figure`` + Agg canvas, never pyplot's global state)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .bag_analysis import SweepAnalysis, TransientAnalysis
from .response import StepResult

MM = 1e3  # figures are labelled in mm


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=110)
    return path


def response_curve_figure(sweep: SweepAnalysis, path: Path) -> Path:
    """Amplitude vs frequency, up (triangles up) and down (triangles down) sweeps, jumps marked."""
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for direction, marker in (("up", "^-"), ("down", "v--")):
        seq = [s for s in sweep.steps if s.step.direction == direction]
        if seq:
            ax.plot(
                [s.step.freq_hz for s in seq],
                [s.amplitude_m * MM for s in seq],
                marker,
                label=f"{direction} sweep",
                ms=4,
            )
    for j in sweep.jumps:
        ax.axvline(j.freq_hz, color="grey", lw=0.6, ls=":")
    for lo, hi in sweep.bands_hz:
        ax.axvspan(lo, hi, color="orange", alpha=0.15)
    ax.set_xlabel("forcing frequency [Hz]")
    ax.set_ylabel("max amplitude per period [mm]")
    ax.legend()
    ax.grid(alpha=0.3)
    return _save(fig, path)


def step_figure(result: StepResult, path: Path) -> Path:
    """Time history, phase plane with Poincare section, and the w/2 line spectrum of one step."""
    fig = Figure(figsize=(11, 3.4), layout="constrained")
    ax_t, ax_p, ax_s = fig.subplots(1, 3)
    ax_t.plot(result.t_s, result.x_m * MM, lw=0.7)
    ax_t.set_xlabel("t from measured-dwell start [s]")
    ax_t.set_ylabel("gap deviation [mm]")
    ph = result.phase
    ax_p.plot(ph.x_m * MM, ph.v_m_s * MM, lw=0.5)
    ax_p.plot(ph.poincare_x_m * MM, ph.poincare_v_m_s * MM, "r.", ms=5, label="t = nT")
    ax_p.set_xlabel("x [mm]")
    ax_p.set_ylabel("dx/dt [mm/s]")
    ax_p.legend(fontsize=7)
    ks = [ln.multiple_of_half_w for ln in result.spectrum]
    ax_s.stem(ks, [ln.amplitude_m * MM for ln in result.spectrum])
    ax_s.set_xticks(ks, [ln.label for ln in result.spectrum], fontsize=7)
    ax_s.set_ylabel("amplitude [mm]")
    period = result.period.period
    fig.suptitle(
        f"{result.step.freq_hz:g} Hz ({result.step.direction}): "
        f"{'aperiodic' if period is None else f'period {period}T'}"
    )
    return _save(fig, path)


def transient_figure(tr: TransientAnalysis, path: Path) -> Path:
    """Response with the settling band and settling time."""
    m = tr.metrics
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(tr.t_s, tr.gap_m * MM, lw=0.8)
    ax.axhspan(
        (m.final_m - m.band_m) * MM, (m.final_m + m.band_m) * MM, color="green", alpha=0.15, label="band"
    )
    if m.settling_time_s is not None:
        ax.axvline(m.settling_time_s, color="k", ls="--", lw=0.8, label=f"settled {m.settling_time_s:.3g} s")
    ax.set_xlabel("t from event [s]")
    ax.set_ylabel("gap [mm]")
    ax.legend()
    return _save(fig, path)


def write_figures(
    result: SweepAnalysis | TransientAnalysis,
    outdir: Path,
    progress: Callable[[str, float, float], None] | None = None,
) -> list[Path]:
    """All figures of a result into ``outdir`` (created); returns the files written."""
    outdir.mkdir(parents=True, exist_ok=True)
    if isinstance(result, TransientAnalysis):
        return [transient_figure(result, outdir / "transient.png")]
    paths = [response_curve_figure(result, outdir / "response_curve.png")]
    for k, step in enumerate(result.steps):
        name = f"step_{k:03d}_{step.step.direction}_{step.step.freq_hz:.3f}Hz.png"
        paths.append(step_figure(step, outdir / name))
        if progress is not None:
            progress("plot steps", k + 1, len(result.steps))
    return paths
