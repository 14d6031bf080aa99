"""D,G-K iteration for mixed mu (Zhou & Doyle, *Essentials of Robust Control*, sec. 10.4;
Hata eq. (7.16)-(7.19), "not yet implemented in the application" there).

With the mixed bound's scalings at the peak ``beta`` of the current controller,
``sigma_max((D M D^-1 / beta - j G) G_h) <= 1`` with ``G_h = (I + G^2)^-1/2`` holds at every
frequency (``G = G~ / beta``, see ``upper``). Rational fits ``D(s)``, ``G_h(s)`` (stable,
minimum phase, ``|G_h| ~ (1 + G^2)^-1/2``) and ``G_N(s)`` (stable, ``G_N(jw) ~ j G G_h``)
turn the condition into the H-infinity problem ``min_K ||F_l(P_a, K)||_inf`` with

    P_a = diag(D_z, I) P diag(D_w^-1 G_h / beta, I) - [[G_N, 0], [0, 0]],

since ``F_l(P_a, K) = D F_l(P, K) D^-1 G_h / beta - G_N``. The iteration starts from a
D-K design (complex mu), keeps the controller with the lowest *mixed* mu peak and stops
on no improvement.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import control as ct
import numpy as np

from maglev_control.robust.dk import (
    DKOptions,
    IterationRecord,
    SynthesisResult,
    block_orders,
    dk_iteration,
    fit_block_scales,
    scale_plant,
)
from maglev_control.robust.errors import OptionError
from maglev_control.robust.fitting import extend_flat, fit_magnitude, fit_magnitude_auto
from maglev_control.robust.hinf import hinf_synthesis
from maglev_control.robust.mussv import MuBounds, MuOptions, mu_bounds
from maglev_control.robust.problems import MuProblem
from maglev_control.robust.systems import as_ss, blkdiag, freqresp, series


@dataclass(frozen=True)
class DGKOptions:
    """Options of ``dgk_iteration``: ``dk`` configures the D fits, the H-infinity step and
    the D-K warm start; ``warm_start_iter`` D-K iterations run first unless
    ``initial_controller`` is given; ``g_poles`` extra real poles for the ``G_N`` fit."""

    max_iter: int = 6
    dk: DKOptions = field(default_factory=DKOptions)
    warm_start_iter: int = 6
    initial_controller: ct.StateSpace | None = None
    g_poles: int = 8
    g_penalty: float = 1e-3
    improvement_tol: float = 2e-3
    patience: int = 1

    def __post_init__(self) -> None:
        if self.max_iter < 1:
            raise OptionError("max_iter", f"must be >= 1, got {self.max_iter}")
        if self.warm_start_iter < 1 and self.initial_controller is None:
            raise OptionError("warm_start_iter", "must be >= 1 without an initial_controller")
        if self.g_poles < 1:
            raise OptionError("g_poles", f"must be >= 1, got {self.g_poles}")


def _distinct_poles(poles: np.ndarray, ratio: float = 1.3) -> np.ndarray:
    """Real parts of (real) poles, dropping any within ``ratio`` of one already kept.

    Nearly coincident poles make the residue fit ill-conditioned (huge cancelling
    residues); the magnitude fits only produce real poles.
    """
    kept: list[float] = []
    for p in sorted(np.real(poles), key=lambda x: -x):
        if all(max(p / q, q / p) > ratio for q in kept):
            kept.append(float(p))
    return np.array(kept)


def _residues(w: np.ndarray, data: np.ndarray, poles: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Real residues ``r`` of ``sum_i r_i / (s - p_i)`` (real poles) fitted to ``data`` (F,)."""
    phi = (1.0 / (1j * w[:, None] - poles[None, :])) * np.sqrt(weights)[:, None]
    rhs = data * np.sqrt(weights)
    coef, *_ = np.linalg.lstsq(
        np.vstack([phi.real, phi.imag]), np.concatenate([rhs.real, rhs.imag]), rcond=None
    )
    return coef


def g_scalings(bounds: MuBounds, beta: float, opts: DGKOptions) -> list[ct.StateSpace | None]:
    """Per-block ``w_k -> [G_h; G_N]`` (SIMO, modal, shared poles), ``None`` for non-real blocks.

    ``G_h`` fits ``(1 + G^2)^-1/2`` (stable, minimum phase); ``G_N`` fits ``j G G_h`` on the
    poles of ``G_h`` plus ``g_poles`` extra real poles over the band where it matters. The
    two share their states (duplicated modes driven by the same input make SB10AD fail).
    """
    from scipy.signal import residue

    w = bounds.freq_rad_s
    assert w is not None
    g = bounds.block_g() / beta
    weights = (bounds.upper / max(bounds.upper_peak, 1e-300)) ** 2 + 1e-3
    out: list[ct.StateSpace | None] = []
    for k, blk in enumerate(bounds.structure.blocks):
        if blk.kind != "real" or not np.any(np.abs(g[:, k]) > 1e-6):
            out.append(None)
            continue
        we, he, wte = extend_flat(w, 1.0 / np.sqrt(1.0 + g[:, k] ** 2), weights)
        h = fit_magnitude_auto(
            we, he, max_order=opts.dk.max_fit_order, tol=opts.dk.fit_tol, weights=wte
        ).system
        hp = np.sort(np.abs(np.linalg.eigvals(h.A))) if h.nstates else np.zeros(0)
        if hp.size > 1 and np.min(hp[1:] / hp[:-1]) < 1.05:  # coincident corners: no modal form
            h = fit_magnitude(we, he, 0, wte).system
        target = 1j * g[:, k] * freqresp(h, w)[:, 0, 0]
        mass = np.abs(target) * weights
        cdf = np.cumsum(mass) / np.sum(mass)
        lo, hi = w[np.searchsorted(cdf, 0.02)] / 3.0, w[min(np.searchsorted(cdf, 0.98), w.size - 1)] * 3.0
        extra = -np.logspace(np.log10(lo), np.log10(hi), opts.g_poles)
        if h.nstates:
            tf = ct.ss2tf(h)
            r_h, p_h, k_h = residue(np.ravel(tf.num[0][0]), np.ravel(tf.den[0][0]))
            p_h = np.real(p_h)
            d_h = float(np.real(k_h[0])) if np.size(k_h) else 0.0
        else:
            r_h, p_h, d_h = np.zeros(0), np.zeros(0), float(h.D[0, 0])
        poles = list(p_h) + [q for q in _distinct_poles(extra) if all(max(q / x, x / q) > 1.3 for x in p_h)]
        poles_arr = np.array(poles)
        r_n = _residues(w, target, poles_arr, weights)
        n = poles_arr.size
        c = np.vstack([np.concatenate([np.real(r_h), np.zeros(n - p_h.size)]), r_n])
        out.append(ct.ss(np.diag(poles_arr), np.ones((n, 1)), c, np.array([[d_h], [0.0]])))
    return out


def augment_dg(
    problem: MuProblem, d_scales: list[ct.StateSpace], hn: list[ct.StateSpace | None], beta: float
) -> ct.StateSpace:
    """The D,G-scaled generalized plant ``P_a`` of the module docstring."""
    s = problem.structure
    pd = scale_plant(problem, d_scales)
    nw, nz, nu, ny = s.n_w, s.n_z, problem.ncon, problem.nmeas
    # J: w -> [v (to P_D's w, includes 1/beta), g (= G_N w, subtracted from z)], per channel
    chans, v_rows, g_rows = [], [], []
    row = 0
    for sys, blk in zip(hn, s.blocks, strict=True):
        for _ in range(blk.rows):
            if sys is None:
                chans.append(as_ss(np.array([[1.0 / beta], [0.0]])))
            else:
                chans.append(
                    ct.ss(
                        sys.A,
                        sys.B,
                        sys.C * np.array([[1.0 / beta], [1.0]]),
                        sys.D * np.array([[1.0 / beta], [1.0]]),
                    )
                )
            v_rows.append(row)
            g_rows.append(row + 1)
            row += 2
    j = blkdiag(*chans)
    # z-channel of each w channel (scalar blocks only carry G; full blocks give g = 0 rows)
    perm = np.zeros((nw + nz, 2 * nw))
    perm[np.arange(nw), v_rows] = 1.0
    z_of_w = np.concatenate(
        [
            np.arange(zs.start, zs.stop)[: blk.rows] if blk.is_scalar else np.full(blk.rows, -1)
            for blk, zs in zip(s.blocks, s.z_slices, strict=True)
        ]
    )
    for ch, zi in enumerate(z_of_w):
        if zi >= 0:
            perm[nw + zi, g_rows[ch]] += 1.0
    jz = ct.ss(j.A, j.B, perm @ j.C, perm @ j.D)
    front = blkdiag(jz, as_ss(np.eye(nu)))  # [w, u] -> [v, g, u]
    reorder = np.zeros((nw + nu + nz, nw + nz + nu))
    reorder[:nw, :nw] = np.eye(nw)
    reorder[nw : nw + nu, nw + nz :] = np.eye(nu)
    reorder[nw + nu :, nw : nw + nz] = np.eye(nz)
    front = ct.ss(front.A, front.B, reorder @ front.C, reorder @ front.D)  # -> [v, u, g]
    back = blkdiag(pd, as_ss(np.eye(nz)))  # [v, u, g] -> [z, y, g]
    combine = np.zeros((nz + ny, nz + ny + nz))
    combine[: nz + ny, : nz + ny] = np.eye(nz + ny)
    combine[:nz, nz + ny :] = -np.eye(nz)
    return series(series(front, back), as_ss(combine))


def dgk_iteration(problem: MuProblem, options: DGKOptions | None = None) -> SynthesisResult:
    """mu-synthesis for mixed mu by D,G-K iteration, warm-started from D-K."""
    opts = options or DGKOptions()
    w = problem.freq_rad_s if opts.dk.freq_rad_s is None else np.asarray(opts.dk.freq_rad_s, dtype=float)
    history: list[IterationRecord] = []
    if opts.initial_controller is not None:
        k = as_ss(opts.initial_controller, "initial_controller")
    else:
        warm = dk_iteration(problem, replace(opts.dk, max_iter=opts.warm_start_iter))
        if not warm.success or warm.controller is None:
            return SynthesisResult(
                False, f"D-K warm start failed: {warm.message}", None, np.inf, warm.history, None, (), "dgk"
            )
        k = warm.controller
    mu_opts = MuOptions(upper=opts.dk.mu.upper, lower=None)
    fit_opts = MuOptions(upper=replace(opts.dk.mu.upper, g_penalty=opts.g_penalty), lower=None)
    orders = block_orders(problem.structure, opts.dk.fit_order)
    best: tuple[float, ct.StateSpace, MuBounds] | None = None
    stall = 0
    gamma = float("nan")
    message = f"stopped after max_iter = {opts.max_iter} iterations"
    for it in range(0, opts.max_iter + 1):
        bounds = mu_bounds(
            freqresp(problem.closed_loop(k), w), problem.structure, freq_rad_s=w, options=mu_opts
        )
        beta = bounds.upper_peak
        history.append(
            IterationRecord(it, gamma, beta, float(bounds.peak_freq_rad_s or 0.0), int(k.nstates), ())
        )
        if best is None or beta < best[0] * (1.0 - opts.improvement_tol):
            best, stall = (beta, k, bounds), 0
        else:
            stall += 1
            if stall > opts.patience:
                message = (
                    f"stopped at iteration {it}: mixed mu peak did not improve by {opts.improvement_tol:g}"
                )
                break
        if it == opts.max_iter:
            break
        # scalings with a small G penalty: unique, smooth G; their peak certifies beta_fit
        sbounds = mu_bounds(
            freqresp(problem.closed_loop(k), w), problem.structure, freq_rad_s=w, options=fit_opts
        )
        beta_fit = sbounds.upper_peak
        d_fits = [f.system for f in fit_block_scales(sbounds, orders, opts.dk)]
        pa = augment_dg(problem, d_fits, g_scalings(sbounds, beta_fit, opts), beta_fit)
        hres = hinf_synthesis(pa, problem.nmeas, problem.ncon, replace(opts.dk.hinf, gamma_max=2.0))
        if not hres.success or hres.controller is None:
            message = f"iteration {it + 1}: H-infinity step failed: {hres.message}"
            break
        k, gamma = hres.controller, hres.gamma
    assert best is not None
    return SynthesisResult(True, message, best[1], best[0], tuple(history), best[2], (), "dgk")
