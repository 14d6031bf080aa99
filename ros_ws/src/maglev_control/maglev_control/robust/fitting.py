"""Rational fits of frequency-dependent scalings (the D, G of D-K and D,G-K iteration).

``fit_magnitude`` finds a stable, minimum-phase, biproper ``d(s)`` of a given order with
``|d(j w)| ~ target(w)`` (what MATLAB's ``fitmagfrd`` does, by our own method): the
function is a gain times first-order lead/lag factors with real negative poles and zeros,
fitted to the weighted log-magnitude error by bounded Gauss-Newton (scipy's
``least_squares``) from several corner-frequency starts; a final gain minimises the
weighted log-magnitude error. ``fit_magnitude_auto`` picks the
lowest order within a tolerance. ``fit_fixed_poles`` fits a stable real-rational function
to complex data on a fixed set of poles (linear least squares), used for D,G-K's ``G_N``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from maglev_control.robust.errors import DimensionError, OptionError


@dataclass(frozen=True)
class MagnitudeFit:
    """A SISO stable minimum-phase fit: ``system`` (biproper StateSpace) of ``order``;
    weighted RMS and max of ``|log|d(jw)| - log target|``."""

    system: ct.StateSpace
    order: int
    log_error_rms: float
    log_error_max: float
    success: bool
    message: str


def _check(freq: np.ndarray, target: np.ndarray, weights: np.ndarray | None) -> tuple[np.ndarray, ...]:
    w = np.asarray(freq, dtype=float).reshape(-1)
    t = np.asarray(target, dtype=float).reshape(-1)
    if w.shape != t.shape or w.size < 2:
        raise DimensionError("target", f"needs one value per frequency ({w.size}), got {t.size}")
    if np.any(w <= 0) or not np.all(np.isfinite(w)):
        raise DimensionError("freq_rad_s", "must be positive and finite")
    if np.any(t <= 0) or not np.all(np.isfinite(t)):
        raise DimensionError("target", "magnitudes must be positive and finite")
    wt = np.ones_like(w) if weights is None else np.asarray(weights, dtype=float).reshape(-1)
    if wt.shape != w.shape or np.any(wt < 0) or not np.any(wt > 0):
        raise DimensionError("weights", "needs one non-negative weight per frequency, not all zero")
    return w, t, wt / np.max(wt)


def _gain(freq: np.ndarray, target: np.ndarray, wt: np.ndarray, num: np.ndarray, den: np.ndarray) -> float:
    s = 1j * freq
    resp = np.abs(np.polyval(num, s) / np.polyval(den, s))
    return float(np.exp(np.sum(wt * (np.log(target) - np.log(resp))) / np.sum(wt)))


def _finish(
    freq: np.ndarray, target: np.ndarray, wt: np.ndarray, num: np.ndarray, den: np.ndarray, order: int
) -> MagnitudeFit:
    c = _gain(freq, target, wt, num, den)
    sys = (
        ct.ss(ct.tf(c * num, den))
        if order
        else ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[c]])
    )
    s = 1j * freq
    err = np.log(c * np.abs(np.polyval(num, s) / np.polyval(den, s))) - np.log(target)
    rms = float(np.sqrt(np.sum(wt * err**2) / np.sum(wt)))
    return MagnitudeFit(sys, order, rms, float(np.max(np.abs(err[wt > 0]))), True, "ok")


def _failed(w: np.ndarray, t: np.ndarray, wt: np.ndarray, order: int, message: str) -> MagnitudeFit:
    const = _finish(w, t, wt, np.array([1.0]), np.array([1.0]), 0)
    return MagnitudeFit(
        const.system, 0, const.log_error_rms, const.log_error_max, False, f"order {order}: {message}"
    )


def _model(logp: np.ndarray, logw: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """log|d(jw)| for d = c prod (s + z_i) / (s + p_i) and its Jacobian in (log z, log p, log c)."""
    w2 = np.exp(2.0 * logw)[:, None]
    z2 = np.exp(2.0 * logp[:n])[None, :]
    p2 = np.exp(2.0 * logp[n : 2 * n])[None, :]
    val = logp[-1] + 0.5 * np.sum(np.log(w2 + z2), axis=1) - 0.5 * np.sum(np.log(w2 + p2), axis=1)
    jac = np.hstack([z2 / (w2 + z2), -p2 / (w2 + p2), np.ones((logw.size, 1))])
    return val, jac


def _starts(logw: np.ndarray, logt: np.ndarray, wt: np.ndarray, n: int) -> list[np.ndarray]:
    """Initial corner frequencies: where the data's slope changes, and an even spread."""
    lo, hi = float(np.min(logw)), float(np.max(logw))
    c0 = float(np.sum(wt * logt) / np.sum(wt))
    spread = np.linspace(lo, hi, 2 * n + 2)[1:-1]
    starts = [np.concatenate([spread[0::2], spread[1::2], [c0]])]
    slope = np.gradient(logt, logw)
    curv = np.abs(np.gradient(slope, logw))
    if np.any(curv > 0):
        idx = np.sort(np.argsort(curv)[::-1][: 2 * n])
        corners = np.sort(logw[idx]) if idx.size == 2 * n else spread
        starts.append(np.concatenate([corners[0::2], corners[1::2], [c0]]))
    return starts


def fit_magnitude(
    freq_rad_s: np.ndarray, target: np.ndarray, order: int, weights: np.ndarray | None = None
) -> MagnitudeFit:
    """Stable minimum-phase biproper fit of order ``order`` to ``target`` magnitudes.

    ``d(s) = c prod_i (s + z_i) / (s + p_i)`` with real ``z_i, p_i > 0`` minimising the
    weighted squared log-magnitude error (Gauss-Newton from several corner-frequency
    starts); corners are kept within a decade of the grid.

    Parameters
    ----------
    freq_rad_s, target, weights : array_like, shape (F,)
        Frequencies (rad/s), positive magnitudes and non-negative fit weights.
    order : int
        Number of poles (= zeros); 0 gives the weighted geometric-mean constant.

    Returns
    -------
    MagnitudeFit
        ``success`` is False (with the constant fit as ``system``) if the optimiser failed.
    """
    from scipy.optimize import least_squares

    if order < 0:
        raise OptionError("order", f"must be >= 0, got {order}")
    w, t, wt = _check(freq_rad_s, target, weights)
    if order == 0:
        return _finish(w, t, wt, np.array([1.0]), np.array([1.0]), 0)
    n = order
    logw, logt, sw = np.log(w), np.log(t), np.sqrt(wt)
    lo, hi = float(np.log(0.1 * w.min())), float(np.log(10.0 * w.max()))
    lb = np.concatenate([np.full(2 * n, lo), [-np.inf]])
    ub = np.concatenate([np.full(2 * n, hi), [np.inf]])

    def res(x: np.ndarray) -> np.ndarray:
        return sw * (_model(x, logw, n)[0] - logt)

    def jac(x: np.ndarray) -> np.ndarray:
        return sw[:, None] * _model(x, logw, n)[1]

    best = None
    for x0 in _starts(logw, logt, wt, n):
        sol = least_squares(
            res, np.clip(x0, lb + 1e-9, ub - 1e-9), jac=jac, bounds=(lb, ub), x_scale=1.0, max_nfev=60
        )
        if best is None or sol.cost < best.cost:
            best = sol
    if best is None or not np.all(np.isfinite(best.x)):
        return _failed(w, t, wt, order, "the magnitude fit did not converge")
    z, p = np.exp(best.x[:n]), np.exp(best.x[n : 2 * n])
    return _finish(w, t, wt, np.real(np.poly(-z)), np.real(np.poly(-p)), order)


def fit_magnitude_auto(
    freq_rad_s: np.ndarray,
    target: np.ndarray,
    *,
    max_order: int = 4,
    tol: float = 0.05,
    weights: np.ndarray | None = None,
) -> MagnitudeFit:
    """Lowest order ``<= max_order`` whose weighted RMS log error is below ``tol``.

    If none reaches ``tol``, the admissible fit with the smallest error is returned.
    """
    if max_order < 0:
        raise OptionError("max_order", f"must be >= 0, got {max_order}")
    best: MagnitudeFit | None = None
    for order in range(max_order + 1):
        fit = fit_magnitude(freq_rad_s, target, order, weights)
        if not fit.success:
            continue
        if best is None or fit.log_error_rms < best.log_error_rms * 0.9:
            best = fit
        if fit.log_error_rms <= tol:
            return fit
    assert best is not None  # order 0 always succeeds
    return best


def extend_flat(
    freq_rad_s: np.ndarray, target: np.ndarray, weights: np.ndarray, *, decades: float = 3.0, points: int = 8
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Append ``points`` samples per side, ``decades`` beyond the grid, holding the end values.

    A scaling fitted to the extended data stays near its end values off the grid, where
    H-infinity synthesis still sees it (the frequency response there is near its limits).
    """
    w = np.asarray(freq_rad_s, dtype=float)
    t = np.asarray(target, dtype=float)
    wt = np.asarray(weights, dtype=float)
    lo = np.logspace(np.log10(w[0]) - decades, np.log10(w[0]), points, endpoint=False)
    hi = np.logspace(np.log10(w[-1]), np.log10(w[-1]) + decades, points + 1)[1:]
    return (
        np.concatenate([lo, w, hi]),
        np.concatenate([np.full(points, t[0]), t, np.full(points, t[-1])]),
        np.concatenate([np.full(points, wt[0]), wt, np.full(points, wt[-1])]),
    )


def fit_fixed_poles(
    freq_rad_s: np.ndarray,
    data: np.ndarray,
    poles: np.ndarray,
    weights: np.ndarray | None = None,
    *,
    proper: bool = True,
) -> ct.StateSpace:
    """Real-rational ``g(s) = d + sum_k r_k / (s - p_k)`` fitted to complex ``data`` (F,).

    ``poles`` must lie in the open left half plane and be closed under conjugation; the
    residues and ``d`` are real-consistent, found by weighted linear least squares.
    ``proper=False`` forces ``d = 0`` (strictly proper, vanishing at high frequency).
    """
    w = np.asarray(freq_rad_s, dtype=float).reshape(-1)
    g = np.asarray(data, dtype=complex).reshape(-1)
    if g.shape != w.shape:
        raise DimensionError("data", f"needs one value per frequency ({w.size}), got {g.size}")
    p = np.asarray(poles, dtype=complex).reshape(-1)
    if np.any(p.real >= 0):
        raise DimensionError("poles", "must lie in the open left half plane")
    wt = np.ones_like(w) if weights is None else np.asarray(weights, dtype=float).reshape(-1)
    s = 1j * w
    basis = [np.ones_like(s) if proper else np.zeros_like(s)]
    real_p = [q.real for q in p if abs(q.imag) <= 1e-12 * abs(q)]
    cplx_p = [q for q in p if q.imag > 1e-12 * abs(q)]
    for q in real_p:
        basis.append(1.0 / (s - q))
    for q in cplx_p:
        basis.append(1.0 / (s - q) + 1.0 / (s - np.conj(q)))
        basis.append(1j / (s - q) - 1j / (s - np.conj(q)))
    phi = np.stack(basis, axis=1) * np.sqrt(wt)[:, None]
    lhs = np.vstack([phi.real, phi.imag])
    rhs = np.concatenate([(g * np.sqrt(wt)).real, (g * np.sqrt(wt)).imag])
    coef, *_ = np.linalg.lstsq(lhs, rhs, rcond=None)
    # realisation: diagonal real blocks
    blocks_a, b_col, c_row = [], [], []
    idx = 1
    for q in real_p:
        blocks_a.append(np.array([[q]]))
        b_col.append([1.0])
        c_row.append([coef[idx]])
        idx += 1
    for q in cplx_p:
        alpha, beta = coef[idx], coef[idx + 1]
        idx += 2
        # r/(s-q) + conj(r)/(s-conj q) with r = alpha + j beta
        blocks_a.append(np.array([[q.real, q.imag], [-q.imag, q.real]]))
        b_col.append([0.0, 1.0])
        c_row.append(list(_pair_output(alpha, beta, q)))
    if not blocks_a:
        return ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[coef[0]]])
    n = sum(bl.shape[0] for bl in blocks_a)
    a = np.zeros((n, n))
    r = 0
    for bl in blocks_a:
        k = bl.shape[0]
        a[r : r + k, r : r + k] = bl
        r += k
    b = np.concatenate(b_col).reshape(n, 1)
    c = np.concatenate(c_row).reshape(1, n)
    return ct.ss(a, b, c, [[coef[0]]])


def _pair_output(alpha: float, beta: float, q: complex) -> np.ndarray:
    """Output row ``c`` so that ``c (sI - A2)^-1 [0; 1]`` equals the pair's basis combination.

    With ``A2 = [[sr, si], [-si, sr]]``: ``(sI - A2)^-1 [0; 1] = [si; s - sr] / ((s-sr)^2 + si^2)``.
    ``alpha (1/(s-q) + 1/(s-q*)) + beta (j/(s-q) - j/(s-q*))`` has numerator
    ``2 alpha (s - sr) - 2 beta si``, hence ``c = [-2 beta, 2 alpha]``.
    """
    return np.array([-2.0 * beta, 2.0 * alpha])
