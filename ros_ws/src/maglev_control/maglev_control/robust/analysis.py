"""Robust stability / performance of a controller on a ``MuProblem``; worst-case gain.

Robust stability uses the uncertainty blocks of the closed loop ``M = F_l(P, K)`` (its
``M11``), robust performance the whole ``M`` with the performance block (Hata eq. (2.19),
(2.21)). ``mixed=False`` treats the real parameters as complex (complex mu, as in
Hata's option C analysis); ``mixed=True`` keeps them real.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from maglev_control.robust.blocks import BlockStructure
from maglev_control.robust.errors import DimensionError
from maglev_control.robust.mussv import MuBounds, MuOptions, mu_bounds
from maglev_control.robust.problems import MuProblem
from maglev_control.robust.systems import freqresp


@dataclass(frozen=True)
class RobustAnalysis:
    """Nominal stability plus mu bounds of robust stability (``rs``) and performance (``rp``)."""

    nominal_stable: bool
    rs: MuBounds
    rp: MuBounds
    mixed: bool
    order: int

    def summary(self) -> dict[str, object]:
        """JSON-able peaks: ``{"robust_stability": {...}, "robust_performance": {...}, "order"}``."""
        return {
            "nominal_stable": self.nominal_stable,
            "mixed": self.mixed,
            "robust_stability": peak_summary(self.rs),
            "robust_performance": peak_summary(self.rp),
            "order": self.order,
        }


def peak_summary(bounds: MuBounds) -> dict[str, float | None]:
    """Peak of both bounds and the frequency (rad/s) of the upper peak."""
    return {
        "upper_peak": bounds.upper_peak,
        "lower_peak": bounds.lower_peak,
        "freq_rad_s": bounds.peak_freq_rad_s,
        "max_gap": float(np.max(bounds.gap)) if bounds.gap.size else 0.0,
    }


def closed_loop_response(
    problem: MuProblem, k: ct.StateSpace, freq_rad_s: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(freq_rad_s (F,), M(j w) (F, n_z + n_e, n_w + n_d))`` of ``F_l(P, K)``."""
    w = problem.freq_rad_s if freq_rad_s is None else np.asarray(freq_rad_s, dtype=float)
    return w, freqresp(problem.closed_loop(k), w)


def analyze(
    problem: MuProblem,
    k: ct.StateSpace,
    *,
    mixed: bool = False,
    freq_rad_s: np.ndarray | None = None,
    options: MuOptions | None = None,
) -> RobustAnalysis:
    """mu analysis of controller ``k`` (u = K y) on ``problem``."""
    w, m = closed_loop_response(problem, k, freq_rad_s)
    full = problem.structure if mixed else problem.structure.complexified()
    rs_struct = full.without_last()
    rs = mu_bounds(m[:, : rs_struct.n_z, : rs_struct.n_w], rs_struct, freq_rad_s=w, options=options)
    rp = mu_bounds(m, full, freq_rad_s=w, options=options)
    return RobustAnalysis(problem.nominal_loop_stable(k), rs, rp, mixed, int(k.nstates))


@dataclass(frozen=True)
class WorstCaseCurve:
    """Worst-case performance gain vs perturbation size (Hata Fig. 9.1).

    ``alpha`` (A,) sizes ``max ||Delta|| <= alpha``; ``upper`` / ``lower`` (A,) bound
    ``max ||F_u(M, Delta)||_inf`` over those perturbations (``inf`` once robust stability
    is lost).
    """

    alpha: np.ndarray
    upper: np.ndarray
    lower: np.ndarray


def worst_case_gain(
    problem: MuProblem,
    k: ct.StateSpace,
    alphas: np.ndarray,
    *,
    mixed: bool = False,
    freq_rad_s: np.ndarray | None = None,
    bisections: int = 14,
    gamma_range: tuple[float, float] = (1e-4, 1e4),
) -> WorstCaseCurve:
    """Bounds on the worst-case gain ``W(alpha)`` by bisection on skewed-mu conditions.

    ``||F_u(M, Delta)|| < gamma`` for all ``||Delta|| <= alpha`` iff
    ``mu(diag(alpha I_z, I_e / gamma) M) < 1`` at every frequency; the upper (lower) mu
    bound gives an upper (lower) bound on ``W``.
    """
    a = np.asarray(alphas, dtype=float).reshape(-1)
    if np.any(a <= 0):
        raise DimensionError("alphas", "perturbation sizes must be positive")
    w, m = closed_loop_response(problem, k, freq_rad_s)
    struct = problem.structure if mixed else problem.structure.complexified()
    nz = struct.without_last().n_z
    upper, lower = np.empty(a.size), np.empty(a.size)
    for i, alpha in enumerate(a):
        rows = np.ones(m.shape[1])
        rows[:nz] = alpha
        upper[i], lower[i] = _wcg_bisect(m * rows[None, :, None], nz, struct, w, bisections, gamma_range)
    return WorstCaseCurve(a, upper, lower)


def _wcg_bisect(
    m: np.ndarray,
    nz: int,
    struct: BlockStructure,
    w: np.ndarray,
    steps: int,
    gamma_range: tuple[float, float],
) -> tuple[float, float]:
    """(upper, lower) worst-case gain bounds for the alpha-scaled ``m`` (log bisection)."""
    rs = struct.without_last()
    rs_b = mu_bounds(m[:, :nz, : rs.n_w], rs, freq_rad_s=w)
    if rs_b.lower_peak >= 1.0:
        return np.inf, np.inf
    lo_u, hi_u = np.log(gamma_range[0]), np.log(gamma_range[1])
    lo_l, hi_l = lo_u, hi_u
    upper_unstable = rs_b.upper_peak >= 1.0
    for _ in range(steps):
        mid_u, mid_l = 0.5 * (lo_u + hi_u), 0.5 * (lo_l + hi_l)
        scale_u = np.ones(m.shape[1])
        scale_u[nz:] = np.exp(-mid_u)
        b_u = mu_bounds(m * scale_u[None, :, None], struct, freq_rad_s=w, options=MuOptions(lower=None))
        if b_u.upper_peak < 1.0:
            hi_u = mid_u
        else:
            lo_u = mid_u
        scale_l = np.ones(m.shape[1])
        scale_l[nz:] = np.exp(-mid_l)
        b_l = mu_bounds(m * scale_l[None, :, None], struct, freq_rad_s=w)
        if b_l.lower_peak >= 1.0:
            lo_l = mid_l
        else:
            hi_l = mid_l
    return (np.inf if upper_unstable else float(np.exp(hi_u))), float(np.exp(lo_l))


def crossover_frequency(nominal: ct.StateSpace, k: ct.StateSpace, freq_rad_s: np.ndarray) -> float:
    """Highest frequency (rad/s) where the loop gain ``|G K|`` crosses 1 (linear interpolation
    in log-log); ``nan`` if it never does on ``freq_rad_s``."""
    w = np.asarray(freq_rad_s, dtype=float)
    loop = np.abs(freqresp(nominal, w)[:, 0, 0] * freqresp(k, w)[:, 0, 0])
    lg = np.log(loop)
    idx = np.flatnonzero((lg[:-1] >= 0) & (lg[1:] < 0))
    if idx.size == 0:
        return float("nan")
    i = idx[-1]
    t = lg[i] / (lg[i] - lg[i + 1])
    return float(np.exp(np.log(w[i]) + t * (np.log(w[i + 1]) - np.log(w[i]))))
