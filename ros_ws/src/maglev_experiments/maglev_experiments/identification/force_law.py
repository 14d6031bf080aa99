"""The force law from drop-off currents (Hata 1998, section 5.1.1 and appendix B).

At each shim gap ``X`` the body lets go when the magnet's pull equals its weight ``f = M g``, so the
drop-off currents trace the curve ``f(X, I) = f``:

* ideal law (5.1) -> (5.2): ``I = sqrt(f/k) (X + x0)``, a straight line ``I = a X + b`` with
  ``k = f / a^2`` and ``x0 = b / a`` (:func:`fit_ideal_force_law`);
* appendix B (B.11), finite permeability and gap-dependent leakage:
  ``i = sqrt(f/k) x / (1 - b1 x) + C1`` (:func:`fit_appendix_b_force_law`). With ``b1 = 0`` it is
  the ideal line with ``C1 = sqrt(f/k) x0``: the two laws are nested
  (:mod:`~maglev_experiments.identification.appendix_b`; the choice between them:
  :mod:`~maglev_experiments.identification.selection`).

Confidence intervals (level ``confidence``, Student t with the fit's residual degrees of freedom;
the normal quantile with ``absolute_sigma=True``): slope and intercept from the least-squares
covariance; ``k`` by mapping the slope's interval through ``f / a^2`` (exact under Gaussian errors,
asymmetric); ``x0`` by Fieller's theorem for the ratio ``b / a`` (exact; unbounded when the slope's
interval reaches 0); the operating current ``I = a X + b`` (linear: exact) and ``Ki = 2 f / I`` by
mapping ``I``'s interval; ``Kx = 2 f a / I`` by the delta method.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._common import (
    FloatArray,
    check_confidence,
    ci_quantile,
    force_law_points,
    interval,
    plain,
    positive,
    reciprocal_power_interval,
)
from .errors import IdentificationInputError
from .nominal import magnet_gains

__all__ = ["ForceLawOperatingPoint", "IdealForceLawFit", "fit_ideal_force_law"]

NAN = float("nan")


@dataclass(frozen=True)
class ForceLawOperatingPoint:
    """The ideal law at ``gap_m``: ``I = a (X + x0)``, ``Kx = 2 k I^2/(X + x0)^3``, ``Ki = 2 k I/(X + x0)^2``."""

    gap_m: float
    current_a: float
    current_a_ci: tuple[float, float]
    kx_n_per_m: float
    kx_n_per_m_ci: tuple[float, float]
    ki_n_per_a: float
    ki_n_per_a_ci: tuple[float, float]


@dataclass(frozen=True, eq=False)
class IdealForceLawFit:
    """Result of :func:`fit_ideal_force_law`. ``success`` False (slope not positive): ``k``, ``x0``
    and the operating point are ``nan``/``None`` and ``message`` says why.

    ``slope_a_per_m``/``intercept_a`` are the line's (``method="line"``) or the tangent's at
    ``operating_gap_m`` (``"tangent"``); ``covariance`` is theirs (A^2/m^2, A^2/m, A^2);
    ``curve_coefficients`` the fitted polynomial, highest power first (the line itself for "line");
    ``residuals_a`` are data minus that curve.
    """

    success: bool
    message: str
    method: str
    gap_m: FloatArray
    current_a: FloatArray
    current_sigma_a: FloatArray | None
    weight_n: float
    confidence: float
    slope_a_per_m: float
    slope_a_per_m_ci: tuple[float, float]
    intercept_a: float
    intercept_a_ci: tuple[float, float]
    covariance: FloatArray
    k_n_m2_a2: float
    k_n_m2_a2_ci: tuple[float, float]
    x0_m: float
    x0_m_ci: tuple[float, float]
    curve_coefficients: FloatArray
    residuals_a: FloatArray
    rms_residual_a: float
    dof: int
    operating_point: ForceLawOperatingPoint | None

    def current_at(self, gap_m: FloatArray | float) -> FloatArray:
        """The fitted curve (line or polynomial) at ``gap_m``, A."""
        return np.asarray(np.polyval(self.curve_coefficients, np.asarray(gap_m, dtype=float)), dtype=float)

    def tangent_at(self, gap_m: FloatArray | float) -> FloatArray:
        """The straight line ``slope X + intercept`` (the ideal law (5.2)) at ``gap_m``, A."""
        return self.slope_a_per_m * np.asarray(gap_m, dtype=float) + self.intercept_a

    def to_dict(self) -> dict[str, object]:
        """JSON-able form."""
        out: dict[str, object] = plain(self)
        return out


def _weighted_lstsq(design: FloatArray, y: FloatArray, sigma: FloatArray | None, absolute_sigma: bool) \
        -> tuple[FloatArray, FloatArray, FloatArray]:
    """Coefficients, their covariance and the residuals ``y - design @ coef``."""
    w = np.ones_like(y) if sigma is None else 1.0 / sigma
    coef, *_ = np.linalg.lstsq(design * w[:, None], y * w, rcond=None)
    res = y - design @ coef
    dof = design.shape[0] - design.shape[1]
    unscaled = np.linalg.inv((design * w[:, None]).T @ (design * w[:, None]))
    s2 = 1.0 if (absolute_sigma and sigma is not None) else float(np.sum((res * w) ** 2)) / dof
    return np.asarray(coef, dtype=float), np.asarray(unscaled * s2, dtype=float), res


def _fieller(a: float, b: float, cov: FloatArray, q: float) -> tuple[float, float]:
    """Fieller interval of ``b / a`` (``cov`` of ``(a, b)``); ``(-inf, inf)`` if ``a``'s interval holds 0."""
    qa = a * a - q * q * cov[0, 0]
    if qa <= 0:
        return (-float("inf"), float("inf"))
    qb = a * b - q * q * cov[0, 1]
    qc = b * b - q * q * cov[1, 1]
    disc = max(qb * qb - qa * qc, 0.0)
    root = float(np.sqrt(disc))
    return (float((qb - root) / qa), float((qb + root) / qa))


def _operating_point(a: float, b: float, cov: FloatArray, f: float, gap: float, q: float) -> ForceLawOperatingPoint:
    g = np.array([gap, 1.0])
    current = a * gap + b
    current_ci = interval(current, float(np.sqrt(g @ cov @ g)), q)

    def gains(p: FloatArray) -> FloatArray:
        mg = magnet_gains(k_n_m2_a2=f / p[0] ** 2, x0_m=p[1] / p[0], gap_m=gap, weight_n=f)
        return np.array([mg.kx_n_per_m, mg.ki_n_per_a])

    base = gains(np.array([a, b]))
    jac = np.empty((2, 2))
    for j, step in enumerate((1e-6 * abs(a), 1e-6 * max(abs(b), abs(a) * 1e-3))):
        dp = np.zeros(2)
        dp[j] = step
        jac[:, j] = (gains(np.array([a, b]) + dp) - gains(np.array([a, b]) - dp)) / (2 * step)
    kx_se = float(np.sqrt(jac[0] @ cov @ jac[0]))
    return ForceLawOperatingPoint(
        gap_m=gap,
        current_a=float(current),
        current_a_ci=current_ci,
        kx_n_per_m=float(base[0]),
        kx_n_per_m_ci=interval(float(base[0]), kx_se, q),
        ki_n_per_a=float(base[1]),
        ki_n_per_a_ci=reciprocal_power_interval(current_ci[0], current_ci[1], 2.0 * f, 1),
    )


def fit_ideal_force_law(
    gap_m: FloatArray,
    drop_current_a: FloatArray,
    weight_n: float,
    *,
    current_sigma_a: FloatArray | float | None = None,
    absolute_sigma: bool = False,
    method: Literal["line", "tangent"] = "line",
    operating_gap_m: float | None = None,
    tangent_degree: int = 2,
    confidence: float = 0.95,
) -> IdealForceLawFit:
    """Fit eq. (5.2), ``I = sqrt(f/k) (X + x0)``, to drop-off currents.

    Parameters
    ----------
    gap_m, drop_current_a : ndarray, shape (n,)
        Shim gaps (m, positive, at least 2 distinct) and the drop-off currents (A); repeated gaps
        (Hata: 18 gaps x 10 runs) are separate points.
    weight_n : float
        ``f = M g``, N.
    current_sigma_a : float or ndarray, optional
        Standard deviation of each current (e.g. ``DropOffResult.drop_current_a_se``): weighted
        least squares. ``absolute_sigma`` False (default): only their ratios count and the
        covariance is scaled by the residuals; True: taken as the true errors.
    method : {"line", "tangent"}
        "line": least squares of the straight line (5.2) through all points. "tangent": Hata's
        method for curved data -- a polynomial of degree ``tangent_degree`` through the points, its
        tangent at ``operating_gap_m`` gives slope and intercept (and ``I`` there). On straight
        data the two agree within their intervals (the polynomial's higher coefficients are
        noise); on curved data the tangent describes the law near ``X`` and the line its average.
    operating_gap_m : float, optional
        ``X`` of the operating point (``I``, ``Kx``, ``Ki`` with intervals); required by "tangent".
    confidence : float
        Two-sided level of every interval.

    Raises
    ------
    IdentificationInputError
        Fewer than 3 points (``tangent_degree + 2`` for "tangent"), non-finite or non-positive gaps,
        fewer than 2 distinct gaps, bad ``current_sigma_a``, ``weight_n``, ``method`` or
        ``confidence``; "tangent" without ``operating_gap_m``.
    """
    if method not in ("line", "tangent"):
        raise IdentificationInputError("method", f"must be 'line' or 'tangent', not {method!r}")
    degree = 1 if method == "line" else int(tangent_degree)
    if method == "tangent" and (degree != tangent_degree or degree < 2):
        raise IdentificationInputError("tangent_degree", f"must be an integer >= 2, not {tangent_degree!r}")
    x, i, f, sigma = force_law_points(gap_m, drop_current_a, weight_n, current_sigma_a, degree + 2)
    if np.unique(x).size < degree + 1:
        raise IdentificationInputError("gap_m", f"needs at least {degree + 1} distinct gaps for degree {degree}")
    conf = check_confidence(confidence)
    if operating_gap_m is None and method == "tangent":
        raise IdentificationInputError("operating_gap_m", "the tangent method needs the gap of the tangent")
    gap_x = None if operating_gap_m is None else positive(operating_gap_m, "operating_gap_m")

    # The polynomial in u = (x - centre) / half_span (well conditioned), highest power first.
    centre, half = float(np.mean([x.min(), x.max()])), float(np.ptp(x)) / 2.0
    coef, cov_c, res = _weighted_lstsq(np.vander((x - centre) / half, degree + 1), i, sigma, absolute_sigma)
    dof = x.size - (degree + 1)
    q = ci_quantile(conf, dof, absolute_sigma)
    # slope = p'(X), intercept = p(X) - X p'(X): linear in the coefficients (any X for the line)
    at = centre if gap_x is None or method == "line" else gap_x
    u = (at - centre) / half
    powers = np.arange(degree, -1, -1).astype(float)
    value = u**powers
    deriv = np.where(powers > 0, powers * u ** np.maximum(powers - 1, 0), 0.0) / half
    transform = np.vstack([deriv, value - at * deriv])
    curve = np.asarray(np.polynomial.Polynomial(coef[::-1], domain=[centre - half, centre + half]).convert().coef[::-1],
                       dtype=float)
    a, b = (float(v) for v in transform @ coef)
    cov = transform @ cov_c @ transform.T
    se_a, se_b = (float(np.sqrt(v)) for v in np.diag(cov))
    slope_ci = interval(a, se_a, q)

    def result(success: bool, message: str, k: float, k_ci: tuple[float, float], x0: float,
               x0_ci: tuple[float, float], op: ForceLawOperatingPoint | None) -> IdealForceLawFit:
        return IdealForceLawFit(
            success=success, message=message, method=method, gap_m=x, current_a=i, current_sigma_a=sigma,
            weight_n=f, confidence=conf, slope_a_per_m=a, slope_a_per_m_ci=slope_ci, intercept_a=b,
            intercept_a_ci=interval(b, se_b, q), covariance=cov, k_n_m2_a2=k, k_n_m2_a2_ci=k_ci, x0_m=x0,
            x0_m_ci=x0_ci, curve_coefficients=curve, residuals_a=res,
            rms_residual_a=float(np.sqrt(np.mean(res**2))), dof=dof, operating_point=op,
        )

    if not a > 0:
        return result(False, f"slope {a:.4g} A/m is not positive: k is undefined", NAN, (NAN, NAN), NAN,
                      (NAN, NAN), None)
    op = None
    message = f"{method} fit of {x.size} points, {dof} degrees of freedom"
    if gap_x is not None:
        if a * gap_x + b > 0:
            op = _operating_point(a, b, cov, f, gap_x, q)
        else:
            message += f"; no operating point: the law gives no positive current at {gap_x} m"
    k_ci = reciprocal_power_interval(*slope_ci, f, 2)
    return result(True, message, f / a**2, k_ci, b / a, _fieller(a, b, cov, q), op)
