"""Hata's non-ideal force law, appendix B eq. (B.11): ``i = sqrt(f/k) x / (1 - b1 x) + C1``.

Finite core permeability gives the offset ``C1 > 0`` (B.5), leakage growing with the gap
``b(x) = b1 x`` the factor ``1 / (1 - b1 x)`` (B.10): a curve bending upwards, as Hata's Fig. 5.2.
With ``b1 = 0`` it is the ideal line (5.2) with ``C1 = sqrt(f/k) x0``.

Intervals: Wald intervals (Student t, ``n - 3`` degrees of freedom; normal with
``absolute_sigma``) from the Jacobian at the optimum -- approximate, the law being nonlinear in
``b1``; ``k = f / s^2`` by mapping the interval of ``s = sqrt(f/k)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from ._common import (
    FloatArray,
    check_confidence,
    ci_quantile,
    force_law_points,
    interval,
    plain,
    reciprocal_power_interval,
)
from .errors import IdentificationInputError

__all__ = ["AppendixBForceLawFit", "fit_appendix_b_force_law"]

NAN = float("nan")


@dataclass(frozen=True, eq=False)
class AppendixBForceLawFit:
    """Result of :func:`fit_appendix_b_force_law`: ``i = s x / (1 - b1 x) + C1``, ``s = sqrt(f/k)``.

    ``covariance`` is that of ``(s, b1, C1)``; ``success`` False if the optimiser failed or ``b1``
    ran into its bound ``1 / max(gap)`` (the law singular inside the data).
    """

    success: bool
    message: str
    gap_m: FloatArray
    current_a: FloatArray
    current_sigma_a: FloatArray | None
    weight_n: float
    confidence: float
    sqrt_f_over_k_a_per_m: float
    sqrt_f_over_k_a_per_m_ci: tuple[float, float]
    k_n_m2_a2: float
    k_n_m2_a2_ci: tuple[float, float]
    b1_per_m: float
    b1_per_m_ci: tuple[float, float]
    c1_a: float
    c1_a_ci: tuple[float, float]
    covariance: FloatArray
    residuals_a: FloatArray
    rms_residual_a: float
    dof: int

    def current_at(self, gap_m: FloatArray | float) -> FloatArray:
        """(B.11) at ``gap_m``, A."""
        x = np.asarray(gap_m, dtype=float)
        return np.asarray(self.sqrt_f_over_k_a_per_m * x / (1.0 - self.b1_per_m * x) + self.c1_a, dtype=float)

    def to_dict(self) -> dict[str, object]:
        """JSON-able form."""
        out: dict[str, object] = plain(self)
        return out



def _b11_columns(x: FloatArray, b1: float) -> FloatArray:
    return np.column_stack([x / (1.0 - b1 * x), np.ones_like(x)])


def fit_appendix_b_force_law(
    gap_m: FloatArray,
    drop_current_a: FloatArray,
    weight_n: float,
    *,
    current_sigma_a: FloatArray | float | None = None,
    absolute_sigma: bool = False,
    confidence: float = 0.95,
) -> AppendixBForceLawFit:
    """Fit Hata's eq. (B.11), ``i = sqrt(f/k) x / (1 - b1 x) + C1`` (x the gap, b1 in 1/m, C1 in A).

    The law is linear in ``(sqrt(f/k), C1)`` for a fixed ``b1``: the best ``b1`` on a grid of
    ``b1 max(x)`` in [-3, 0.995] (variable projection) starts ``scipy.optimize.least_squares`` over
    all three, ``b1`` bounded below ``1 / max(x)``. Hata's example: f = 10.15 N, k = 1.71e-4,
    b1 = 60.0 1/m, C1 = 0.1805 A (Fig. B.1; note that it gives 1.92 A at 5 mm against the 0.789 A
    of Table 5.1.1: an illustration of the shape, not a fit of the rig).

    Parameters and errors as
    :func:`~maglev_experiments.identification.force_law.fit_ideal_force_law` (at least 4 points, 3 distinct gaps).
    """
    x, i, f, sigma = force_law_points(gap_m, drop_current_a, weight_n, current_sigma_a, 4)
    if np.unique(x).size < 3:
        raise IdentificationInputError("gap_m", "needs at least 3 distinct gaps for three parameters")
    conf = check_confidence(confidence)
    w = np.ones_like(i) if sigma is None else 1.0 / sigma
    x_max = float(x.max())

    def profile(b1: float) -> tuple[float, FloatArray]:
        cols = _b11_columns(x, b1)
        coef, *_ = np.linalg.lstsq(cols * w[:, None], i * w, rcond=None)
        return float(np.sum(((i - cols @ coef) * w) ** 2)), np.asarray(coef, dtype=float)

    grid = np.linspace(-3.0, 0.995, 400) / x_max
    best = min(grid, key=lambda b1: profile(float(b1))[0])
    s0, c0 = profile(float(best))[1]
    upper_b1 = 0.999 / x_max

    def residual(p: FloatArray) -> FloatArray:
        return (p[0] * x / (1.0 - p[1] * x) + p[2] - i) * w

    def jacobian(p: FloatArray) -> FloatArray:
        d = 1.0 - p[1] * x
        return np.column_stack([x / d, p[0] * x * x / d**2, np.ones_like(x)]) * w[:, None]

    dof = x.size - 3

    def failure(message: str) -> AppendixBForceLawFit:
        return AppendixBForceLawFit(
            success=False, message=message, gap_m=x, current_a=i, current_sigma_a=sigma, weight_n=f,
            confidence=conf, sqrt_f_over_k_a_per_m=NAN, sqrt_f_over_k_a_per_m_ci=(NAN, NAN), k_n_m2_a2=NAN,
            k_n_m2_a2_ci=(NAN, NAN), b1_per_m=NAN, b1_per_m_ci=(NAN, NAN), c1_a=NAN, c1_a_ci=(NAN, NAN),
            covariance=np.full((3, 3), NAN), residuals_a=np.full_like(i, NAN), rms_residual_a=NAN, dof=dof,
        )

    p0 = np.array([s0, min(float(best), upper_b1 * 0.999), c0])
    try:
        fit = optimize.least_squares(residual, p0, jac=jacobian, bounds=([-np.inf] * 3, [np.inf, upper_b1, np.inf]),
                                     x_scale=np.array([abs(s0) or 1.0, 1.0 / x_max, abs(c0) or 1.0]),
                                     xtol=1e-14, ftol=1e-14, gtol=1e-14)
    except (ValueError, np.linalg.LinAlgError) as exc:
        return failure(f"B.11 fit failed: {exc}")
    if not fit.success:
        return failure(f"B.11 fit did not converge: {fit.message}")
    s, b1, c1 = (float(v) for v in fit.x)
    if b1 >= upper_b1 * (1 - 1e-6):
        return failure(f"b1 ran into its bound 1/max(gap) = {1 / x_max:.4g} 1/m: the data ask for a law "
                       "singular inside the measured gaps")
    if not s > 0:
        return failure(f"sqrt(f/k) = {s:.4g} A/m is not positive: k is undefined")
    jac = jacobian(fit.x)
    res = i - (s * x / (1.0 - b1 * x) + c1)
    s2 = 1.0 if (absolute_sigma and sigma is not None) else float(np.sum((res * w) ** 2)) / dof
    try:
        cov = np.asarray(np.linalg.inv(jac.T @ jac) * s2, dtype=float)
    except np.linalg.LinAlgError:
        return failure("B.11 fit: singular Jacobian (the gaps do not fix three parameters)")
    se = np.sqrt(np.diag(cov))
    q = ci_quantile(conf, dof, absolute_sigma)
    s_ci = interval(s, float(se[0]), q)
    return AppendixBForceLawFit(
        success=True,
        message=f"B.11 fit of {x.size} points, {dof} degrees of freedom",
        gap_m=x, current_a=i, current_sigma_a=sigma, weight_n=f, confidence=conf,
        sqrt_f_over_k_a_per_m=s, sqrt_f_over_k_a_per_m_ci=s_ci,
        k_n_m2_a2=f / s**2, k_n_m2_a2_ci=reciprocal_power_interval(*s_ci, f, 2),
        b1_per_m=b1, b1_per_m_ci=interval(b1, float(se[1]), q),
        c1_a=c1, c1_a_ci=interval(c1, float(se[2]), q),
        covariance=cov, residuals_a=res, rms_residual_a=float(np.sqrt(np.mean(res**2))), dof=dof,
    )
