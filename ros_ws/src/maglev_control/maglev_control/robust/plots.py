"""Plots of mu bounds and worst-case curves (matplotlib, Agg backend; files only)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from maglev_control.robust.analysis import WorstCaseCurve
from maglev_control.robust.mussv import MuBounds


def plot_bounds(curves: dict[str, MuBounds], path: str | Path, *, title: str = "") -> Path:
    """Upper (solid) and lower (dashed) bounds vs frequency for each labelled ``MuBounds``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for i, (label, b) in enumerate(curves.items()):
        if b.freq_rad_s is None:
            continue
        color = f"C{i}"
        ax.semilogx(b.freq_rad_s, b.upper, color=color, label=f"{label} upper")
        ax.semilogx(b.freq_rad_s, b.lower, color=color, linestyle="--", label=f"{label} lower")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("mu")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return _finish(fig, ax, title, path)


def plot_worst_case(curves: dict[str, WorstCaseCurve], path: str | Path, *, title: str = "") -> Path:
    """Worst-case gain bounds vs perturbation size (Hata Fig. 9.1)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for i, (label, c) in enumerate(curves.items()):
        up = np.where(np.isfinite(c.upper), c.upper, np.nan)
        lo = np.where(np.isfinite(c.lower), c.lower, np.nan)
        ax.plot(c.alpha, up, color=f"C{i}", label=f"{label} upper")
        ax.plot(c.alpha, lo, color=f"C{i}", linestyle="--", label=f"{label} lower")
    ax.set_xlabel("perturbation size alpha")
    ax.set_ylabel("worst-case gain")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return _finish(fig, ax, title, path)


def _finish(fig: Any, ax: Any, title: str, path: str | Path) -> Path:
    """Title, layout, write the PNG at ``path`` and close the figure."""
    import matplotlib.pyplot as plt

    if title:
        ax.set_title(title)
    out = Path(path)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
