"""D-K iteration (Hata section 7.1): H-infinity step, mu upper bound, D-scale fit, repeat.

Each iteration solves ``min_K ||D F_l(P, K) D^-1||_inf`` with the current rational
D-scales absorbed into the plant (``scale_plant``), computes the mu upper bound of the
unscaled closed loop on the frequency grid, and fits every block's D-scale magnitude with
a stable minimum-phase rational function (given order, or the lowest order within a
tolerance). The fit is weighted towards the frequencies where mu is large. Iteration
stops when the peak of mu no longer improves by ``improvement_tol``; the best controller
is kept. ``mixed_analysis=True`` takes the D-scales from the mixed (D,G) bound of the real
structure -- Hata's ``K_mu-mix`` -- while the H-infinity step still uses D only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import control as ct
import numpy as np

from maglev_control.robust.blocks import BlockStructure
from maglev_control.robust.errors import OptionError
from maglev_control.robust.fitting import MagnitudeFit, extend_flat, fit_magnitude, fit_magnitude_auto
from maglev_control.robust.hinf import HinfOptions, hinf_synthesis
from maglev_control.robust.mussv import MuBounds, MuOptions, mu_bounds
from maglev_control.robust.problems import MuProblem
from maglev_control.robust.systems import as_ss, blkdiag, freqresp, series


@dataclass(frozen=True)
class DKOptions:
    """Options of ``dk_iteration``.

    ``fit_order``: one order for every block, a tuple with one order per block, or
    ``None`` for automatic orders up to ``max_fit_order`` within ``fit_tol`` (RMS log
    error). ``first_fit_order`` overrides it after the first H-infinity step (whose
    controller, designed with D = I, can give extreme scalings; constants are safe).
    ``max_iter`` bounds the number of H-infinity steps.
    """

    max_iter: int = 12
    fit_order: int | tuple[int, ...] | None = None
    first_fit_order: int | None = 0
    max_fit_order: int = 4
    fit_tol: float = 0.05
    improvement_tol: float = 2e-3
    patience: int = 1
    mixed_analysis: bool = False
    freq_rad_s: np.ndarray | None = None
    hinf: HinfOptions = field(default_factory=lambda: HinfOptions(rel_tol=5e-3))
    mu: MuOptions = field(default_factory=lambda: MuOptions(lower=None))

    def __post_init__(self) -> None:
        if self.max_iter < 1:
            raise OptionError("max_iter", f"must be >= 1, got {self.max_iter}")
        orders = self.fit_order if isinstance(self.fit_order, tuple) else (self.fit_order,)
        if any(o is not None and int(o) < 0 for o in orders):
            raise OptionError("fit_order", f"orders must be >= 0, got {self.fit_order}")
        if self.max_fit_order < 0:
            raise OptionError("max_fit_order", f"must be >= 0, got {self.max_fit_order}")
        if not (0 < self.fit_tol < 1):
            raise OptionError("fit_tol", f"must be in (0, 1), got {self.fit_tol}")
        if not (0 <= self.improvement_tol < 1):
            raise OptionError("improvement_tol", f"must be in [0, 1), got {self.improvement_tol}")
        if self.patience < 0:
            raise OptionError("patience", f"must be >= 0, got {self.patience}")


@dataclass(frozen=True)
class IterationRecord:
    """One D-K (or D,G-K) iteration: H-infinity gamma, peak mu upper bound, orders."""

    iteration: int
    gamma: float
    peak_mu: float
    peak_freq_rad_s: float
    controller_order: int
    fit_orders: tuple[int, ...]


@dataclass(frozen=True)
class SynthesisResult:
    """Outcome of a mu-synthesis: the best controller (u = K y), its peak mu, the history."""

    success: bool
    message: str
    controller: ct.StateSpace | None
    peak_mu: float
    history: tuple[IterationRecord, ...]
    bounds: MuBounds | None
    scalings: tuple[ct.StateSpace, ...]
    method: str


def block_orders(structure: BlockStructure, fit_order: int | tuple[int, ...] | None) -> list[int | None]:
    """Per-block fit orders (``None`` = automatic), validated against the structure."""
    k = len(structure.blocks)
    if isinstance(fit_order, tuple):
        if len(fit_order) != k:
            raise OptionError("fit_order", f"has {len(fit_order)} orders for {k} blocks")
        return [int(o) for o in fit_order]
    return [fit_order] * k


def fit_block_scales(bounds: MuBounds, orders: list[int | None], opts: DKOptions) -> list[MagnitudeFit]:
    """Rational fits of every block's D magnitude (the last block is fixed at 1).

    The data are weighted by ``(mu / peak)^2`` (plus a floor) and extended flat beyond
    the grid, so the fits do not run away where synthesis sees them but mu was not computed.
    """
    w = bounds.freq_rad_s
    assert w is not None
    d = bounds.block_d()
    weights = (bounds.upper / max(bounds.upper_peak, 1e-300)) ** 2 + 1e-3
    fits = []
    for kblk in range(d.shape[1]):
        if kblk == d.shape[1] - 1:
            fits.append(fit_magnitude(w, np.ones_like(w), 0))
            continue
        we, de, wte = extend_flat(w, d[:, kblk], weights)
        order = orders[kblk]
        if order is None:
            fits.append(
                fit_magnitude_auto(we, de, max_order=opts.max_fit_order, tol=opts.fit_tol, weights=wte)
            )
        else:
            fit = fit_magnitude(we, de, order, wte)
            fits.append(
                fit
                if fit.success
                else fit_magnitude_auto(we, de, max_order=order, tol=opts.fit_tol, weights=wte)
            )
    return fits


def scale_plant(problem: MuProblem, scales: list[ct.StateSpace]) -> ct.StateSpace:
    """``diag(D_z, I) P diag(D_w^-1, I)`` for per-block SISO scales ``d_k(s)``."""
    s = problem.structure
    left = [blkdiag(*([d] * blk.cols)) for d, blk in zip(scales, s.blocks, strict=True)]
    right = [blkdiag(*([inverse_biproper(d)] * blk.rows)) for d, blk in zip(scales, s.blocks, strict=True)]
    dl = blkdiag(*left, as_ss(np.eye(problem.nmeas)))
    dr = blkdiag(*right, as_ss(np.eye(problem.ncon)))
    return series(series(dr, problem.plant), dl)


def inverse_biproper(d: ct.StateSpace) -> ct.StateSpace:
    """Inverse of a biproper SISO system (``D`` invertible)."""
    dinv = 1.0 / d.D[0, 0]
    return ct.ss(d.A - d.B @ d.C * dinv, d.B * dinv, -d.C * dinv, [[dinv]])


#: ``callback(record, max_iter)`` after every iteration (progress of a long synthesis).
IterationCallback = Callable[[IterationRecord, int], None]


def dk_iteration(
    problem: MuProblem, options: DKOptions | None = None, *, callback: IterationCallback | None = None
) -> SynthesisResult:
    """mu-synthesis by D-K iteration on ``problem`` (complex mu unless ``mixed_analysis``);
    ``callback(record, max_iter)`` is called with each iteration's record as it is made."""
    opts = options or DKOptions()
    w = problem.freq_rad_s if opts.freq_rad_s is None else np.asarray(opts.freq_rad_s, dtype=float)
    struct = problem.structure if opts.mixed_analysis else problem.structure.complexified()
    mu_opts = opts.mu if opts.mixed_analysis else MuOptions(upper=opts.mu.upper, lower=opts.mu.lower)
    orders = block_orders(struct, opts.fit_order)
    scales = [as_ss(1.0)] * len(struct.blocks)
    fit_orders: tuple[int, ...] = (0,) * len(struct.blocks)
    history: list[IterationRecord] = []
    best: tuple[float, ct.StateSpace, MuBounds, tuple[ct.StateSpace, ...]] | None = None
    stall = 0
    message = f"stopped after max_iter = {opts.max_iter} iterations"
    hopts = opts.hinf
    for it in range(1, opts.max_iter + 1):
        hres = hinf_synthesis(scale_plant(problem, scales), problem.nmeas, problem.ncon, hopts)
        if not hres.success or hres.controller is None:
            message = f"iteration {it}: H-infinity step failed: {hres.message}"
            break
        k = hres.controller
        m = freqresp(problem.closed_loop(k), w)
        bounds = mu_bounds(m, struct, freq_rad_s=w, options=mu_opts)
        peak = bounds.upper_peak
        history.append(
            IterationRecord(
                it, hres.gamma, peak, float(bounds.peak_freq_rad_s or 0.0), int(k.nstates), fit_orders
            )
        )
        if callback is not None:
            callback(history[-1], opts.max_iter)
        # The best controller is the lowest peak seen; the tolerance only decides when to stop (a
        # later step that improves by less than it is still the better controller: keeping the
        # earlier one made the result differ from the history's minimum by up to the tolerance).
        improved = best is None or peak < best[0] * (1.0 - opts.improvement_tol)
        if best is None or peak < best[0]:
            best = (peak, k, bounds, tuple(scales))
        if improved:
            stall = 0
        else:
            stall += 1
            if stall > opts.patience:
                message = f"stopped at iteration {it}: peak mu did not improve by {opts.improvement_tol:g}"
                break
        step_orders: list[int | None] = (
            orders if it > 1 or opts.first_fit_order is None else [opts.first_fit_order] * len(orders)
        )
        fits = fit_block_scales(bounds, step_orders, opts)
        scales = [f.system for f in fits]
        # the scaled norm of the next step is near this peak: start the gamma search there
        hopts = replace(
            opts.hinf, gamma_max=min(max(1.5 * peak, 2.0 * opts.hinf.gamma_min, 1e-6), opts.hinf.gamma_cap)
        )
        fit_orders = tuple(f.order for f in fits)
    if best is None:
        return SynthesisResult(False, message, None, np.inf, tuple(history), None, (), "dk")
    return SynthesisResult(True, message, best[1], best[0], tuple(history), best[2], best[3], "dk")
