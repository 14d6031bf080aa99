"""Validators, confidence quantiles and the JSON form shared by the identification modules.

Every validator names the argument it refuses (:class:`IdentificationInputError`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from .errors import IdentificationInputError

FloatArray = NDArray[np.float64]


def vector(value: Any, name: str, *, min_length: int = 1) -> FloatArray:
    """``value`` as a 1-D finite float array of at least ``min_length`` entries."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise IdentificationInputError(name, "must be an array of numbers") from None
    if arr.ndim != 1:
        raise IdentificationInputError(name, f"must be 1-D, got shape {arr.shape}")
    if arr.shape[0] < min_length:
        raise IdentificationInputError(name, f"needs at least {min_length} values, got {arr.shape[0]}")
    if not np.isfinite(arr).all():
        bad = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise IdentificationInputError(name, f"has non-finite values (first at index {bad})")
    return arr


def same_length(reference: FloatArray, reference_name: str, other: FloatArray, name: str) -> None:
    """Refuse ``other`` unless it has as many entries as ``reference``."""
    if other.shape != reference.shape:
        raise IdentificationInputError(
            name, f"has {other.shape[0]} values, {reference_name} has {reference.shape[0]}"
        )


def increasing(time_s: FloatArray, name: str = "time_s") -> None:
    """Refuse a time axis that is not strictly increasing."""
    if not (np.diff(time_s) > 0).all():
        raise IdentificationInputError(name, "must be strictly increasing")


def positive(value: Any, name: str) -> float:
    """A finite, positive scalar."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise IdentificationInputError(name, f"must be a number, not {value!r}") from None
    if not (math.isfinite(out) and out > 0):
        raise IdentificationInputError(name, f"must be positive and finite, not {value!r}")
    return out


def nonnegative(value: Any, name: str) -> float:
    """A finite scalar >= 0."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise IdentificationInputError(name, f"must be a number, not {value!r}") from None
    if not (math.isfinite(out) and out >= 0):
        raise IdentificationInputError(name, f"must be >= 0 and finite, not {value!r}")
    return out


def check_confidence(confidence: float, name: str = "confidence") -> float:
    """A two-sided confidence level in (0, 1)."""
    c = float(confidence)
    if not 0.0 < c < 1.0:
        raise IdentificationInputError(name, f"must lie in (0, 1), not {confidence!r}")
    return c


def sigmas(value: Any, reference: FloatArray, reference_name: str, name: str) -> FloatArray | None:
    """Per-point standard deviations (positive, one per point of ``reference``), or ``None``."""
    if value is None:
        return None
    arr = np.broadcast_to(np.asarray(value, dtype=float), reference.shape).copy() if np.ndim(value) == 0 \
        else vector(value, name)
    same_length(reference, reference_name, arr, name)
    if not (np.isfinite(arr).all() and (arr > 0).all()):
        raise IdentificationInputError(name, "must be positive and finite")
    return arr


def t_quantile(confidence: float, dof: int) -> float:
    """Two-sided Student-t quantile: ``estimate +- q * se`` covers ``confidence`` (``dof`` >= 1)."""
    return float(stats.t.ppf(0.5 + 0.5 * confidence, dof))


def normal_quantile(confidence: float) -> float:
    """Two-sided normal quantile (known variance)."""
    return float(stats.norm.ppf(0.5 + 0.5 * confidence))


def interval(estimate: float, se: float, q: float) -> tuple[float, float]:
    """``(estimate - q se, estimate + q se)``."""
    return (float(estimate - q * se), float(estimate + q * se))


def plain(obj: Any) -> Any:
    """JSON-able form: dataclasses and dicts as dicts, arrays and tuples as lists, numpy scalars as
    Python numbers (non-finite floats stay ``nan``/``inf``: an unbounded interval is information)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    return obj


def force_law_points(gap_m: Any, current_a: Any, weight_n: float, sigma: Any, n_min: int) \
        -> tuple[FloatArray, FloatArray, float, FloatArray | None]:
    """Validated force-law data: gaps (positive, 2+ distinct), drop-off currents, weight, sigmas."""
    x = vector(gap_m, "gap_m", min_length=n_min)
    i = vector(current_a, "drop_current_a")
    same_length(x, "gap_m", i, "drop_current_a")
    if not (x > 0).all():
        raise IdentificationInputError("gap_m", "every gap must be positive")
    if np.unique(x).size < 2:
        raise IdentificationInputError("gap_m", "needs at least 2 distinct gaps")
    return x, i, positive(weight_n, "weight_n"), sigmas(sigma, x, "gap_m", "current_sigma_a")


def ci_quantile(confidence: float, dof: int, absolute_sigma: bool) -> float:
    """Normal quantile for known errors (``absolute_sigma``), Student t with ``dof`` otherwise."""
    return normal_quantile(confidence) if absolute_sigma else t_quantile(confidence, dof)


def reciprocal_power_interval(lo: float, hi: float, f: float, power: int) -> tuple[float, float]:
    """Interval of ``f / a^power`` for ``a`` in ``[lo, hi]`` (decreasing for ``a > 0``; ``inf``
    where the interval of ``a`` reaches 0)."""
    upper = f / lo**power if lo > 0 else float("inf")
    return (f / hi**power if hi > 0 else float("nan"), upper)
