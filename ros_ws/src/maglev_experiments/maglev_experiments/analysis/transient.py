"""Impulse and step responses: peak deviation, settling time, steady-state error.

The response settles to ``final`` = the mean over the last ``tail_s`` of the record. Deviation is
``y - final``; the settling time is the time after the event at which ``|deviation|`` last leaves
the band (a parameter: absolute ``band_m`` or ``band_fraction`` of the peak deviation) -- the
"time to settle to the steady state" of Hasegawa et al. (Sec. 6.3: 1.4 s mu vs 1.6 s LQR at
0.3 mm). Steady-state statistics follow Hata Table 8.2.1: average, absolute error from the
target, standard deviation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import AnalysisInputError
from .periodic import check_signal


@dataclass(frozen=True)
class TransientOptions:
    """Band and tail of :func:`transient_metrics`.

    Attributes
    ----------
    band_m : float or None
        Settling band half-width, m; ``None`` uses ``band_fraction``.
    band_fraction : float
        Band as a fraction of the peak |deviation| (0.02: the 2 % criterion).
    tail_s : float
        Length of the record end taken as steady state, s.
    """

    band_m: float | None = None
    band_fraction: float = 0.02
    tail_s: float = 0.2

    def __post_init__(self) -> None:
        if self.band_m is not None and not (np.isfinite(self.band_m) and self.band_m > 0):
            raise AnalysisInputError("band_m", f"must be positive, not {self.band_m!r}")
        if not 0 < self.band_fraction < 1:
            raise AnalysisInputError("band_fraction", f"must be in (0, 1), not {self.band_fraction!r}")
        if not self.tail_s > 0:
            raise AnalysisInputError("tail_s", f"must be positive, not {self.tail_s!r}")


@dataclass(frozen=True)
class TransientMetrics:
    """Result of :func:`transient_metrics`. ``settled`` False: still outside the band in the tail."""

    peak_deviation_m: float
    peak_time_s: float
    settling_time_s: float | None
    settled: bool
    band_m: float
    final_m: float
    steady_state_error_m: float | None
    mean_abs_error_m: float | None
    steady_state_std_m: float
    message: str

    def to_dict(self) -> dict:
        """JSON-able form."""
        return dict(self.__dict__)


def transient_metrics(
    t_s: np.ndarray,
    y: np.ndarray,
    *,
    t_event_s: float,
    target_m: float | None = None,
    options: TransientOptions | None = None,
) -> TransientMetrics:
    """Metrics of ``y(t)`` after an event (impulse, disturbance step, setpoint step) at ``t_event_s``.

    Parameters
    ----------
    t_s, y : ndarray, shape (n,)
        Time, s, and the response (a gap, m).
    t_event_s : float
        When the impulse or step was applied, s.
    target_m : float, optional
        Where ``y`` should settle (the setpoint); gives the steady-state error.
    options : TransientOptions, optional
    """
    opts = options or TransientOptions()
    t, v = check_signal(t_s, y)
    after = t >= t_event_s
    if after.sum() < 2:
        raise AnalysisInputError("t_event_s", f"{t_event_s} s leaves fewer than 2 samples after the event")
    tail = t >= t[-1] - opts.tail_s
    if tail.sum() < 2 or t[tail][0] <= t_event_s:
        raise AnalysisInputError(
            "tail_s", "the steady-state tail must lie after the event and hold 2+ samples"
        )
    final = float(np.mean(v[tail]))
    dev = v[after] - final
    ipk = int(np.argmax(np.abs(dev)))
    peak = float(dev[ipk])
    band = opts.band_m if opts.band_m is not None else opts.band_fraction * abs(peak)
    outside = np.flatnonzero(np.abs(dev) > band)
    ta = t[after]
    settle: float | None  # None: still outside the band at the end of the record
    if outside.size == 0:
        settle, settled, msg = 0.0, True, "never left the band"
    else:
        last = int(outside[-1])
        settled = ta[last] < t[tail][0]
        settle = float(ta[min(last + 1, ta.shape[0] - 1)] - t_event_s) if settled else None
        msg = (
            f"settled within +-{band:.3g} m"
            if settled
            else f"still outside +-{band:.3g} m in the last {opts.tail_s} s"
        )
    err = None if target_m is None else final - float(target_m)
    mae = None if target_m is None else float(np.mean(np.abs(v[tail] - float(target_m))))
    return TransientMetrics(
        peak,
        float(ta[ipk] - t_event_s),
        settle,
        settled,
        float(band),
        final,
        err,
        mae,
        float(np.std(v[tail])),
        msg,
    )
