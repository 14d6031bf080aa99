"""Forcing-period bookkeeping shared by the sweep analyses: windows of whole periods, Poincare samples.

Signals are ``t_s`` (seconds, increasing) and ``x`` (deviation, m) sampled together.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import AnalysisInputError


def check_signal(t_s: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate a sampled signal: 1-D, same length >= 2, finite, strictly increasing time."""
    t = np.asarray(t_s, dtype=float)
    v = np.asarray(x, dtype=float)
    if t.ndim != 1 or v.shape != t.shape:
        raise AnalysisInputError("x", f"need 1-D t_s and x of the same length, got {t.shape} and {v.shape}")
    if t.shape[0] < 2:
        raise AnalysisInputError("t_s", "need at least 2 samples")
    if not (np.isfinite(t).all() and np.isfinite(v).all()):
        raise AnalysisInputError("x", "has non-finite samples")
    if not (np.diff(t) > 0).all():
        raise AnalysisInputError("t_s", "must be strictly increasing")
    return t, v


def whole_periods(t0_s: float, t1_s: float, freq_hz: float, multiple: int = 1) -> int:
    """Largest number of forcing periods, a multiple of ``multiple``, that fits in ``[t0_s, t1_s]``."""
    if not (math.isfinite(freq_hz) and freq_hz > 0):
        raise AnalysisInputError("freq_hz", f"must be positive and finite, not {freq_hz!r}")
    n = math.floor((t1_s - t0_s) * freq_hz + 1e-9)
    return max(0, n - n % multiple)


def period_maxima(t_s: np.ndarray, x: np.ndarray, freq_hz: float, t0_s: float, n_periods: int) -> np.ndarray:
    """``max |x|`` over each forcing period ``[t0 + kT, t0 + (k+1)T)``, shape ``(n_periods,)``.

    This is the "maximum amplitude per forcing period" of direct integration in Inoue et al.
    (Figs. 5 and 7, circles): a T-periodic response gives one value, a 2T-periodic one two.
    """
    t, v = check_signal(t_s, x)
    edges = t0_s + np.arange(n_periods + 1) / freq_hz
    idx = np.searchsorted(t, edges, side="left")
    if (np.diff(idx) == 0).any():
        raise AnalysisInputError("t_s", "a forcing period contains no sample (sampling too slow for freq_hz)")
    return np.maximum.reduceat(np.abs(v), idx[:-1])[:n_periods] if n_periods else np.zeros(0)


def poincare_samples(
    t_s: np.ndarray, x: np.ndarray, freq_hz: float, t0_s: float, n_periods: int
) -> np.ndarray:
    """``x(t0 + nT)`` for ``n = 0 .. n_periods`` (linear interpolation), shape ``(n_periods + 1,)``."""
    t, v = check_signal(t_s, x)
    at = t0_s + np.arange(n_periods + 1) / freq_hz
    if at[0] < t[0] - 1e-12 or at[-1] > t[-1] + 1e-12:
        raise AnalysisInputError("t0_s", "Poincare times fall outside the signal")
    return np.interp(at, t, v)
