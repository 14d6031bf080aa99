"""State-space helpers: frequency responses, linear fractional transformations, grids.

Sign convention of every LFT here (as in Hata eq. (2.2)-(2.3) and in ``hinfsyn``): the
lower LFT closes ``u = K y`` (positive feedback), the upper LFT closes ``w = Delta z``.
"""

from __future__ import annotations

import control as ct
import numpy as np

from maglev_control.robust.errors import DimensionError


def as_ss(sys: object, name: str = "sys") -> ct.StateSpace:
    """A continuous-time ``StateSpace`` from a StateSpace, TransferFunction or constant."""
    if isinstance(sys, ct.StateSpace):
        out = sys
    elif isinstance(sys, ct.TransferFunction):
        out = ct.ss(sys)
    else:
        d = np.atleast_2d(np.asarray(sys, dtype=float))
        out = ct.ss(np.zeros((0, 0)), np.zeros((0, d.shape[1])), np.zeros((d.shape[0], 0)), d)
    if out.dt not in (0, None):
        raise DimensionError(name, "must be continuous-time")
    for part in ("A", "B", "C", "D"):
        if not np.all(np.isfinite(getattr(out, part))):
            raise DimensionError(name, f"{part} has non-finite entries")
    return out


def freq_grid(lo_rad_s: float, hi_rad_s: float, n: int) -> np.ndarray:
    """Logarithmic frequency grid (n,) in rad/s."""
    if not (0 < lo_rad_s < hi_rad_s) or n < 2:
        raise DimensionError("freq_grid", f"needs 0 < lo < hi and n >= 2, got {lo_rad_s}, {hi_rad_s}, {n}")
    return np.logspace(np.log10(lo_rad_s), np.log10(hi_rad_s), int(n))


def freqresp(sys: ct.StateSpace, freq_rad_s: np.ndarray) -> np.ndarray:
    """Frequency response ``C (j w I - A)^-1 B + D`` at ``freq_rad_s`` (F,): shape (F, p, m)."""
    sys = as_ss(sys)
    w = np.asarray(freq_rad_s, dtype=float).reshape(-1)
    a, b, c, d = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    n = a.shape[0]
    if n == 0:
        return np.broadcast_to(d.astype(complex), (w.size, *d.shape)).copy()
    # Hessenberg-free batched solve; fine for the small orders used here
    eye = np.eye(n)
    x = np.linalg.solve(1j * w[:, None, None] * eye - a[None], np.broadcast_to(b, (w.size, *b.shape)))
    return c[None] @ x + d[None]


def lft_lower_matrix(p: np.ndarray, k: np.ndarray, n_out: int, n_in: int) -> np.ndarray:
    """``F_l(P, K) = P11 + P12 K (I - P22 K)^-1 P21`` on arrays (..., rows, cols).

    ``n_out`` / ``n_in`` are the numbers of rows / columns of ``P11``.
    """
    p11, p12 = p[..., :n_out, :n_in], p[..., :n_out, n_in:]
    p21, p22 = p[..., n_out:, :n_in], p[..., n_out:, n_in:]
    eye = np.eye(p22.shape[-2])
    return p11 + p12 @ k @ np.linalg.solve(eye - p22 @ k, p21)


def lft_upper_matrix(m: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """``F_u(M, Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12`` on arrays.

    ``M11`` is square-compatible with ``delta`` (shape (..., n_w, n_z)): it has
    ``n_z`` rows and ``n_w`` columns.
    """
    n_w, n_z = delta.shape[-2:]
    m11, m12 = m[..., :n_z, :n_w], m[..., :n_z, n_w:]
    m21, m22 = m[..., n_z:, :n_w], m[..., n_z:, n_w:]
    eye = np.eye(n_z)
    return m22 + m21 @ delta @ np.linalg.solve(eye - m11 @ delta, m12)


def lft_lower(p: ct.StateSpace, k: ct.StateSpace, nmeas: int, ncon: int) -> ct.StateSpace:
    """Closed loop ``F_l(P, K)``: P's last ``nmeas`` outputs feed K, whose ``ncon`` outputs
    drive P's last ``ncon`` inputs (``u = K y``). Returns the (w -> z) system."""
    p, k = as_ss(p, "P"), as_ss(k, "K")
    if k.ninputs != nmeas or k.noutputs != ncon:
        raise DimensionError("K", f"is {k.noutputs}x{k.ninputs}, expected {ncon}x{nmeas}")
    nz, nw = p.noutputs - nmeas, p.ninputs - ncon
    if nz < 0 or nw < 0:
        raise DimensionError("P", f"has fewer channels than nmeas={nmeas} / ncon={ncon}")
    a, b1, b2 = p.A, p.B[:, :nw], p.B[:, nw:]
    c1, c2 = p.C[:nz], p.C[nz:]
    d11, d12, d21, d22 = p.D[:nz, :nw], p.D[:nz, nw:], p.D[nz:, :nw], p.D[nz:, nw:]
    ak, bk, ck, dk = k.A, k.B, k.C, k.D
    n, nk = a.shape[0], ak.shape[0]
    # [u; y] = S^-1 ([0 Ck; C2 0] [x; xi] + [0; D21] w),  S = [[I, -Dk], [-D22, I]]
    s = np.block([[np.eye(ncon), -dk], [-d22, np.eye(nmeas)]])
    try:
        s_inv = np.linalg.inv(s)
    except np.linalg.LinAlgError:
        raise DimensionError("K", "the loop is ill-posed: I - D22 Dk is singular") from None
    cx = np.block([[np.zeros((ncon, n)), ck], [c2, np.zeros((nmeas, nk))]])
    dw = np.vstack([np.zeros((ncon, nw)), d21])
    uy_x, uy_w = s_inv @ cx, s_inv @ dw
    u_x, u_w, y_x, y_w = uy_x[:ncon], uy_w[:ncon], uy_x[ncon:], uy_w[ncon:]
    acl = np.block([[a, np.zeros((n, nk))], [np.zeros((nk, n)), ak]]) + np.vstack([b2 @ u_x, bk @ y_x])
    bcl = np.vstack([b1 + b2 @ u_w, bk @ y_w])
    ccl = np.hstack([c1, np.zeros((nz, nk))]) + d12 @ u_x
    dcl = d11 + d12 @ u_w
    return ct.ss(acl, bcl, ccl, dcl)


def is_stable(sys: ct.StateSpace, margin: float = 0.0) -> bool:
    """All poles strictly left of ``-margin`` (rad/s)."""
    a = as_ss(sys).A
    return bool(a.shape[0] == 0 or np.max(np.linalg.eigvals(a).real) < -margin)


def blkdiag(*systems: ct.StateSpace) -> ct.StateSpace:
    """Block-diagonal (parallel, unconnected) interconnection of state-space systems."""
    syss = [as_ss(s) for s in systems]
    a = _bd([s.A for s in syss])
    b = _bd([s.B for s in syss])
    c = _bd([s.C for s in syss])
    d = _bd([s.D for s in syss])
    return ct.ss(a, b, c, d)


def _bd(mats: list[np.ndarray]) -> np.ndarray:
    rows = sum(m.shape[0] for m in mats)
    cols = sum(m.shape[1] for m in mats)
    out = np.zeros((rows, cols))
    r = c = 0
    for m in mats:
        out[r : r + m.shape[0], c : c + m.shape[1]] = m
        r, c = r + m.shape[0], c + m.shape[1]
    return out


def series(first: ct.StateSpace, second: ct.StateSpace) -> ct.StateSpace:
    """``second * first`` (signal through ``first`` then ``second``), no minimal realisation."""
    f, s = as_ss(first), as_ss(second)
    if f.noutputs != s.ninputs:
        raise DimensionError("series", f"{f.noutputs} outputs feed {s.ninputs} inputs")
    a = np.block([[f.A, np.zeros((f.nstates, s.nstates))], [s.B @ f.C, s.A]])
    b = np.vstack([f.B, s.B @ f.D])
    c = np.hstack([s.D @ f.C, s.C])
    return ct.ss(a, b, c, s.D @ f.D)
