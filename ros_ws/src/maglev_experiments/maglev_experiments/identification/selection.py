"""Which force law the drop-off currents support: the ideal line (5.2) or appendix B's (B.11).

Both are fitted to the same points with the same weights. The likelihood is Gaussian:

* unknown error variance (default): ``-2 ln L = n ln(2 pi WRSS / n) + n`` at the maximum-likelihood
  variance ``WRSS / n`` (``WRSS`` the weighted residual sum of squares), the variance counted as a
  parameter (ideal: 3 parameters, B.11: 4);
* ``absolute_sigma=True`` with ``current_sigma_a``: ``-2 ln L = chi^2 + sum ln(2 pi sigma^2)``, the
  variance known (2 and 3 parameters).

``AIC = -2 ln L + 2 p``, ``AICc = AIC + 2 p (p + 1) / (n - p - 1)`` (infinite when ``n <= p + 1``),
``BIC = -2 ln L + p ln n``. AICc decides by default: a force-law test has a handful of gaps (Hata's
18, a short run 5), and with five points AIC and BIC both let B.11's third parameter fit the noise
(measured: an ideal-law rig read as B.11 with "positive" BIC evidence, F test p = 0.15). A
difference ``Delta = IC_ideal - IC_B`` > 0 favours B.11; its size is read on Kass & Raftery's
(1995) scale: < 2 weak, 2-6 positive, 6-10 strong, > 10 very strong. Because the ideal law is B.11
with ``b1 = 0``, the nested F test (``F = (RSS_ideal - RSS_B) / (RSS_B / (n - 3))``, 1 and
``n - 3`` degrees of freedom) and the interval of ``b1`` say the same thing another way; both are
reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats

from ._common import FloatArray, plain
from .appendix_b import AppendixBForceLawFit, fit_appendix_b_force_law
from .errors import IdentificationInputError
from .force_law import IdealForceLawFit, fit_ideal_force_law

__all__ = ["ForceLawSelection", "select_force_law"]

# Kass & Raftery (1995), on the 2 ln(Bayes factor) scale, which a BIC difference approximates.
EVIDENCE_SCALE = ((2.0, "weak"), (6.0, "positive"), (10.0, "strong"), (math.inf, "very strong"))


@dataclass(frozen=True, eq=False)
class ForceLawSelection:
    """Result of :func:`select_force_law`.

    ``delta_aic``/``delta_aicc``/``delta_bic`` are ideal minus B.11 (positive favours B.11); ``preferred`` is the
    law the chosen ``criterion`` favours (``"ideal"`` on a tie: the simpler law), ``evidence`` the
    size of that criterion's difference; ``akaike_weight_appendix_b`` is ``1 / (1 + exp(-delta_aic/2))``;
    ``b1_ci_contains_zero`` whether B.11's ``b1`` interval holds the ideal law.
    """

    ideal: IdealForceLawFit
    appendix_b: AppendixBForceLawFit
    n_points: int
    likelihood: str
    criterion: str
    aic_ideal: float
    aic_appendix_b: float
    bic_ideal: float
    bic_appendix_b: float
    delta_aic: float
    delta_bic: float
    akaike_weight_appendix_b: float
    f_statistic: float
    f_p_value: float
    b1_ci_contains_zero: bool
    preferred: str
    evidence: str
    message: str
    aicc_ideal: float = float("nan")
    aicc_appendix_b: float = float("nan")
    delta_aicc: float = float("nan")

    def to_dict(self) -> dict[str, object]:
        """JSON-able form (both fits included)."""
        out: dict[str, object] = plain(self)
        return out


def _minus_two_log_likelihood(res: FloatArray, sigma: FloatArray | None, absolute: bool) -> tuple[float, int]:
    """``-2 ln L`` at the optimum and the number of variance parameters it estimated (0 or 1)."""
    n = res.size
    if absolute and sigma is not None:
        return float(np.sum((res / sigma) ** 2) + np.sum(np.log(2 * np.pi * sigma**2))), 0
    w = np.ones_like(res) if sigma is None else 1.0 / sigma
    wrss = float(np.sum((res * w) ** 2))
    # the weights' own normalisation is common to both laws and cancels in every difference
    return n * math.log(2 * math.pi * max(wrss, 1e-300) / n) + n, 1


def select_force_law(
    gap_m: FloatArray,
    drop_current_a: FloatArray,
    weight_n: float,
    *,
    current_sigma_a: FloatArray | float | None = None,
    absolute_sigma: bool = False,
    criterion: Literal["aicc", "aic", "bic"] = "aicc",
    confidence: float = 0.95,
) -> ForceLawSelection:
    """Fit both laws (:func:`fit_ideal_force_law` with ``method="line"``,
    :func:`fit_appendix_b_force_law`) and say which the data support and by how much.

    Parameters as those fits; ``criterion`` chooses ``preferred`` (AICc by default, see the module
    docstring). If the B.11 fit failed the ideal law is preferred and ``message`` says why.
    """
    if criterion not in ("aicc", "aic", "bic"):
        raise IdentificationInputError("criterion", f"must be 'aicc', 'aic' or 'bic', not {criterion!r}")
    ideal = fit_ideal_force_law(gap_m, drop_current_a, weight_n, current_sigma_a=current_sigma_a,
                                absolute_sigma=absolute_sigma, method="line", confidence=confidence)
    appendix = fit_appendix_b_force_law(gap_m, drop_current_a, weight_n, current_sigma_a=current_sigma_a,
                                        absolute_sigma=absolute_sigma, confidence=confidence)
    n = ideal.gap_m.size
    sigma = ideal.current_sigma_a
    absolute = absolute_sigma and sigma is not None
    likelihood = "gaussian, known sigma" if absolute else "gaussian, unknown variance (ML estimate)"
    m2l_i, extra = _minus_two_log_likelihood(ideal.residuals_a, sigma, absolute_sigma)
    p_i, p_b = 2 + extra, 3 + extra
    aic_i, bic_i = m2l_i + 2 * p_i, m2l_i + p_i * math.log(n)
    aicc_i = aic_i + _small_sample(p_i, n)
    nan = float("nan")
    if not appendix.success:
        return ForceLawSelection(ideal, appendix, n, likelihood, criterion, aic_i, nan, bic_i, nan, nan, nan, nan,
                                 nan, nan, False, "ideal", "none",
                                 f"ideal law: the B.11 fit failed ({appendix.message})", aicc_i)
    m2l_b, _ = _minus_two_log_likelihood(appendix.residuals_a, sigma, absolute_sigma)
    aic_b, bic_b = m2l_b + 2 * p_b, m2l_b + p_b * math.log(n)
    aicc_b = aic_b + _small_sample(p_b, n)
    d_aic, d_bic = aic_i - aic_b, bic_i - bic_b
    d_aicc = aicc_i - aicc_b if math.isfinite(aicc_b) else -math.inf
    w = np.ones(n) if sigma is None else 1.0 / sigma
    rss_i = float(np.sum((ideal.residuals_a * w) ** 2))
    rss_b = float(np.sum((appendix.residuals_a * w) ** 2))
    dof_b = n - 3
    f_stat = (rss_i - rss_b) / (rss_b / dof_b) if rss_b > 0 else math.inf
    p_value = float(stats.f.sf(f_stat, 1, dof_b)) if math.isfinite(f_stat) else 0.0
    delta = {"bic": d_bic, "aic": d_aic, "aicc": d_aicc}[criterion]
    preferred = "appendix_b" if delta > 0 else "ideal"
    if math.isfinite(delta):
        evidence = next(label for bound, label in EVIDENCE_SCALE if abs(delta) < bound)
    else:
        evidence = f"B.11's {p_b} parameters leave no degree of freedom in {n} points"
    lo, hi = appendix.b1_per_m_ci
    contains = bool(lo <= 0.0 <= hi)
    law = "B.11" if preferred == "appendix_b" else "the ideal law"
    name = {"aicc": "AICc", "aic": "AIC", "bic": "BIC"}[criterion]
    message = (f"{name} prefers {law} by {abs(delta):.3g} ({evidence}); F test of b1 = 0: "
               f"p = {p_value:.3g}; b1 = {appendix.b1_per_m:.4g} 1/m, interval "
               f"[{lo:.4g}, {hi:.4g}] {'contains' if contains else 'excludes'} 0")
    return ForceLawSelection(
        ideal=ideal, appendix_b=appendix, n_points=n, likelihood=likelihood, criterion=criterion,
        aic_ideal=aic_i, aic_appendix_b=aic_b, bic_ideal=bic_i, bic_appendix_b=bic_b,
        delta_aic=d_aic, delta_bic=d_bic,
        akaike_weight_appendix_b=float(1.0 / (1.0 + math.exp(min(-d_aic / 2.0, 700.0)))),
        f_statistic=float(f_stat), f_p_value=p_value, b1_ci_contains_zero=contains,
        preferred=preferred, evidence=evidence, message=message,
        aicc_ideal=aicc_i, aicc_appendix_b=aicc_b, delta_aicc=d_aicc,
    )


def _small_sample(p: int, n: int) -> float:
    """AICc's correction ``2 p (p + 1) / (n - p - 1)`` (infinite without the degrees of freedom)."""
    return 2.0 * p * (p + 1) / (n - p - 1) if n - p - 1 > 0 else math.inf
