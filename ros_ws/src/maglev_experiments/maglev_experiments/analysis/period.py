"""Period of a forced response from its Poincare samples ``x(t0 + nT)``: 1, 2, 4, 8, ... or aperiodic.

A kT-periodic response repeats every k samples; the smallest k = 1, 2, 4, ... for which
``max_n |x[n + k] - x[n]|`` is within tolerance is the period (Inoue et al.: T -> 2T at C, 4T at
E, 8T, 16T, then chaos-like motion, Figs. 5 and 7). No such k up to ``max_period`` means aperiodic;
that is a result (``period=None``), not an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import AnalysisInputError


@dataclass(frozen=True)
class PeriodOptions:
    """Tolerances of :func:`detect_period`.

    Attributes
    ----------
    max_period : int
        Largest period (in forcing periods) tried; a power of two.
    rel_tol : float
        Allowed mismatch as a fraction of ``scale_m`` (the response's peak-to-peak).
    abs_tol_m : float
        Allowed mismatch floor, m (sensor quantisation / noise).
    min_repeats : int
        A period k is accepted only with at least ``min_repeats * k + 1`` samples.
    """

    max_period: int = 16
    rel_tol: float = 0.01
    abs_tol_m: float = 1e-7
    min_repeats: int = 3

    def __post_init__(self) -> None:
        if self.max_period < 1 or self.max_period & (self.max_period - 1):
            raise AnalysisInputError("max_period", f"must be a power of two >= 1, not {self.max_period!r}")
        if not 0 <= self.rel_tol < 1:
            raise AnalysisInputError("rel_tol", f"must be in [0, 1), not {self.rel_tol!r}")
        if self.abs_tol_m < 0:
            raise AnalysisInputError("abs_tol_m", f"must be >= 0, not {self.abs_tol_m!r}")
        if self.min_repeats < 2:
            raise AnalysisInputError("min_repeats", f"must be >= 2, not {self.min_repeats!r}")


@dataclass(frozen=True)
class PeriodResult:
    """Detected period in forcing periods (``None``: aperiodic or undecidable) and why.

    ``mismatch_m[k]`` is ``max |x[n+k] - x[n]|`` for each tried k; ``tolerance_m`` the threshold.
    """

    period: int | None
    success: bool
    message: str
    tolerance_m: float
    mismatch_m: dict[int, float]


def detect_period(samples: np.ndarray, scale_m: float, options: PeriodOptions | None = None) -> PeriodResult:
    """Smallest power-of-two period of Poincare ``samples`` (shape ``(n,)``, m).

    Parameters
    ----------
    samples : ndarray, shape (n,)
        ``x(t0 + nT)``, m.
    scale_m : float
        Size of the response (peak-to-peak over the dwell), m; the relative tolerance refers to it.
    options : PeriodOptions, optional

    Returns
    -------
    PeriodResult
        ``success`` is False when there were too few samples to test even period 1.
    """
    opts = options or PeriodOptions()
    s = np.asarray(samples, dtype=float)
    if s.ndim != 1 or not np.isfinite(s).all():
        raise AnalysisInputError("samples", "must be a finite 1-D array")
    tol = opts.rel_tol * abs(float(scale_m)) + opts.abs_tol_m
    mismatch: dict[int, float] = {}
    k = 1
    while k <= opts.max_period and s.shape[0] >= opts.min_repeats * k + 1:
        mismatch[k] = float(np.max(np.abs(s[k:] - s[:-k])))
        if mismatch[k] <= tol:
            return PeriodResult(k, True, f"period {k}T", tol, mismatch)
        k *= 2
    if not mismatch:
        return PeriodResult(
            None, False, f"too few Poincare samples ({s.shape[0]}) to test period 1", tol, mismatch
        )
    tested = max(mismatch)
    return PeriodResult(None, True, f"aperiodic: no period <= {tested}T within {tol:.3g} m", tol, mismatch)
