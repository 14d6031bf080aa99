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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    prob = get_problem("hata1998-structured")
    t = time.perf_counter()
    dk = dk_iteration(prob)
    t_dk = time.perf_counter() - t
    print(
        f"D-K design of hata1998-structured: {t_dk:.2f} s, {len(dk.history)} iterations, peak mu "
        f"{dk.peak_mu:.4f}, controller order {dk.controller.nstates}"
    )
    w = np.logspace(-2, 5, 200)
    m = freqresp(prob.closed_loop(dk.controller), w)
    for label, s in (
        ("mixed r1 r1 r1 c1 f1", prob.structure),
        ("complex c1 c1 c1 c1 f1", prob.structure.complexified()),
    ):
        r = _bounds(m, s, args.repeat)
        print(
            f"Hata closed loop, {label}, 200 freqs: upper {r['upper_s']:.3f} s + "
            f"lower {r['lower_s']:.3f} s = "
            f"{r['total_s']:.3f} s; peaks {r['peak_upper']:.4f} / {r['peak_lower']:.4f}; gap max "
            f"{r['max_gap']:.3g}, median {r['median_gap']:.2g}; lower with every start at every frequency "
            f"{r['lower_every_start_s']:.3f} s (x{r['lower_every_start_s'] / r['lower_s']:.2f}), "
            f"bound lost by skipping {r['lower_loss_vs_every_start']:.2g}"
        )
    rng = np.random.default_rng(0)
    mr = rng.normal(size=(200, 5, 5)) + 1j * rng.normal(size=(200, 5, 5))
    r = _bounds(mr, BlockStructure.from_spec("r1 r1 r1 c1 c1"), args.repeat)
    print(
        f"random 5x5, r1 r1 r1 c1 c1, 200 matrices: {r['total_s']:.3f} s (upper {r['upper_s']:.3f}, lower "
        f"{r['lower_s']:.3f}); gap max {r['max_gap']:.3g}, median {r['median_gap']:.2g}"
    )


if __name__ == "__main__":
    main()
