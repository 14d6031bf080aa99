"""Outputs: JSON and CSV files, and PNG figures (stable solid, unstable dashed, bifurcations marked,
brute-force samples as dots over the continuation curves, Floquet multipliers in the unit circle)."""

from __future__ import annotations

import csv
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.simulation.orbits.bruteforce import Diagram
from maglev_experiments.simulation.orbits.continuation import Branch
from maglev_experiments.simulation.orbits.response import ResponseCurve

MARKERS = {
    "fold": ("^", "saddle-node (fold)"),
    "period_doubling": ("o", "period doubling"),
    "neimark_sacker": ("s", "Neimark-Sacker"),
}
COLORS = {1: "C0", 2: "C1", 4: "C2", 8: "C3", 16: "C4"}


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (complex, np.complexfloating)):
        return [float(value.real), float(value.imag)]
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_json(data: dict[str, Any], path: str | Path) -> Path:
    """Write ``data`` (numpy and complex values converted) as indented JSON; returns the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(_jsonable(data), indent=2) + "\n")
    return out


def curve_to_csv(curve: ResponseCurve, path: str | Path) -> Path:
    """One row per branch point: period, freq_hz, amplitude_m, stable, |mu|_max."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["branch", "period", "freq_hz", "amplitude_m", "stable", "max_abs_multiplier"])
        for i, b in enumerate(curve.branches):
            for p in b.points:
                w.writerow(
                    [
                        i,
                        b.period,
                        f"{p.lam:.9g}",
                        f"{p.amplitude_m:.9g}",
                        int(p.stable),
                        f"{np.max(np.abs(p.multipliers)):.6g}",
                    ]
                )
    return out


def diagram_to_csv(diag: Diagram, path: str | Path) -> Path:
    """One row per recorded period: freq_hz, sample index, peak_m, poincare_gap_m."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["freq_hz", "sample", "peak_m", "poincare_gap_m"])
        for f, pk, pc in zip(diag.freqs_hz, diag.peaks_m, diag.poincare, strict=True):
            for j, (v, z) in enumerate(zip(pk, pc, strict=True)):
                w.writerow([f"{f:.9g}", j, f"{v:.9g}", f"{z[0]:.9g}"])
    return out


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _runs(branch: Branch) -> Iterable[tuple[bool, list[int]]]:
    """Consecutive point indices of equal stability (each run shares its first point with the last run)."""
    pts = branch.points
    start = 0
    for i in range(1, len(pts) + 1):
        if i == len(pts) or pts[i].stable != pts[start].stable:
            yield pts[start].stable, list(range(max(start - 1, 0), i))
            start = i


def plot_response(
    curve: ResponseCurve,
    path: str | Path,
    *,
    diagrams: Sequence[Diagram] = (),
    title: str = "",
    scale: float = 1e3,
    ylabel: str = "amplitude (mm)",
    per_period: bool = False,
    xlim: tuple[float, float] | None = None,
) -> Path:
    """Response curve: amplitude (or, with ``per_period``, the peak of each forcing period) vs frequency."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for diag in diagrams:
        ok = diag.ok
        freqs_hz = np.repeat(diag.freqs_hz[ok], diag.peaks_m.shape[1])
        ax.plot(
            freqs_hz,
            diag.peaks_m[ok].ravel() * scale,
            ".",
            ms=2.5,
            color="0.35" if diag.direction == "down" else "0.65",
            label=f"direct integration ({diag.direction} sweep)",
            zorder=1,
        )
    seen: set[int] = set()
    for b in curve.branches:
        color = COLORS.get(b.period, "k")
        for stable, idx in _runs(b):
            f = [b.points[i].lam for i in idx]
            if per_period:
                for k in range(b.period):
                    a = [b.points[i].peaks_m[k] * scale for i in idx]
                    ax.plot(f, a, "-" if stable else "--", color=color, lw=1.3, zorder=2)
            else:
                ax.plot(
                    f,
                    [b.points[i].amplitude_m * scale for i in idx],
                    "-" if stable else "--",
                    color=color,
                    lw=1.3,
                    zorder=2,
                    label=None if b.period in seen else f"{b.period}T-periodic",
                )
                seen.add(b.period)
        if per_period and b.period not in seen:
            ax.plot([], [], "-", color=color, label=f"{b.period}T-periodic")
            seen.add(b.period)
    kinds: set[str] = set()
    for bif in curve.bifurcations:
        marker, label = MARKERS[bif.kind]
        ax.plot(
            bif.freq_hz,
            bif.amplitude_m * scale,
            marker,
            mfc="none",
            mec="k",
            ms=8,
            zorder=3,
            label=None if bif.kind in kinds else label,
        )
        kinds.add(bif.kind)
    if xlim is not None:
        _zoom(ax, xlim)
    ax.set_xlabel("forcing frequency (Hz)")
    ax.set_ylabel(ylabel)
    ax.set_title(title or f"response curve, f0 = {curve.f0_n:g} N (solid: stable, dashed: unstable)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return _save(fig, path)


def _zoom(ax: Any, xlim: tuple[float, float]) -> None:
    """Limit the x axis and fit the y axis to the data inside it (upper branches only, above half the max)."""
    ys = []
    for line in ax.get_lines():
        x, y = (np.asarray(v, dtype=float) for v in line.get_data())
        if x.size:
            ys.append(y[(x >= xlim[0]) & (x <= xlim[1]) & np.isfinite(y)])
    y = np.concatenate(ys) if ys else np.empty(0)
    ax.set_xlim(*xlim)
    if y.size:
        y = y[y > 0.5 * y.max()]
        pad = 0.05 * (y.max() - y.min() + 1e-12)
        ax.set_ylim(y.min() - pad, y.max() + pad)


def plot_multipliers(branch: Branch, path: str | Path, *, title: str = "") -> Path:
    """Floquet multipliers of every point of ``branch`` in the complex plane with the unit circle."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 5))
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), "k-", lw=0.8)
    lam = np.array([p.lam for p in branch.points])
    mu = np.array([p.multipliers for p in branch.points])
    sc = None
    for j in range(mu.shape[1]):
        sc = ax.scatter(mu[:, j].real, mu[:, j].imag, c=lam, s=10, cmap="viridis")
    if sc is not None:
        fig.colorbar(sc, ax=ax, label="frequency (Hz)")
    r = max(1.5, min(float(np.max(np.abs(mu))) * 1.05, 4.0))
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.set_xlabel("Re mu")
    ax.set_ylabel("Im mu")
    ax.set_title(title or f"Floquet multipliers, {branch.period}T branch")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_diagram(diag: Diagram, path: str | Path, *, title: str = "", scale: float = 1e3) -> Path:
    """Brute-force diagram alone: every recorded period's peak vs frequency."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ok = diag.ok
    ax.plot(np.repeat(diag.freqs_hz[ok], diag.peaks_m.shape[1]), diag.peaks_m[ok].ravel() * scale, "k.", ms=2)
    ax.set_xlabel("forcing frequency (Hz)")
    ax.set_ylabel("peak per forcing period (mm)")
    ax.set_title(title or f"direct integration, {diag.direction} sweep, f0 = {diag.f0_n:g} N")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _save(fig: Any, path: str | Path) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return out
