"""Mixed real/complex mu upper bound with D and G scalings, batched over frequency.

The bound (Fan, Tits & Doyle 1991; the form used by Young, Newlin & Doyle 1992): ``beta``
bounds ``mu_Delta(M)`` if Hermitian ``D_z, D_w > 0`` commuting with ``Delta`` and a
Hermitian ``G`` (non-zero only on the real blocks) satisfy

    M^H D_z M + j (G M - M^H G^H) <= beta^2 D_w.

We write ``D_w = L_w L_w^H``, ``D_z = L_z L_z^H`` (block lower-triangular factors with a
log-parametrised positive diagonal, one block normalised to 1) and ``G = L_w G~ L_z^H``;
with ``N = L_z^H M L_w^-H`` the smallest ``beta`` for fixed scalings is

    beta^2 = lambda_max( N^H N + j (G~ N - N^H G~^H) ),

and the bound is that minimised over the scalings. ``G~ / beta`` is Young's ``G`` in
``sigma_max((N / beta - j G)(I + G^2)^-1/2) <= 1``. The minimisation is a quasi-Newton
(BFGS) descent on a soft-max smoothing of ``lambda_max`` whose temperature is lowered in
stages, run on all frequencies at once. Whatever the optimiser does, the returned value is
``lambda_max`` evaluated at the returned scalings, so it is always a valid upper bound;
only its tightness depends on convergence.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from maglev_control.robust.blocks import BlockStructure
from maglev_control.robust.errors import OptionError


@dataclass(frozen=True)
class UpperBoundOptions:
    """Options of ``mu_upper_bound``.

    ``smoothing`` lists the soft-max temperatures (relative to the initial
    ``beta^2``) of the successive BFGS stages; ``max_iter`` bounds each stage;
    ``tol`` is the relative decrease below which a frequency counts as converged;
    ``use_g=False`` drops the G scaling (then real blocks are bounded as complex);
    ``g_penalty > 0`` adds ``g_penalty * ||G~ / beta_0||^2`` to the objective, trading a
    slightly larger (still valid) bound for small, smoothly varying G scalings (what a
    D,G-K fit needs: G is not unique where the bound is not critical).
    """

    max_iter: int = 120
    smoothing: tuple[float, ...] = (3e-3, 3e-5)
    tol: float = 1e-9
    use_g: bool = True
    g_penalty: float = 0.0

    def __post_init__(self) -> None:
        if self.max_iter < 1:
            raise OptionError("max_iter", f"must be >= 1, got {self.max_iter}")
        if not self.smoothing or any(not (0.0 < t < 1.0) for t in self.smoothing):
            raise OptionError("smoothing", f"needs temperatures in (0, 1), got {self.smoothing}")
        if not (0.0 < self.tol < 1e-2):
            raise OptionError("tol", f"must be in (0, 1e-2), got {self.tol}")
        if not (0.0 <= self.g_penalty < 1.0):
            raise OptionError("g_penalty", f"must be in [0, 1), got {self.g_penalty}")


@dataclass(frozen=True)
class UpperBound:
    """Upper bound per frequency and the scalings that certify it.

    Shapes (``F`` frequencies): ``upper`` (F,); ``l_w`` (F, n_w, n_w); ``l_z``
    (F, n_z, n_z); ``g_tilde`` (F, n_w, n_z). ``d_w = l_w l_w^H``, ``d_z = l_z l_z^H``
    and ``g = l_w g_tilde l_z^H`` satisfy the LMI of the module docstring with
    ``beta = upper`` (up to rounding).
    """

    upper: np.ndarray
    l_w: np.ndarray
    l_z: np.ndarray
    g_tilde: np.ndarray
    iterations: int
    converged: np.ndarray

    @property
    def d_w(self) -> np.ndarray:
        return self.l_w @ _h(self.l_w)

    @property
    def d_z(self) -> np.ndarray:
        return self.l_z @ _h(self.l_z)

    @property
    def g(self) -> np.ndarray:
        return self.l_w @ self.g_tilde @ _h(self.l_z)

    def scaled(self, m: np.ndarray) -> np.ndarray:
        """The D-scaled matrix ``L_z^H M L_w^-H`` (F, n_z, n_w)."""
        return _h(self.l_z) @ m @ _h(np.linalg.inv(self.l_w))


def _h(a: np.ndarray) -> np.ndarray:
    return np.conj(np.swapaxes(a, -1, -2))


class _Scalings:
    """Parameter vector <-> (L_w, L_z, G~) for one block structure."""

    def __init__(self, structure: BlockStructure, use_g: bool) -> None:
        self.nw, self.nz = structure.n_w, structure.n_z
        diag_w: list[tuple[int, int]] = []  # (position, param) ; param -1 = fixed log 0
        diag_z: list[tuple[int, int]] = []
        lin_w: list[tuple[int, int, int, complex]] = []  # (i, j, param, coef)
        lin_z: list[tuple[int, int, int, complex]] = []
        lin_g: list[tuple[int, int, int, complex]] = []
        n_par = 0
        nblk = len(structure.blocks)
        self.block_ell: list[list[int]] = []  # log-diagonal parameters of each block
        for k, (blk, ws, zs) in enumerate(
            zip(structure.blocks, structure.w_slices, structure.z_slices, strict=True)
        ):
            normalise = k == nblk - 1
            if blk.kind == "full":
                par = -1 if normalise else n_par
                n_par += 0 if normalise else 1
                self.block_ell.append([] if normalise else [par])
                diag_w += [(i, par) for i in range(ws.start, ws.stop)]
                diag_z += [(i, par) for i in range(zs.start, zs.stop)]
                continue
            r = blk.rows
            self.block_ell.append([])
            for i in range(r):
                par = -1 if (normalise and i == 0) else n_par
                n_par += 0 if par == -1 else 1
                if par >= 0:
                    self.block_ell[-1].append(par)
                diag_w.append((ws.start + i, par))
                diag_z.append((zs.start + i, par))
            for i in range(r):
                for j in range(i):
                    for coef in (1.0, 1j):
                        lin_w.append((ws.start + i, ws.start + j, n_par, coef))
                        lin_z.append((zs.start + i, zs.start + j, n_par, coef))
                        n_par += 1
            if blk.kind == "real" and use_g:
                for i in range(r):
                    lin_g.append((ws.start + i, zs.start + i, n_par, 1.0))
                    n_par += 1
                for i in range(r):
                    for j in range(i):
                        lin_g.append((ws.start + i, zs.start + j, n_par, 1.0))
                        lin_g.append((ws.start + j, zs.start + i, n_par, 1.0))
                        lin_g.append((ws.start + i, zs.start + j, n_par + 1, 1j))
                        lin_g.append((ws.start + j, zs.start + i, n_par + 1, -1j))
                        n_par += 2
        self.n_par = n_par
        self.g_params = np.array(sorted({par for _, _, par, _ in lin_g}), dtype=int)
        self.diagonal = not lin_w  # all L factors diagonal: cheap inverses
        self.diag_w = np.array(diag_w, dtype=int).reshape(-1, 2)
        self.diag_z = np.array(diag_z, dtype=int).reshape(-1, 2)
        self.lin = {name: _lin_arrays(lst) for name, lst in (("w", lin_w), ("z", lin_z), ("g", lin_g))}

    def theta_of(self, ub: UpperBound) -> np.ndarray:
        """Parameters reproducing ``ub``'s D scalings (``G`` parameters, if any, are 0)."""
        f = ub.l_w.shape[0]
        theta = np.zeros((f, self.n_par + 1))
        for pos, par in self.diag_w:
            if par >= 0:
                theta[:, par] = np.log(np.real(ub.l_w[:, pos, pos]))
        i, j, par, coef = self.lin["w"]
        for ii, jj, pp, cc in zip(i, j, par, coef, strict=True):
            val = ub.l_w[:, ii, jj]
            theta[:, pp] = np.real(val) if cc == 1.0 else np.imag(val)
        return theta[:, :-1]

    # -- parameters -> matrices -----------------------------------------------------------
    def build(self, theta: np.ndarray, gscale: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(L_w, L_z, G~)`` for parameters ``theta`` (F, n_par); ``G~`` is scaled by ``gscale`` (F,)."""
        f = theta.shape[0]
        ext = np.concatenate([theta, np.zeros((f, 1))], axis=1)  # index -1 -> 0
        lw = np.zeros((f, self.nw, self.nw), dtype=complex)
        lz = np.zeros((f, self.nz, self.nz), dtype=complex)
        gt = np.zeros((f, self.nw, self.nz), dtype=complex)
        lw[:, self.diag_w[:, 0], self.diag_w[:, 0]] = np.exp(ext[:, self.diag_w[:, 1]])
        lz[:, self.diag_z[:, 0], self.diag_z[:, 0]] = np.exp(ext[:, self.diag_z[:, 1]])
        for name, mat in (("w", lw), ("z", lz), ("g", gt)):
            i, j, par, coef = self.lin[name]
            if i.size:
                # numpy's stubs take only integer arrays as ufunc.at indices, not a tuple with slices
                np.add.at(mat, (slice(None), i, j), ext[:, par] * coef)  # type: ignore[arg-type]
        gt *= gscale[:, None, None]
        return lw, lz, gt

    def gradient(
        self,
        theta: np.ndarray,
        gscale: np.ndarray,
        lw: np.ndarray,
        lz: np.ndarray,
        kw: np.ndarray,
        kz: np.ndarray,
        kg: np.ndarray,
    ) -> np.ndarray:
        """d lambda / d theta from the coefficient matrices ``K`` (d lambda = 2 Re sum K dL)."""
        f = theta.shape[0]
        grad = np.zeros((f, self.n_par + 1))
        dw, dz = self.diag_w, self.diag_z
        np.add.at(
            grad,
            (slice(None), dw[:, 1]),  # type: ignore[arg-type]  # see build(): numpy stub gap
            2.0 * np.real(lw[:, dw[:, 0], dw[:, 0]] * kw[:, dw[:, 0], dw[:, 0]]),
        )
        np.add.at(
            grad,
            (slice(None), dz[:, 1]),  # type: ignore[arg-type]  # see build(): numpy stub gap
            2.0 * np.real(lz[:, dz[:, 0], dz[:, 0]] * kz[:, dz[:, 0], dz[:, 0]]),
        )
        for name, kmat in (("w", kw), ("z", kz), ("g", kg * gscale[:, None, None])):
            i, j, par, coef = self.lin[name]
            if i.size:
                np.add.at(grad, (slice(None), par), 2.0 * np.real(coef * kmat[:, i, j]))  # type: ignore[arg-type]
        return grad[:, :-1]


def _lin_arrays(lst: list[tuple[int, int, int, complex]]) -> tuple[np.ndarray, ...]:
    if not lst:
        e = np.zeros(0, dtype=int)
        return e, e, e, np.zeros(0, dtype=complex)
    i, j, par, coef = zip(*lst, strict=True)
    return np.array(i), np.array(j), np.array(par), np.array(coef, dtype=complex)


def _evaluate(
    sc: _Scalings, m: np.ndarray, theta: np.ndarray, temp: np.ndarray, gscale: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed objective, its gradient and the exact ``lambda_max`` at ``theta``."""
    lw, lz, gt = sc.build(theta, gscale)
    if sc.diagonal:
        dw = np.real(np.diagonal(lw, axis1=1, axis2=2))
        dz = np.real(np.diagonal(lz, axis1=1, axis2=2))
        n = dz[:, :, None] * m / dw[:, None, :]
    else:
        lw_inv, lz_inv = np.linalg.inv(lw), np.linalg.inv(lz)
        n = _h(lz) @ m @ _h(lw_inv)
    nh = _h(n)
    c = nh @ n + 1j * (gt @ n - nh @ _h(gt))
    c = 0.5 * (c + _h(c))
    lam, v = np.linalg.eigh(c)
    lmax = lam[:, -1]
    z = (lam - lmax[:, None]) / temp[:, None]
    ez = np.exp(z)
    s = ez.sum(axis=1)
    wts = (ez / s[:, None])[:, None, :]
    fval = lmax + temp * np.log(s)
    pm = n @ v
    r = pm - 1j * (_h(gt) @ v)
    if sc.diagonal:
        a = pm / dz[:, :, None]
        bv = v / dw[:, :, None]
    else:
        a = _h(lz_inv) @ pm
        bv = _h(lw_inv) @ v
    cc = nh @ r
    kz = np.swapaxes((r * wts) @ _h(a), -1, -2)
    kw = -np.swapaxes((cc * wts) @ _h(bv), -1, -2)
    kg = 1j * np.swapaxes((pm * wts) @ _h(v), -1, -2)
    grad = sc.gradient(theta, gscale, lw, lz, kw, kz, kg)
    return fval, grad, lmax


def _perron_start(structure: BlockStructure, sc: _Scalings, m: np.ndarray) -> np.ndarray:
    """Log-scalings from the Perron vectors of the matrix of block norms (Osborne-like)."""
    f = m.shape[0]
    nb = len(structure.blocks)
    bn = np.empty((f, nb, nb))
    for k, zs in enumerate(structure.z_slices):
        for l_, ws in enumerate(structure.w_slices):
            bn[:, k, l_] = np.linalg.norm(m[:, zs, ws], axis=(1, 2))
    scale = np.max(bn, axis=(1, 2), keepdims=True)
    bn = bn / np.where(scale > 0, scale, 1.0) + 1e-9
    x = np.ones((f, nb))
    y = np.ones((f, nb))
    for _ in range(60):
        x = np.einsum("fkl,fl->fk", bn, x)
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        y = np.einsum("flk,fl->fk", bn, y)
        y /= np.linalg.norm(y, axis=1, keepdims=True)
    logd = 0.5 * (np.log(y) - np.log(x))
    logd = np.clip(logd - logd[:, -1:], -40.0, 40.0)
    theta = np.zeros((f, sc.n_par))
    for k, pars in enumerate(sc.block_ell):
        for par in pars:
            theta[:, par] = logd[:, k]
    return theta


def mu_upper_bound(
    m: np.ndarray, structure: BlockStructure, options: UpperBoundOptions | None = None
) -> UpperBound:
    """Mixed mu upper bound of ``m`` (``(n_z, n_w)`` or ``(F, n_z, n_w)``) per frequency.

    Returns an ``UpperBound`` with the bound (F,) and its D, G scalings. Real blocks are
    treated as real (G scalings) unless ``options.use_g`` is False.
    """
    opts = options or UpperBoundOptions()
    m = structure.check_matrix(m)
    f = m.shape[0]
    sc = _Scalings(structure, opts.use_g)
    use_g = sc.g_params.size > 0
    if use_g:
        # D first (the complex bound, a cheaper and better-conditioned problem), then D and G
        # from there: the mixed bound can then never come out above the complex one
        d_only = mu_upper_bound(m, structure, replace(opts, use_g=False))
        theta = np.zeros((f, sc.n_par))
        d_params = np.setdiff1d(np.arange(sc.n_par), sc.g_params)
        theta[:, d_params] = _Scalings(structure, False).theta_of(d_only)
    else:
        theta = _perron_start(structure, sc, m)
    zero = np.max(np.abs(m), axis=(1, 2)) == 0.0
    _, _, lam0 = _evaluate(sc, m, theta, np.ones(f), np.ones(f))
    scale = np.where(lam0 > 0, lam0, 1.0)
    gscale = np.sqrt(scale)
    best_lam, best_theta = lam0.copy(), theta.copy()
    best_key = lam0 / scale
    converged = np.zeros(f, dtype=bool)
    total_iter = 0
    for tau in opts.smoothing:
        temp = tau * scale
        theta, its, conv = _bfgs(
            sc,
            m,
            best_theta.copy(),
            temp,
            scale,
            gscale,
            opts,
            best_lam,
            best_theta,
            best_key,
            done=zero | (best_lam <= 0),
        )
        total_iter += its
        converged = conv
    upper = np.sqrt(np.maximum(best_lam, 0.0))
    upper[zero] = 0.0
    lw, lz, gt = sc.build(best_theta, gscale)
    return UpperBound(upper=upper, l_w=lw, l_z=lz, g_tilde=gt, iterations=total_iter, converged=converged)


def _bfgs(
    sc: _Scalings,
    m: np.ndarray,
    theta: np.ndarray,
    temp: np.ndarray,
    scale: np.ndarray,
    gscale: np.ndarray,
    opts: UpperBoundOptions,
    best_lam: np.ndarray,
    best_theta: np.ndarray,
    best_key: np.ndarray,
    done: np.ndarray,
) -> tuple[np.ndarray, int, np.ndarray]:
    """Batched BFGS on ``f / scale`` (+ G penalty); updates the ``best_*`` arrays in place."""
    f, p = theta.shape
    if p == 0:
        return theta, 0, np.ones(f, dtype=bool)
    gpen, gp = opts.g_penalty, sc.g_params

    def objective(
        mm: np.ndarray, th: np.ndarray, tt: np.ndarray, gs: np.ndarray, sc_: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        fv, gr, lm = _evaluate(sc, mm, th, tt, gs)
        fv, gr = fv / sc_, gr / sc_[:, None]
        key = lm / sc_
        if gpen > 0 and gp.size:
            pen = gpen * np.sum(th[:, gp] ** 2, axis=1)
            fv, key = fv + pen, key + pen
            gr[:, gp] += 2.0 * gpen * th[:, gp]
        return fv, gr, lm, key

    fval, grad, _, _ = objective(m, theta, temp, gscale, scale)
    hinv = np.broadcast_to(np.eye(p), (f, p, p)).copy()
    active = ~done
    its = 0
    for its in range(1, opts.max_iter + 1):  # noqa: B007 - its is reported
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        g = grad[idx]
        d = -np.einsum("fij,fj->fi", hinv[idx], g)
        gd = np.einsum("fi,fi->f", g, d)
        bad = gd >= 0
        if np.any(bad):
            d[bad] = -g[bad]
            gd[bad] = -np.einsum("fi,fi->f", g[bad], g[bad])
            hinv[idx[bad]] = np.eye(p)
        # cap the step (log-scalings move by at most a factor e^3 per iteration)
        step = np.minimum(1.0, 3.0 / np.maximum(np.max(np.abs(d), axis=1), 1e-300))
        accepted = np.zeros(idx.size, dtype=bool)
        new_theta = theta[idx].copy()
        new_f, new_g = fval[idx].copy(), g.copy()
        for _ in range(12):
            todo = np.flatnonzero(~accepted)
            if todo.size == 0:
                break
            cand = theta[idx[todo]] + step[todo, None] * d[todo]
            sel = idx[todo]
            fc, gc, lc, kc = objective(m[sel], cand, temp[sel], gscale[sel], scale[sel])
            better = kc < best_key[sel]
            best_key[sel[better]] = kc[better]
            best_lam[sel[better]] = lc[better]
            best_theta[sel[better]] = cand[better]
            ok = np.isfinite(fc) & (fc <= fval[idx[todo]] + 1e-4 * step[todo] * gd[todo])
            acc = todo[ok]
            accepted[acc] = True
            new_theta[acc], new_f[acc], new_g[acc] = cand[ok], fc[ok], gc[ok]
            step[todo[~ok]] *= 0.25
        # BFGS update where a step was taken
        s = new_theta - theta[idx]
        yv = new_g - g
        sy = np.einsum("fi,fi->f", s, yv)
        upd = accepted & (sy > 1e-14)
        if np.any(upd):
            u = np.flatnonzero(upd)
            hi = hinv[idx[u]]
            rho = 1.0 / sy[u]
            eye = np.eye(p)[None]
            left = eye - rho[:, None, None] * s[u][:, :, None] * yv[u][:, None, :]
            right = eye - rho[:, None, None] * yv[u][:, :, None] * s[u][:, None, :]
            hinv[idx[u]] = left @ hi @ right + rho[:, None, None] * s[u][:, :, None] * s[u][:, None, :]
        decrease = fval[idx] - new_f
        theta[idx], fval[idx], grad[idx] = new_theta, new_f, new_g
        stop = ~accepted | (decrease <= opts.tol * np.maximum(np.abs(new_f), 1e-300))
        stop |= best_lam[idx] <= 0.0
        active[idx[stop]] = False
    return theta, its, ~active
