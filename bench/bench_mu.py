"""Benchmark: mu bounds for Hata's 5-block structure at 200 frequencies; a full D-K design.

Aims (issue): both bounds < 1 s; D-K design of ``hata1998-structured`` < 60 s. Also reports
the largest relative gap between the bounds. Run briefly, on an otherwise idle machine:

    PYTHONPATH=ros_ws/src/maglev_plant:ros_ws/src/maglev_control:ros_ws/src/maglev_experiments \\
        python bench/bench_mu.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from maglev_control.robust import (
    BlockStructure,
    LowerBoundOptions,
    dk_iteration,
    freqresp,
    get_problem,
    mu_lower_bound,
    mu_upper_bound,
)
from maglev_control.robust.mussv import worst_direction

from figures import Figure, print_table


def _bounds(m: np.ndarray, s: BlockStructure, repeat: int) -> dict[str, float]:
    tu, tl, tl_all = [], [], []
    for _ in range(repeat):
        t = time.perf_counter()
        ub = mu_upper_bound(m, s)
        tu.append(time.perf_counter() - t)
        t = time.perf_counter()  # baseline: every start at every frequency
        lb_all = mu_lower_bound(m, s, LowerBoundOptions(), start_w=worst_direction(ub, m))
        tl_all.append(time.perf_counter() - t)
        t = time.perf_counter()  # frequencies where the bounds already meet skip further starts
        lb = mu_lower_bound(m, s, LowerBoundOptions(), start_w=worst_direction(ub, m), upper=ub.upper)
        tl.append(time.perf_counter() - t)
    gap = np.where(ub.upper > 0, (ub.upper - lb.lower) / np.where(ub.upper > 0, ub.upper, 1), 0.0)
    return {
        "upper_s": min(tu),
        "lower_s": min(tl),
        "lower_every_start_s": min(tl_all),
        "lower_loss_vs_every_start": float(np.max(lb_all.lower - lb.lower)),
        "total_s": min(tu) + min(tl),
        "max_gap": float(gap.max()),
        "median_gap": float(np.median(gap)),
        "peak_upper": float(ub.upper.max()),
        "peak_lower": float(lb.lower.max()),
    }


def random_search_rho_r(m: np.ndarray, n_real: int, n_complex: int, samples: int, seed: int = 0) -> float:
    """Largest real eigenvalue of ``M Delta`` over random ``Delta = diag(real in [-1, 1], e^{j phi})``
    (scalar blocks only; 30 % of the real entries at a vertex): a brute-force check of a lower bound."""
    rng = np.random.default_rng(seed)
    best = 0.0
    for start in range(0, samples, 100_000):
        n = min(100_000, samples - start)
        r = rng.uniform(-1, 1, size=(n, n_real))
        r = np.where(rng.random((n, n_real)) < 0.3, np.sign(r), r)
        d = np.concatenate([r.astype(complex), np.exp(1j * rng.uniform(-np.pi, np.pi, size=(n, n_complex)))], axis=1)
        lam = np.linalg.eigvals(m[None, :, :] * d[:, None, :])
        real = (np.abs(lam.imag) < 1e-3 * np.abs(lam)) & (lam.real > 0)
        best = max(best, float(np.where(real, lam.real, 0.0).max()))
    return best


def _bound_figures(label: str, r: dict[str, float], complex_r: dict[str, float] | None = None) -> list[Figure]:
    """The lower bound against every start at every frequency; the mixed bounds against the complex ones."""
    figures = [Figure(
        "bench_mu", f"{label}: lower bound (starts skipped where the bounds meet)", r["lower_s"], "s",
        "lower bound, every start at every frequency", r["lower_every_start_s"],
        note=f"bound lost by skipping {r['lower_loss_vs_every_start']:.2g}; upper + lower {r['total_s']:.3f} s; "
             f"peaks {r['peak_upper']:.4f} / {r['peak_lower']:.4f}; gap max {r['max_gap']:.3g}, "
             f"median {r['median_gap']:.2g}",
    )]  # fmt: skip
    if complex_r is not None:
        figures.append(Figure(
            "bench_mu", f"{label}: upper + lower bound", r["total_s"], "s",
            "the same, complexified structure (c1 c1 c1 c1 f1)", complex_r["total_s"], goal="< 1 s",
            note=f"upper {r['upper_s']:.3f} s + lower {r['lower_s']:.3f} s",
        ))  # fmt: skip
    return figures


def main(argv: list[str] | None = None) -> list[Figure]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    prob = get_problem("hata1998-structured")
    t = time.perf_counter()
    dk = dk_iteration(prob)
    t_dk = time.perf_counter() - t
    assert dk.controller is not None, "the D-K design of hata1998-structured gave no controller"
    w = np.logspace(-2, 5, 200)
    m = freqresp(prob.closed_loop(dk.controller), w)
    mixed = _bounds(m, prob.structure, args.repeat)
    complexified = _bounds(m, prob.structure.complexified(), args.repeat)
    figures = [Figure(
        "bench_mu", "D-K design of hata1998-structured", t_dk, "s",
        "mu analysis of its closed loop (mixed upper + lower bound, 200 freqs)", mixed["total_s"], goal="< 60 s",
        note=f"{len(dk.history)} iterations, peak mu {dk.peak_mu:.4f}, controller order {dk.controller.nstates}",
    )]  # fmt: skip
    figures += _bound_figures("Hata closed loop, mixed r1 r1 r1 c1 f1, 200 freqs", mixed, complexified)
    figures += _bound_figures("Hata closed loop, complex c1 c1 c1 c1 f1, 200 freqs", complexified)
    # Where the mixed bounds are furthest apart: is the lower bound beaten by a brute-force search?
    ub = mu_upper_bound(m, prob.structure)
    lb = mu_lower_bound(m, prob.structure, LowerBoundOptions(), start_w=worst_direction(ub, m), upper=ub.upper)
    i = int(np.argmax((ub.upper - lb.lower) / ub.upper))
    found = random_search_rho_r(m[i], 3, 2, 1_000_000)
    print(f"worst mixed gap at {w[i]:.4g} rad/s: upper {ub.upper[i]:.4f}, lower {lb.lower[i]:.4f}; random search "
          f"over Delta (1e6 samples) finds {found:.4f}: the gap is the upper bound's conservatism"
          if found <= lb.lower[i] * (1 + 1e-3) else f"... random search finds {found:.4f} > lower bound")
    rng = np.random.default_rng(0)
    mr = rng.normal(size=(200, 5, 5)) + 1j * rng.normal(size=(200, 5, 5))
    r = _bounds(mr, BlockStructure.from_spec("r1 r1 r1 c1 c1"), args.repeat)
    figures += _bound_figures("random 5x5, r1 r1 r1 c1 c1, 200 matrices", r)
    return figures


if __name__ == "__main__":
    print_table(main())
