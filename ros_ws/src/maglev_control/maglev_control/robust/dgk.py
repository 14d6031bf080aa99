"""D,G-K iteration for mixed mu (Zhou & Doyle, *Essentials of Robust Control*, sec. 10.4;
Young 1996; Hata eq. (7.16)-(7.19), "not yet implemented in the application" there).

With the mixed bound's scalings at the peak ``beta`` of the current controller,
``sigma_max((D M D^-1 / beta - j G) G_h) <= 1`` with ``G_h = (I + G^2)^-1/2`` holds at every
frequency (``G = G~ / beta``, see ``upper``). Rational scalings turn the condition into the
H-infinity problem ``min_K ||F_l(P_a, K)||_inf`` with

    P_a = diag(D_z, I) P diag(D_w^-1 G_h / beta, I) - [[G_N, 0], [0, 0]],

since ``F_l(P_a, K) = D F_l(P, K) D^-1 G_h / beta - G_N``.

The G scaling is a *certificate* only if ``G_N(jw) = j G(w) G_h(jw)`` with ``G(w)`` real and
``|G_h(jw)|^2 = (1 + G(w)^2)^-1`` exactly; fitting ``G_h`` and ``G_N`` separately leaves a
non-Hermitian remainder that the H-infinity step exploits (the scaled norm drops, the mixed mu
of the new controller rises). Here ``G(w)`` is fitted as an odd real-rational function
``G(w) = sum_i c_i a_i w / (w^2 + a_i^2)`` (``jG`` is the para-skew-Hermitian
``R(s) = sum_i c_i a_i s / (a_i^2 - s^2)``), and with ``d(s) = prod (a_i^2 - s^2)``,
``q(s) = d(s) (1 + R(s))`` and ``h`` the Hurwitz spectral factor of ``q(s) q(-s)``,

    G_h = d / h,    G_N = (q - d) / h = R G_h,

both stable with shared poles, satisfy the two identities exactly (``G_h`` has zeros at
``+-a_i``; its phase is irrelevant since it multiplies the scaled matrix from the right).
Each step backtracks on the size of G (``G -> t G``, ``t`` from ``g_steps``) until the mixed
mu peak drops; the controller with the lowest mixed peak is kept.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import control as ct
import numpy as np

from maglev_control.robust.dk import (
    DKOptions,
    IterationCallback,
    IterationRecord,
    SynthesisResult,
    block_orders,
    dk_iteration,
    fit_block_scales,
    scale_plant,
)
from maglev_control.robust.errors import OptionError
from maglev_control.robust.hinf import hinf_synthesis
from maglev_control.robust.mussv import MuBounds, MuOptions, mu_bounds
from maglev_control.robust.problems import MuProblem
from maglev_control.robust.systems import as_ss, blkdiag, freqresp, series


@dataclass(frozen=True)
class DGKOptions:
    """Options of ``dgk_iteration``: ``dk`` configures the D fits, the H-infinity step and
    the D-K warm start; ``warm_start_iter`` D-K iterations run first unless
    ``initial_controller`` is given; ``g_poles`` corner frequencies ``a_i`` (rad/s, log-spaced
    over the band where G matters) of the odd rational G fit (``2 g_poles`` states per real
    block); ``g_ridge`` the relative ridge of that fit; ``g_steps`` the backtracking factors
    ``t`` of ``G -> t G`` tried in order until the mixed peak drops (0 = D scaling only)."""

    max_iter: int = 6
    dk: DKOptions = field(default_factory=DKOptions)
    warm_start_iter: int = 6
    initial_controller: ct.StateSpace | None = None
    g_poles: int = 4
    g_penalty: float = 1e-3
    g_ridge: float = 1e-4
    g_steps: tuple[float, ...] = (1.0, 0.5, 0.25)
    improvement_tol: float = 2e-3
    patience: int = 1

    def __post_init__(self) -> None:
        if self.max_iter < 1:
            raise OptionError("max_iter", f"must be >= 1, got {self.max_iter}")
        if self.warm_start_iter < 1 and self.initial_controller is None:
            raise OptionError("warm_start_iter", "must be >= 1 without an initial_controller")
        if self.g_poles < 1:
            raise OptionError("g_poles", f"must be >= 1, got {self.g_poles}")
        if not self.g_steps or any(not (0.0 <= t <= 1.0) for t in self.g_steps):
            raise OptionError("g_steps", f"needs factors in [0, 1], got {self.g_steps}")
        if self.g_ridge < 0:
            raise OptionError("g_ridge", f"must be >= 0, got {self.g_ridge}")


def odd_basis(freq_rad_s: np.ndarray, corners_rad_s: np.ndarray) -> np.ndarray:
    """``a_i w / (w^2 + a_i^2)`` (F, n): the basis of the odd rational G fit (peak 1/2 at ``a_i``)."""
    w = np.asarray(freq_rad_s, dtype=float)[:, None]
    a = np.asarray(corners_rad_s, dtype=float)[None, :]
    return w * a / (w**2 + a**2)


def g_pair(corners_rad_s: np.ndarray, coef: np.ndarray) -> ct.StateSpace:
    """``w -> [G_h; G_N]`` (SIMO, 2n states) for ``G(w) = odd_basis(w, a) @ coef``.

    ``|G_h(jw)| = (1 + G^2)^-1/2`` and ``G_N(jw) = j G(w) G_h(jw)`` hold exactly (module
    docstring); poles are the Hurwitz roots of ``q(s) q(-s)``, realised in modal real form.
    """
    a = np.asarray(corners_rad_s, dtype=float)
    c = np.asarray(coef, dtype=float)
    w0 = float(np.exp(np.mean(np.log(a))))
    an, n = a / w0, a.size
    # R(s') (s' = s / w0) = sum_i (c_i / 2) (-a_i / (s' - a_i) - a_i / (s' + a_i)); zeros of 1 + R
    poles_r = np.concatenate([an, -an])
    c_r = np.concatenate([-c * an / 2.0, -c * an / 2.0])
    r = np.linalg.eigvals(np.diag(poles_r) - np.ones((2 * n, 1)) @ c_r[None, :])
    rho = np.where(r.real < 0, r, -r)  # h(s) h(-s) = q(s) q(-s)
    sign = (-1.0) ** n  # d and q have leading coefficient (-1)^n, h is monic

    def d_of(s: np.ndarray) -> np.ndarray:
        return sign * np.prod(s[:, None] ** 2 - an[None, :] ** 2, axis=1)

    def q_of(s: np.ndarray) -> np.ndarray:
        return sign * np.prod(s[:, None] - r[None, :], axis=1)

    dh = np.array([np.prod(np.delete(rho, k) - rho[k]) * (-1.0) ** (rho.size - 1) for k in range(rho.size)])
    # residues at rho_k of d / h and (q - d) / h
    res_h, res_n = d_of(rho) / dh, (q_of(rho) - d_of(rho)) / dh
    blocks_a, b_col, c_rows = [], [], []
    used = np.zeros(rho.size, dtype=bool)
    for k, p in enumerate(rho):
        if used[k]:
            continue
        used[k] = True
        if abs(p.imag) <= 1e-9 * abs(p):
            blocks_a.append(np.array([[p.real]]))
            b_col.append([1.0])
            c_rows.append([[res_h[k].real], [res_n[k].real]])
            continue
        j = int(np.argmin(np.abs(rho - np.conj(p)) + used * 1e300))
        used[j] = True
        if p.imag < 0:
            k = j
            p = rho[k]
        # r/(s-p) + conj(r)/(s-conj p) with B = [0; 1]: C = [-2 Im r, 2 Re r] for A2 below
        blocks_a.append(np.array([[p.real, p.imag], [-p.imag, p.real]]))
        b_col.append([0.0, 1.0])
        c_rows.append([[-2 * x.imag, 2 * x.real] for x in (res_h[k], res_n[k])])
    a_mat = np.zeros((rho.size, rho.size))
    row = 0
    for blk in blocks_a:
        m = blk.shape[0]
        a_mat[row : row + m, row : row + m] = blk
        row += m
    b_mat = np.concatenate(b_col).reshape(-1, 1)
    c_mat = np.hstack([np.array(x) for x in c_rows])
    return ct.ss(w0 * a_mat, w0 * b_mat, c_mat, np.array([[sign], [0.0]]))


def _corners(w: np.ndarray, g: np.ndarray, weights: np.ndarray, n: int) -> np.ndarray:
    """``n`` log-spaced corners over the band holding 2..98 % of the weighted ``|G|`` mass."""
    mass = np.abs(g) * weights
    cdf = np.cumsum(mass) / np.sum(mass)
    lo = w[np.searchsorted(cdf, 0.02)]
    hi = w[min(int(np.searchsorted(cdf, 0.98)), w.size - 1)]
    return np.logspace(np.log10(lo), np.log10(max(hi, 1.01 * lo)), n)


def fit_g(
    freq_rad_s: np.ndarray, g: np.ndarray, weights: np.ndarray, n_poles: int, ridge: float
) -> tuple[np.ndarray, np.ndarray]:
    """Corners (n,) and coefficients (n,) of the odd rational fit of real ``g`` (F,)."""
    a = _corners(freq_rad_s, g, weights, n_poles)
    phi = odd_basis(freq_rad_s, a) * np.sqrt(weights)[:, None]
    lhs = np.vstack([phi, np.sqrt(ridge * np.sum(phi**2) / a.size) * np.eye(a.size)])
    rhs = np.concatenate([g * np.sqrt(weights), np.zeros(a.size)])
    coef, *_ = np.linalg.lstsq(lhs, rhs, rcond=None)
    return a, coef


def g_scalings(
    bounds: MuBounds, beta: float, opts: DGKOptions, scale: float = 1.0
) -> list[ct.StateSpace | None]:
    """Per-block ``w_k -> [G_h; G_N]`` for ``scale * G~ / beta`` (``None`` for non-real blocks)."""
    w = bounds.freq_rad_s
    assert w is not None
    g = bounds.block_g() / beta
    weights = (bounds.upper / max(bounds.upper_peak, 1e-300)) ** 2 + 1e-3
    out: list[ct.StateSpace | None] = []
    for k, blk in enumerate(bounds.structure.blocks):
        if blk.kind != "real" or scale == 0.0 or not np.any(np.abs(g[:, k]) > 1e-6):
            out.append(None)
            continue
        a, coef = fit_g(w, g[:, k], weights, opts.g_poles, opts.g_ridge)
        out.append(g_pair(a, scale * coef))
    return out


def scaled_response(
    m: np.ndarray,
    problem: MuProblem,
    d_scales: list[ct.StateSpace],
    hn: list[ct.StateSpace | None],
    beta: float,
    freq_rad_s: np.ndarray,
) -> np.ndarray:
    """``D M D^-1 G_h / beta - G_N`` (F, n_z, n_w) for the closed loop ``m`` (F, n_z, n_w).

    This is ``F_l(P_a, K)`` on the grid; its largest singular value is the pointwise
    condition the scalings certify (<= 1 means mixed mu <= beta there).
    """
    s = problem.structure
    dw = np.ones((freq_rad_s.size, s.n_w), dtype=complex)
    dz = np.ones((freq_rad_s.size, s.n_z), dtype=complex)
    gh = np.ones((freq_rad_s.size, s.n_w), dtype=complex)
    gn = np.zeros((freq_rad_s.size, s.n_w), dtype=complex)
    for d, h, ws, zs in zip(d_scales, hn, s.w_slices, s.z_slices, strict=True):
        dv = freqresp(d, freq_rad_s)[:, 0, 0]
        dw[:, ws], dz[:, zs] = dv[:, None], dv[:, None]
        if h is not None:
            r = freqresp(h, freq_rad_s)[:, :, 0]
            gh[:, ws], gn[:, ws] = r[:, :1], r[:, 1:]
    out = dz[:, :, None] * m / dw[:, None, :] * gh[:, None, :] / beta
    z_of_w = [zs.start + i for blk, zs in zip(s.blocks, s.z_slices, strict=True) for i in range(blk.rows)]
    out[:, z_of_w, np.arange(s.n_w)] -= gn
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
                scale = np.array([[1.0 / beta], [1.0]])
                chans.append(ct.ss(sys.A, sys.B, sys.C * scale, sys.D * scale))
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


def _mixed_bounds(problem: MuProblem, k: ct.StateSpace, w: np.ndarray, opts: MuOptions) -> MuBounds:
    return mu_bounds(freqresp(problem.closed_loop(k), w), problem.structure, freq_rad_s=w, options=opts)


def dgk_iteration(
    problem: MuProblem, options: DGKOptions | None = None, *, callback: IterationCallback | None = None
) -> SynthesisResult:
    """mu-synthesis for mixed mu by D,G-K iteration, warm-started from D-K.

    Every step fits D and G to the mixed bound of the current controller, solves the
    H-infinity problem of ``augment_dg`` and accepts the new controller only if its mixed
    peak drops by ``improvement_tol``; otherwise it retries with G scaled by the next factor
    of ``g_steps``. ``history`` holds the accepted controllers' mixed peaks (``gamma`` is the
    achieved scaled H-infinity norm of that step); the message lists the G factors used.
    ``callback(record, max_iter)`` sees the warm start's D-K records, then each accepted step's.
    """
    opts = options or DGKOptions()
    w = problem.freq_rad_s if opts.dk.freq_rad_s is None else np.asarray(opts.dk.freq_rad_s, dtype=float)
    history: list[IterationRecord] = []
    if opts.initial_controller is not None:
        k = as_ss(opts.initial_controller, "initial_controller")
    else:
        warm = dk_iteration(problem, replace(opts.dk, max_iter=opts.warm_start_iter), callback=callback)
        if not warm.success or warm.controller is None:
            return SynthesisResult(
                False, f"D-K warm start failed: {warm.message}", None, np.inf, warm.history, None, (), "dgk"
            )
        k = warm.controller
    mu_opts = MuOptions(upper=opts.dk.mu.upper, lower=None)
    fit_opts = MuOptions(upper=replace(opts.dk.mu.upper, g_penalty=opts.g_penalty), lower=None)
    orders = block_orders(problem.structure, opts.dk.fit_order)
    bounds = _mixed_bounds(problem, k, w, mu_opts)
    history.append(
        IterationRecord(
            0, float("nan"), bounds.upper_peak, float(bounds.peak_freq_rad_s or 0.0), int(k.nstates), ()
        )
    )
    steps: list[str] = []
    message = f"stopped after max_iter = {opts.max_iter} iterations"
    for it in range(1, opts.max_iter + 1):
        m = freqresp(problem.closed_loop(k), w)
        sbounds = mu_bounds(m, problem.structure, freq_rad_s=w, options=fit_opts)
        beta_fit = sbounds.upper_peak
        fits = fit_block_scales(sbounds, orders, opts.dk)
        d_fits = [f.system for f in fits]
        accepted = None
        for t in opts.g_steps:
            hn = g_scalings(sbounds, beta_fit, opts, t)
            gamma_old = float(
                np.max(
                    np.linalg.norm(scaled_response(m, problem, d_fits, hn, beta_fit, w), ord=2, axis=(1, 2))
                )
            )
            pa = augment_dg(problem, d_fits, hn, beta_fit)
            hopts = replace(opts.dk.hinf, gamma_max=min(max(2.0, 1.5 * gamma_old), opts.dk.hinf.gamma_cap))
            hres = hinf_synthesis(pa, problem.nmeas, problem.ncon, hopts)
            if not hres.success or hres.controller is None:
                continue
            nb = _mixed_bounds(problem, hres.controller, w, mu_opts)
            if nb.upper_peak < bounds.upper_peak * (1.0 - opts.improvement_tol):
                accepted = (t, hres, nb, gamma_old)
                break
        if accepted is None:
            message = (
                f"stopped at iteration {it}: no G factor in {opts.g_steps} lowered the mixed mu peak "
                f"by {opts.improvement_tol:g}"
            )
            break
        t, hres, bounds, gamma_old = accepted
        assert hres.controller is not None
        k = hres.controller
        steps.append(f"t={t:g} (scaled norm {gamma_old:.3f} -> {hres.gamma:.3f})")
        history.append(
            IterationRecord(
                it,
                hres.gamma,
                bounds.upper_peak,
                float(bounds.peak_freq_rad_s or 0.0),
                int(k.nstates),
                tuple(f.order for f in fits),
            )
        )
        if callback is not None:
            callback(history[-1], opts.max_iter)
    if steps:
        message += "; steps: " + ", ".join(steps)
    return SynthesisResult(True, message, k, bounds.upper_peak, tuple(history), bounds, (), "dgk")
