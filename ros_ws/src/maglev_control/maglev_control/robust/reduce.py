"""Controller order reduction by balanced truncation, re-checked on the closed loop.

Hata reduced ``K_mu`` 34 -> 18 and the 1.2 mm design 24 -> 11 states (sections 7.5, 7.6).
``reduce_controller`` truncates the balanced realisation (python-control ``balred``,
SLICOT AB09MD/AB09ND; unstable controller modes are kept) and then re-checks nominal
stability and the robust-stability / robust-performance mu peaks of the reduced loop,
so a reduction that breaks the loop is reported, not silently returned as good.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from maglev_control.robust.analysis import RobustAnalysis, analyze
from maglev_control.robust.errors import OptionError
from maglev_control.robust.mussv import MuOptions
from maglev_control.robust.problems import MuProblem
from maglev_control.robust.systems import as_ss


@dataclass(frozen=True)
class ReductionResult:
    """The reduced controller and its re-check (``analysis`` is None if it does not stabilise)."""

    controller: ct.StateSpace
    order: int
    full_order: int
    nominal_stable: bool
    analysis: RobustAnalysis | None
    hankel_singular_values: np.ndarray
    message: str

    @property
    def success(self) -> bool:
        return self.nominal_stable


def hankel_singular_values(k: ct.StateSpace) -> np.ndarray:
    """Hankel singular values of the stable part of ``k`` (descending)."""
    k = as_ss(k, "controller")
    poles = np.linalg.eigvals(k.A) if k.nstates else np.zeros(0)
    if k.nstates == 0:
        return np.zeros(0)
    if np.all(poles.real < 0):
        return np.real(np.asarray(ct.hsvd(k)))
    from scipy.linalg import schur

    # stable part via an ordered real Schur form
    t, z, sdim = schur(k.A, output="real", sort="lhp")
    if sdim == 0:
        return np.zeros(0)
    a11 = t[:sdim, :sdim]
    b1 = (z.T @ k.B)[:sdim]
    c1 = (k.C @ z)[:, :sdim]
    return np.real(np.asarray(ct.hsvd(ct.ss(a11, b1, c1, np.zeros_like(k.D)))))


def reduce_controller(
    problem: MuProblem, k: ct.StateSpace, order: int, *, mixed: bool = False, options: MuOptions | None = None
) -> ReductionResult:
    """Balanced truncation of ``k`` to ``order`` states and a closed-loop re-check on ``problem``."""
    k = as_ss(k, "controller")
    if order < 0:
        raise OptionError("order", f"must be >= 0, got {order}")
    hsv = hankel_singular_values(k)
    if order >= k.nstates:
        kr = k
    else:
        n_unstable = int(np.sum(np.linalg.eigvals(k.A).real >= 0))
        if order < n_unstable:
            raise OptionError(
                "order", f"the controller has {n_unstable} unstable modes; order {order} cannot keep them"
            )
        kr = ct.balred(k, order, method="truncate")
        kr = ct.ss(kr.A, kr.B, kr.C, kr.D)
    stable = problem.nominal_loop_stable(kr)
    if not stable:
        return ReductionResult(
            kr,
            kr.nstates,
            k.nstates,
            False,
            None,
            hsv,
            f"the order-{kr.nstates} controller does not stabilise the nominal loop",
        )
    res = analyze(problem, kr, mixed=mixed, options=options)
    return ReductionResult(
        kr,
        kr.nstates,
        k.nstates,
        True,
        res,
        hsv,
        f"order {k.nstates} -> {kr.nstates}: RS peak {res.rs.upper_peak:.4g}, "
        f"RP peak {res.rp.upper_peak:.4g}",
    )


def smallest_robust_order(
    problem: MuProblem,
    k: ct.StateSpace,
    *,
    rp_tolerance: float = 0.02,
    mixed: bool = False,
    min_order: int = 1,
) -> ReductionResult:
    """Lowest order whose RP peak stays within ``rp_tolerance`` (relative) of the full one."""
    full = analyze(problem, k, mixed=mixed, options=MuOptions(lower=None))
    target = full.rp.upper_peak * (1.0 + rp_tolerance)
    best = ReductionResult(k, k.nstates, k.nstates, True, full, hankel_singular_values(k), "full order")
    n_unstable = int(np.sum(np.linalg.eigvals(k.A).real >= 0)) if k.nstates else 0
    for order in range(max(min_order, n_unstable), k.nstates):
        res = reduce_controller(problem, k, order, mixed=mixed, options=MuOptions(lower=None))
        if res.nominal_stable and res.analysis is not None and res.analysis.rp.upper_peak <= target:
            return res
    return best
