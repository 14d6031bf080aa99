"""Figures of the Hasegawa (2006) reproduction: weights (Figs. 7, 8), impulse transients (Figs. 9, 10)
the pair-pitch study and the effects table."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import control as ct
import numpy as np

from maglev_experiments.repro.hasegawa2006.cases import Transient

__all__ = ["plot_effects", "plot_pair_pitch", "plot_transients", "plot_weights"]


def _plt():  # -> matplotlib.pyplot
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_weights(path: Path, weights: Sequence[ct.TransferFunction], labels: Sequence[str], title: str,
                 freq_rad_s: np.ndarray | None = None) -> Path:
    """Bode magnitude (dB) and phase (deg) of ``weights``, one column per weight (paper: (a), (b))."""
    plt = _plt()
    w = np.logspace(-3, 6, 400) if freq_rad_s is None else freq_rad_s
    fig, axes = plt.subplots(2, len(weights), figsize=(5 * len(weights), 5.5), squeeze=False)
    for col, wt, label, tag in zip(axes.T, weights, labels, "abcdef", strict=False):
        resp = np.asarray(ct.frequency_response(wt, w).complex).reshape(-1)
        col[0].semilogx(w, 20 * np.log10(np.abs(resp)))
        col[0].set_ylabel("magnitude (dB)")
        col[0].set_title(f"({tag}) {label}")
        col[1].semilogx(w, np.degrees(np.unwrap(np.angle(resp))))
        col[1].set_ylabel("phase (deg)")
        col[1].set_xlabel("frequency (rad/s)")
        for ax in col:
            ax.grid(True, which="both", lw=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_transients(path: Path, cases: Mapping[str, Transient], title: str, setpoint_m: float = 5e-3,
                    band_m: float | None = None) -> Path:
    """Plate-centre gap (top) and the 5 sensor gaps (bottom) vs time, one column per controller."""
    plt = _plt()
    fig, axes = plt.subplots(2, len(cases), figsize=(6 * len(cases), 6), squeeze=False, sharex=True)
    for col, (name, tr), tag in zip(axes.T, cases.items(), "abcdef", strict=False):
        col[0].plot(tr.time_s, tr.centre_gap_m * 1e3, lw=0.8)
        col[0].set_ylabel("centre gap (mm)")
        settle = "not settled" if tr.settling_time_s is None else f"settles {tr.settling_time_s:.3f} s"
        col[0].set_title(f"({tag}) {name}: {settle}")
        for c in range(tr.gap_m.shape[1]):
            col[1].plot(tr.time_s, tr.gap_m[:, c] * 1e3, lw=0.7, label=f"gap {c + 1}")
        col[1].set_ylabel("sensor gaps (mm)")
        col[1].set_xlabel("time (s)")
        col[1].legend(fontsize=7, ncol=5)
        for ax in col:
            if band_m is not None:
                for s in (-1.0, 1.0):
                    ax.axhline((setpoint_m + s * band_m) * 1e3, color="0.6", lw=0.5, ls="--")
            ax.grid(True, lw=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_pair_pitch(path: Path, rows: Sequence[Mapping[str, float]], shipped_pitch_m: float) -> Path:
    """The pole-zero bound on the sensitivity peak against the pair pitch (mm), one line per plate
    (``rows``: the report's ``pair_pitch`` entries); 1 = no right-half-plane zero."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for h in sorted({r["thickness_m"] for r in rows}, reverse=True):
        mine = sorted((r["pitch_m"], r["sensitivity_bound"]) for r in rows if r["thickness_m"] == h)
        ax.semilogy([p * 1e3 for p, _ in mine], [b for _, b in mine], "o-", label=f"{h * 1e3:.2f} mm plate")
    ax.axhline(2.0, color="0.5", lw=0.6, ls="--", label="peak |S| = 2 (a usual limit)")
    ax.axvline(shipped_pitch_m * 1e3, color="k", lw=0.6, ls=":", label="shipped pitch")
    ax.set_xlabel("pair pitch (mm)")
    ax.set_ylabel("lower bound on peak |S|")
    ax.set_title("Rig plate (21 modes): RHP zero-pole bound vs pair pitch")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_effects(path: Path, effects: Mapping[str, Sequence[Mapping[str, object]]]) -> Path:
    """The effects table as two bar panels, one group of bars per effect and one bar per case: the
    trials' success rate (left) and median settling time after the impulse (right, s; no bar: none settled).
    ``effects``: the report's ``effects`` entry (its ``rows``)."""
    plt = _plt()
    rows = effects["rows"]
    names = list(dict.fromkeys(str(r["effect"]) for r in rows))
    cases = list(dict.fromkeys(str(r["case"]) for r in rows))
    value = {(str(r["effect"]), str(r["case"])): r for r in rows}
    fig, axes = plt.subplots(1, 2, figsize=(12, 0.55 * len(names) + 2.2), sharey=True)
    height = 0.8 / len(cases)
    y = np.arange(len(names))
    for k, case in enumerate(cases):
        offset = y - 0.4 + (k + 0.5) * height
        rate = [float(value[(n, case)]["success_rate"]) for n in names]  # type: ignore[arg-type]
        settle = [value[(n, case)]["settling_median_s"] for n in names]
        axes[0].barh(offset, rate, height, label=case)
        axes[1].barh(offset, [np.nan if t is None else float(t) for t in settle], height)  # type: ignore[arg-type]
    axes[0].set_yticks(y, names)
    axes[0].invert_yaxis()
    axes[0].set_xlabel("success rate (steady at 5 mm)")
    axes[0].set_xlim(0, 1.05)
    axes[1].set_xlabel("median settling after the impulse (s)")
    for ax in axes:
        ax.grid(True, axis="x", lw=0.3)
    axes[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(f"Each effect the paper's model leaves out, alone, then the rig ({effects['trials']} trials a case)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
