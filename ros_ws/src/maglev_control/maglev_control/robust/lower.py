"""mu lower bounds with the perturbation that achieves them, batched over frequency.

``mu_Delta(M) = max over Q in the unit ball of Delta of rho_R(M Q)`` (Young & Doyle): any
``Q`` and any real eigenvalue ``lam > 0`` of ``M Q`` (any eigenvalue if every block is
complex, after a phase rotation) give ``Delta = Q / lam`` with ``det(I - M Delta) = 0``,
hence ``mu >= 1 / max_k sigma_max(Delta_k)``. Every bound returned here is certified
that way: the achieving ``Delta`` is returned and ``det(I - M Delta)`` can be checked.

Two stages:

1. a power iteration for the complex problem (real blocks treated as complex): right and
   left power steps on ``M Q`` alternate with re-aligning each block of ``Q`` to the
   first-order ascent direction of ``|lambda|`` (the fixed point is the Packard-Doyle
   alignment condition); started from the singular vectors of the D,G-scaled matrix of
   the upper bound and from random vectors;
2. for structures with real blocks, a constrained ascent on the real parameters
   ``s in [-1, 1]`` and the phases of the complex blocks: Newton steps keep the tracked
   eigenvalue of ``M Q`` on the real axis while a projected gradient step increases it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maglev_control.robust.blocks import BlockStructure
from maglev_control.robust.errors import OptionError


@dataclass(frozen=True)
class LowerBoundOptions:
    """Options of ``mu_lower_bound``: iteration counts and the seed of the random starts.

    ``tight_rtol``: given the upper bound, a frequency whose certified lower bound is within
    this relative distance of it gets no further mixed-stage starts (it cannot improve by more).
    """

    power_iter: int = 60
    random_starts: int = 3
    mixed_iter: int = 40
    seed: int = 0
    tight_rtol: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("power_iter", "mixed_iter"):
            if getattr(self, name) < 1:
                raise OptionError(name, f"must be >= 1, got {getattr(self, name)}")
        if not 0.0 <= self.tight_rtol < 1.0:
            raise OptionError("tight_rtol", f"must be in [0, 1), got {self.tight_rtol}")
        if self.random_starts < 0:
            raise OptionError("random_starts", f"must be >= 0, got {self.random_starts}")


@dataclass(frozen=True)
class LowerBound:
    """Lower bound per frequency and the achieving perturbation.

    ``lower`` (F,); ``delta`` (F, n_w, n_z) with ``det(I - M delta) ~ 0`` and
    ``max_k sigma_max(delta_k) = 1 / lower`` (zero where ``lower == 0``);
    ``residual`` (F,) is ``sigma_min(I - M delta)``.
    """

    lower: np.ndarray
    delta: np.ndarray
    residual: np.ndarray


def _h(a: np.ndarray) -> np.ndarray:
    return np.conj(np.swapaxes(a, -1, -2))


def _unit(v: np.ndarray) -> np.ndarray:
    nrm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(nrm > 0, nrm, 1.0)


def _align(structure: BlockStructure, v: np.ndarray, u: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Unit-norm ``Q`` maximising ``Re(e^-j phase sum_k v_k^H Q_k u_k)`` (all blocks complex).

    ``v`` (F, n_w), ``u`` (F, n_z), ``phase`` (F,); returns ``Q`` (F, n_w, n_z).
    """
    f = v.shape[0]
    q = np.zeros((f, structure.n_w, structure.n_z), dtype=complex)
    rot = np.exp(1j * phase)
    for blk, ws, zs in zip(structure.blocks, structure.w_slices, structure.z_slices, strict=True):
        vk, uk = v[:, ws], u[:, zs]
        if blk.kind == "full":
            q[:, ws, zs] = rot[:, None, None] * _unit(vk)[:, :, None] * np.conj(_unit(uk))[:, None, :]
        else:
            c = np.einsum("fi,fi->f", np.conj(vk), uk)
            ph = np.where(np.abs(c) > 0, np.conj(c) / np.where(np.abs(c) > 0, np.abs(c), 1.0), 1.0)
            q[:, ws, zs] = (rot * ph)[:, None, None] * np.eye(blk.rows)
    return q


def _power(m: np.ndarray, structure: BlockStructure, x: np.ndarray, y: np.ndarray, iters: int) -> np.ndarray:
    """Alternate power steps and block alignment; return the final ``Q`` (F, n_w, n_z)."""
    mh = _h(m)
    q = _align(structure, np.einsum("fij,fj->fi", mh, y), x, np.zeros(x.shape[0]))
    for _ in range(iters):
        mq = m @ q
        x = _unit(np.einsum("fij,fj->fi", mq, x))
        y = _unit(np.einsum("fij,fj->fi", _h(mq), y))
        kappa = np.einsum("fi,fi->f", np.conj(y), x)
        lam = np.einsum("fi,fij,fj->f", np.conj(y), mq, x) / np.where(np.abs(kappa) > 0, kappa, 1.0)
        v = np.einsum("fij,fj->fi", mh, y)
        q = _align(structure, v, x, np.angle(lam) + np.angle(kappa))
    return q


def _spectral(m: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest-modulus eigenvalue of ``M Q`` per frequency (F,) and its modulus."""
    lam = np.linalg.eigvals(m @ q)
    idx = np.argmax(np.abs(lam), axis=1)
    top = lam[np.arange(lam.shape[0]), idx]
    return top, np.abs(top)


def _complex_stage(
    m: np.ndarray, cstruct: BlockStructure, starts: list[tuple[np.ndarray, np.ndarray]], iters: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best ``(rho, Q, lambda)`` over the starts for the complexified structure."""
    f = m.shape[0]
    best_rho = np.full(f, -1.0)
    best_q = np.zeros((f, cstruct.n_w, cstruct.n_z), dtype=complex)
    best_lam = np.zeros(f, dtype=complex)
    for x0, y0 in starts:
        q = _power(m, cstruct, _unit(x0), _unit(y0), iters)
        lam, rho = _spectral(m, q)
        better = rho > best_rho
        best_rho[better], best_q[better], best_lam[better] = rho[better], q[better], lam[better]
    return best_rho, best_q, best_lam


class _MixedParams:
    """Real values ``s`` of the real blocks and phases ``phi`` of the complex blocks."""

    def __init__(self, structure: BlockStructure, q0: np.ndarray) -> None:
        self.structure = structure
        self.q0 = q0
        self.real_idx = [k for k, b in enumerate(structure.blocks) if b.kind == "real"]
        self.cplx_idx = [k for k, b in enumerate(structure.blocks) if b.kind != "real"]

    def assemble(self, s: np.ndarray, phi: np.ndarray) -> np.ndarray:
        q = np.zeros_like(self.q0)
        st = self.structure
        for j, k in enumerate(self.real_idx):
            ws, zs = st.w_slices[k], st.z_slices[k]
            q[:, ws, zs] = s[:, j, None, None] * np.eye(st.blocks[k].rows)
        for j, k in enumerate(self.cplx_idx):
            ws, zs = st.w_slices[k], st.z_slices[k]
            q[:, ws, zs] = np.exp(1j * phi[:, j])[:, None, None] * self.q0[:, ws, zs]
        return q

    def eig_gradient(self, grow: np.ndarray, x: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``d lambda / d (s, phi)`` (F, n_s + n_phi) from ``y^H M`` (F, n_w) and ``x`` (F, n_z)."""
        st = self.structure
        cols = []
        for k in self.real_idx:
            ws, zs = st.w_slices[k], st.z_slices[k]
            cols.append(np.einsum("fi,fi->f", grow[:, ws], x[:, zs]))
        for k in self.cplx_idx:
            ws, zs = st.w_slices[k], st.z_slices[k]
            cols.append(1j * np.einsum("fi,fij,fj->f", grow[:, ws], q[:, ws, zs], x[:, zs]))
        return np.stack(cols, axis=1)


def _track(
    a: np.ndarray, shift: np.ndarray, x: np.ndarray, y: np.ndarray, steps: int = 2
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two-sided inverse iteration on ``a`` (F, n, n) near ``shift`` (F,): (lambda, x, y)."""
    n = a.shape[-1]
    eye = np.eye(n)
    sh = shift * (1.0 + 1e-11) + 1e-300
    b = a - sh[:, None, None] * eye
    for _ in range(steps):
        try:
            with np.errstate(all="ignore"):
                xn = np.linalg.solve(b, x[:, :, None])[..., 0]
                yn = np.linalg.solve(_h(b), y[:, :, None])[..., 0]
        except np.linalg.LinAlgError:
            b = b + 1e-12 * np.max(np.abs(b)) * eye
            continue
        ok = np.all(np.isfinite(xn), axis=1) & np.all(np.isfinite(yn), axis=1)
        xn[~ok], yn[~ok] = x[~ok], y[~ok]
        x = _unit(xn / np.maximum(np.max(np.abs(xn), axis=1, keepdims=True), 1e-300))
        y = _unit(yn / np.maximum(np.max(np.abs(yn), axis=1, keepdims=True), 1e-300))
    yx = np.einsum("fi,fi->f", np.conj(y), x)
    yx = np.where(np.abs(yx) > 1e-300, yx, 1e-300)
    lam = np.einsum("fi,fij,fj->f", np.conj(y), a, x) / yx
    return lam, x, y / np.conj(yx)[:, None]


def _mixed_stage(
    m: np.ndarray,
    structure: BlockStructure,
    q_start: np.ndarray,
    s_start: np.ndarray,
    phi_start: np.ndarray,
    iters: int,
    polish: int = 6,
) -> tuple[np.ndarray, np.ndarray]:
    """Constrained ascent of a real eigenvalue of ``M Q``; returns best (lambda estimate, Q).

    ``iters`` ascent steps (each with a Newton correction towards ``Im lambda = 0``) are
    followed by ``polish`` pure Newton steps. The eigenvalue is tracked by inverse
    iteration; the caller certifies the returned candidates with a full eigensolve.
    """
    f = m.shape[0]
    par = _MixedParams(structure, q_start)
    ns = len(par.real_idx)
    s, phi = s_start.copy(), phi_start.copy()
    best = np.zeros(f)
    best_q = np.zeros_like(q_start)
    rows = np.arange(f)
    q = par.assemble(s, phi)
    lam, vecs = np.linalg.eig(m @ q)
    idx = np.argmax(lam.real - 3.0 * np.abs(lam.imag), axis=1)
    sel = lam[rows, idx]
    x = vecs[rows, :, idx]
    y = _unit(np.conj(np.linalg.pinv(vecs)[rows, idx, :]))
    for it in range(iters + polish + 1):
        if it:
            q = par.assemble(s, phi)
            sel, x, y = _track(m @ q, sel, x, y)
        else:
            yx = np.einsum("fi,fi->f", np.conj(y), x)
            y = y / np.conj(np.where(np.abs(yx) > 1e-300, yx, 1e-300))[:, None]
        valid = (sel.real > 0) & (np.abs(sel.imag) <= 1e-10 * np.abs(sel))
        better = valid & (sel.real > best)
        best[better], best_q[better] = sel.real[better], q[better]
        if it == iters + polish:
            break
        grad = par.eig_gradient(np.einsum("fi,fij->fj", np.conj(y), m), x, q)
        # coordinates held at their bound cannot move outwards: drop them from the Newton step
        jim = grad.imag
        push = -np.sign(sel.imag)[:, None] * jim[:, :ns]
        free = np.ones(grad.shape, dtype=bool)
        free[:, :ns] = ~(((s >= 1.0) & (push > 0)) | ((s <= -1.0) & (push < 0)))
        jim = np.where(free, jim, 0.0)
        jn = np.einsum("fi,fi->f", jim, jim)
        jn = np.where(jn > 0, jn, 1.0)
        step = -(sel.imag / jn)[:, None] * jim
        if it < iters:
            ascent = grad.real - (np.einsum("fi,fi->f", grad.real, jim) / jn)[:, None] * jim
            anorm = np.linalg.norm(ascent, axis=1, keepdims=True)
            step = step + 0.3 * 0.93**it * ascent / np.where(anorm > 0, anorm, 1.0)
        step = np.clip(step, -0.5, 0.5)
        s = np.clip(s + step[:, :ns], -1.0, 1.0)
        phi = phi + step[:, ns:]
    return best, best_q


def _mixed_lower(
    m: np.ndarray,
    structure: BlockStructure,
    q: np.ndarray,
    lam: np.ndarray,
    rng: np.random.Generator,
    opts: LowerBoundOptions,
    upper: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Best certified mixed lower bound over several starts of ``_mixed_stage``.

    With ``upper`` (F,), each start runs only at the frequencies not yet within
    ``opts.tight_rtol`` of it; the random numbers are drawn for every frequency all the same,
    so the result at a frequency does not depend on which others were still open.
    """
    f = m.shape[0]
    qr = q * np.exp(-1j * np.angle(lam))[:, None, None]
    real = [
        (ws, zs)
        for b, ws, zs in zip(structure.blocks, structure.w_slices, structure.z_slices, strict=True)
        if b.kind == "real"
    ]
    ncplx = len(structure.blocks) - len(real)
    sval = np.stack([np.real(qr[:, ws, zs][:, 0, 0]) for ws, zs in real], axis=1)
    starts = [
        (np.clip(sval, -1, 1), np.zeros((f, ncplx))),
        (np.where(sval >= 0, 1.0, -1.0), np.zeros((f, ncplx))),
    ]
    for _ in range(opts.random_starts):
        starts.append((rng.uniform(-1, 1, size=sval.shape), rng.uniform(-np.pi, np.pi, size=(f, ncplx))))
    lower = np.zeros(f)
    qbest = np.zeros_like(q)
    runs = [(qr, s0, p0) for s0, p0 in starts]
    if ncplx:
        # real blocks at zero: the complex blocks alone, whose eigenvalue phase can be rotated
        # away, give a certified bound at once and a start on the real axis for the ascent
        mc = m.copy()
        for ws, zs in real:
            mc[:, zs, :] = 0.0
            mc[:, :, ws] = 0.0
        shape = (f, structure.n_z)
        cstarts = [(rng.normal(size=shape) + 1j * rng.normal(size=shape),) * 2 for _ in range(2)]
        rho_c, q_c, lam_c = _complex_stage(mc, structure.complexified(), cstarts, opts.power_iter)
        q_c = q_c * np.exp(-1j * np.angle(lam_c))[:, None, None]
        for ws, zs in real:
            q_c[:, ws, zs] = 0.0
        lb = _certify(m, q_c, rho_c)
        better = lb > lower
        lower[better], qbest[better] = lb[better], q_c[better]
        runs.append((q_c, np.zeros_like(sval), np.zeros((f, ncplx))))
    for q0, s0, p0 in runs:
        open_ = np.ones(f, dtype=bool) if upper is None else lower < (1.0 - opts.tight_rtol) * upper
        if not open_.any():
            break
        sub = m[open_]
        est, qb = _mixed_stage(sub, structure, q0[open_], s0[open_], p0[open_], opts.mixed_iter)
        lb = _certify(sub, qb, est)
        idx = np.flatnonzero(open_)
        better = lb > lower[idx]
        lower[idx[better]], qbest[idx[better]] = lb[better], qb[better]
    return lower, qbest


def _certify(m: np.ndarray, q: np.ndarray, estimate: np.ndarray) -> np.ndarray:
    """Exact real eigenvalue of ``M Q`` nearest ``estimate`` (0 where none is real)."""
    lam = np.linalg.eigvals(m @ q)
    idx = np.argmin(np.abs(lam - estimate[:, None]), axis=1)
    sel = lam[np.arange(lam.shape[0]), idx]
    ok = (estimate > 0) & (sel.real > 0) & (np.abs(sel.imag) <= 1e-8 * np.abs(sel))
    return np.where(ok, sel.real, 0.0)


def mu_lower_bound(
    m: np.ndarray,
    structure: BlockStructure,
    options: LowerBoundOptions | None = None,
    *,
    start_w: np.ndarray | None = None,
    upper: np.ndarray | None = None,
) -> LowerBound:
    """Lower bound of mu for ``m`` (``(n_z, n_w)`` or ``(F, n_z, n_w)``) per frequency.

    ``start_w`` (F, n_w), e.g. the top eigenvector of the scaled upper-bound matrix mapped
    back to ``w`` coordinates, seeds the power iteration besides the random starts.
    ``upper`` (F,), a known upper bound, lets frequencies where the bounds already meet skip
    the remaining mixed-stage starts (see ``LowerBoundOptions.tight_rtol``).
    """
    opts = options or LowerBoundOptions()
    m = structure.check_matrix(m)
    f = m.shape[0]
    rng = np.random.default_rng(opts.seed)
    cstruct = structure.complexified()
    starts: list[tuple[np.ndarray, np.ndarray]] = []
    if start_w is not None:
        z0 = np.einsum("fij,fj->fi", m, np.asarray(start_w, dtype=complex).reshape(f, structure.n_w))
        starts.append((z0, z0))
    for _ in range(opts.random_starts + (1 if start_w is None else 0)):
        shape = (f, structure.n_z)
        starts.append(
            (
                rng.normal(size=shape) + 1j * rng.normal(size=shape),
                rng.normal(size=shape) + 1j * rng.normal(size=shape),
            )
        )
    rho, q, lam = _complex_stage(m, cstruct, starts, opts.power_iter)
    if not structure.has_real:
        rot = np.exp(-1j * np.angle(lam))
        lower = rho
        delta = q * (rot / np.where(rho > 0, rho, 1.0))[:, None, None]
        delta[rho <= 0] = 0.0
    else:
        up = None if upper is None else np.asarray(upper, dtype=float).reshape(f)
        lower, qbest = _mixed_lower(m, structure, q, lam, rng, opts, up)
        delta = qbest / np.where(lower > 0, lower, 1.0)[:, None, None]
        delta[lower <= 0] = 0.0
    eye = np.eye(structure.n_z)
    residual = np.linalg.svd(eye - m @ delta, compute_uv=False)[:, -1]
    residual[lower <= 0] = 1.0
    return LowerBound(lower=lower, delta=delta, residual=residual)
