"""Transient metrics used by the demo (the full analysis package builds on the same function)."""

from __future__ import annotations

import numpy as np


def settling_time_s(time_s: np.ndarray, deviation: np.ndarray, band: float) -> float:
    """Last time ``|deviation|`` is outside ``band``, i.e. from then on it stays inside; NaN if never inside.

    ``time_s`` and ``deviation`` have the same shape (N,); ``band`` > 0 is in the unit of ``deviation``.
    Returns 0.0 when the signal never leaves the band.
    """
    time_s = np.asarray(time_s, dtype=float)
    outside = np.abs(np.asarray(deviation, dtype=float)) > band
    if not outside.any():
        return 0.0
    last = int(np.flatnonzero(outside)[-1])
    if last == outside.size - 1:
        return float("nan")
    return float(time_s[last + 1])
