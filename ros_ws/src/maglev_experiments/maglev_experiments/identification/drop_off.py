"""The drop-off current of one shim test (Hata 1998, section 5.1.1).

The body is held against a shim at gap ``g`` while the coil current ramps down slowly; it lets go
at the release time ``t_r`` at which ``k (i / (g + x0))^2 = M g_accel``, and the current then is the
drop-off current ``i*`` (one point of the force law).

Estimator
---------
With the current ramping at ``r`` A/s through ``i*``, the net downward acceleration after release
grows linearly, ``c (t - t_r)`` with ``c = 2 g_accel r / i*``, and the gap deviation ``x`` from the
shim obeys, linearised, ``x'' = w^2 x + c (t - t_r)`` (``w^2 = Kx / M = 2 g_accel / (g + x0)``: the
magnet's negative stiffness). From rest,

    x(t) = c (sinh(w tau) - w tau) / w^3,    tau = t - t_r > 0        ("linearised", default)
         ~ c tau^3 / 6  for w tau << 1                                ("cubic")

The departure is fitted, with the held level before it, by nonlinear least squares over
``(held gap, t_r, c, w)`` (``w`` fixed at 0 by ``departure_model="cubic"``), from ``baseline_s``
before the first guess of ``t_r`` to the sample at which the departure reaches ``fit_departure_m``.
The first guess comes from two threshold crossings ``d`` and ``8 d`` (a cubic doubles its time:
``t_r ~ 2 t_d - t_8d``). The current at ``t_r`` is the value at ``t_r`` of a straight line fitted to
the current over ``[t_r - current_window_s, t_r]`` (the body still held, so the coil current is
free of motion effects), its standard error the line's prediction error combined with
``slope * se(t_r)``.

Uncertainty. ``se(t_r)`` comes from the Gauss-Newton covariance with the residual variance floored
at the sensor's (``max(noise, q / sqrt(12))^2``), plus the held level's quantisation offset (one
unknown value within ``+-q/2``, variance ``q^2/12``, shrinking as ``exp(-2 pi^2 sigma^2 / q^2)``
under noise) carried to ``t_r`` by the fit's sensitivity to the held samples.

Bias. The model neglects the force law's curvature over the fitted departure (relative terms of
order ``fit_departure_m / (g + x0)``) and the ramp's curvature over the current window. Without
quantisation the remaining bias in ``t_r`` is at most 0.06 ms (measured, 2.5-8.8 mm shims,
0.05-1 A/s). A threshold detector instead reports when the departure reached ``d``, late by
``(6 d / c)^(1/3)``: 13 ms for three 0.305 um counts at 0.1 A/s and 0.8 A, the current read there
0.2 % low on average (up to 0.65 %). A pure cubic ("cubic") over the 20 um window is late by
1-6 ms at 0.05 A/s (the negative stiffness steepens the departure); use it only over a few um.

Measured accuracy (nonlinear synthetic falls, 1 kHz, 0.305 um quantisation, 1 mA current noise,
0.1 A/s, shims 3-8.8 mm, i* 0.30-1.72 A; tests/maglev_experiments/identification/
test_identification_drop_off.py): ``t_r`` to 1.5 ms rms (2.4 ms with 1 um gap noise; a threshold
detector: 13 ms late), the drop-off current within 0.076 % of i* (0.14 % with 1 um gap noise), the
stated standard errors honest (rms z 1.1-1.4). What is left
is the current noise through the line, ``2 sigma_i / sqrt(N)`` (9e-5 A for 500 samples); the
release time adds ``r se(t_r)``, which grows with the ramp rate (1 A/s at 0.18 A: up to 0.5 %).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import optimize

from ._common import FloatArray, check_confidence, increasing, nonnegative, plain, positive, same_length, vector
from ._common import interval as _interval
from ._common import t_quantile as _t_quantile
from .errors import IdentificationInputError

__all__ = ["DropOffOptions", "DropOffResult", "drop_off_current"]

MIN_SAMPLES = 20  # a segment shorter than this cannot hold both a held part and a departure
MIN_HELD_SAMPLES = 10  # samples before the release needed to fix the held level
MAX_OMEGA_RAD_S = 1500.0  # bound of the fitted w (w^2 = 2 g / (g + x0): 443 rad/s at g + x0 = 0.1 mm)


@dataclass(frozen=True)
class DropOffOptions:
    """Settings of :func:`drop_off_current`.

    Attributes
    ----------
    departure_model : {"linearised", "cubic"}
        The departure fitted after release (module docstring).
    fit_departure_m : float
        The fit ends at the first sample this far beyond the held level, m (default 20 um: the
        linearisation holds to well under 1 %).
    baseline_s : float
        Held record included before the first guess of the release, s.
    current_window_s : float
        Length of the straight-line fit of the current that ends at the release, s.
    gap_noise_m : float or None
        The gap sensor's Gaussian noise rms, m, if known; ``None``: estimated from the held part.
    gap_quantum_m : float
        The gap's quantisation step, m (0: none); with the noise it sets the detection threshold.
    detect_departure_m : float or None
        Threshold of the sustained departure that marks a release, m; ``None``:
        ``max(3 q, 6 sigma)`` with ``sigma`` the larger of the noise and ``q / sqrt(12)``.
    confidence : float
        Level of the reported confidence interval of the drop-off current.
    """

    departure_model: Literal["linearised", "cubic"] = "linearised"
    fit_departure_m: float = 20e-6
    baseline_s: float = 0.1
    current_window_s: float = 0.5
    gap_noise_m: float | None = None
    gap_quantum_m: float = 0.0
    detect_departure_m: float | None = None
    confidence: float = 0.95

    def __post_init__(self) -> None:
        if self.departure_model not in ("linearised", "cubic"):
            raise IdentificationInputError(
                "departure_model", f"must be 'linearised' or 'cubic', not {self.departure_model!r}"
            )
        positive(self.fit_departure_m, "fit_departure_m")
        positive(self.baseline_s, "baseline_s")
        positive(self.current_window_s, "current_window_s")
        if self.gap_noise_m is not None:
            nonnegative(self.gap_noise_m, "gap_noise_m")
        nonnegative(self.gap_quantum_m, "gap_quantum_m")
        if self.detect_departure_m is not None:
            positive(self.detect_departure_m, "detect_departure_m")
        check_confidence(self.confidence)


@dataclass(frozen=True)
class DropOffResult:
    """Outcome of :func:`drop_off_current`. ``success`` False: no usable release (``message`` says
    why) and the estimates are ``nan``.

    Attributes
    ----------
    shim_gap_m : the shim gap the segment was held at (as given), m.
    drop_current_a, drop_current_a_se, drop_current_a_ci : the current at the release, its
        standard error and confidence interval, A.
    release_time_s, release_time_s_se : ``t_r`` and its standard error, s.
    ramp_rate_a_per_s : ``-di/dt`` at the release (positive for a current ramping down), A/s.
    held_gap_m : the fitted held level (the shim gap as the sensor reads it), m.
    departure_m_per_s3 : ``c`` of the departure, m/s^3; ``omega_rad_s`` its ``w`` (0 for "cubic").
    gap_noise_m : the gap noise rms used for detection (stated or estimated), m.
    fit_rms_m : rms residual of the departure fit, m; ``n_fit_samples`` its sample count.
    """

    success: bool
    message: str
    shim_gap_m: float
    drop_current_a: float
    drop_current_a_se: float
    drop_current_a_ci: tuple[float, float]
    release_time_s: float
    release_time_s_se: float
    ramp_rate_a_per_s: float
    held_gap_m: float
    departure_m_per_s3: float
    omega_rad_s: float
    departure_model: str
    gap_noise_m: float
    fit_rms_m: float
    n_fit_samples: int

    def to_dict(self) -> dict[str, object]:
        """JSON-able form."""
        out: dict[str, object] = plain(self)
        return out


def _failure(message: str, shim_gap_m: float, model: str, noise: float) -> DropOffResult:
    nan = float("nan")
    return DropOffResult(False, message, shim_gap_m, nan, nan, (nan, nan), nan, nan, nan, nan, nan, nan,
                         model, noise, nan, 0)


def _departure(tau: FloatArray, omega2: float) -> FloatArray:
    """``(sinh(w tau) - w tau) / w^3`` (``w^2 = omega2``) for ``tau > 0``, 0 before; its series where
    ``w tau < 0.1`` (relative error below 1e-12)."""
    tau = np.maximum(tau, 0.0)
    omega = np.sqrt(max(omega2, 0.0))
    z = np.minimum(omega * tau, 300.0)  # sinh stays finite wherever the optimiser looks
    z2 = z * z
    series = tau**3 / 6.0 * (1.0 + z2 / 20.0 * (1.0 + z2 / 42.0 * (1.0 + z2 / 72.0)))
    if omega == 0.0:
        return series
    return np.where(z < 0.1, series, (np.sinh(z) - z) / max(omega, 1e-300) ** 3)


def _crossing(t: FloatArray, dev: FloatArray, level: float, start: int) -> float | None:
    """Time at which ``dev`` first exceeds ``level`` at or after index ``start`` (interpolated)."""
    above = np.flatnonzero(dev[start:] > level)
    if above.size == 0:
        return None
    j = start + int(above[0])
    if j == 0:
        return float(t[0])
    frac = (level - dev[j - 1]) / (dev[j] - dev[j - 1]) if dev[j] != dev[j - 1] else 1.0
    return float(t[j - 1] + min(max(frac, 0.0), 1.0) * (t[j] - t[j - 1]))


def drop_off_current(
    time_s: FloatArray,
    gap_m: FloatArray,
    current_a: FloatArray,
    shim_gap_m: float,
    *,
    options: DropOffOptions | None = None,
) -> DropOffResult:
    """Release time and drop-off current of one shim segment (module docstring: the estimator).

    Parameters
    ----------
    time_s, gap_m, current_a : ndarray, shape (n,)
        The segment: strictly increasing time (s), the measured gap (m, growing away from the
        magnet) and the measured coil current (A). The segment starts with the body held.
    shim_gap_m : float
        The shim's gap, m (reported with the result; the force law is fitted against it).
    options : DropOffOptions, optional

    Returns
    -------
    DropOffResult
        ``success`` False, with a message, if the gap never departs from the held level, departs
        from the first samples on, or the fit fails.

    Raises
    ------
    IdentificationInputError
        Arrays not 1-D, of different lengths, shorter than 20 samples, non-finite, or time not
        increasing; ``shim_gap_m`` not positive.
    """
    opts = options or DropOffOptions()
    t = vector(time_s, "time_s", min_length=MIN_SAMPLES)
    gap = vector(gap_m, "gap_m")
    cur = vector(current_a, "current_a")
    same_length(t, "time_s", gap, "gap_m")
    same_length(t, "time_s", cur, "current_a")
    increasing(t)
    shim = positive(shim_gap_m, "shim_gap_m")
    model = opts.departure_model

    # Held level and noise from the start of the segment (robust: median, MAD of the differences).
    head = gap[: max(MIN_HELD_SAMPLES, t.size // 10)]
    held0 = float(np.median(head))
    mad = float(np.median(np.abs(np.diff(head) - np.median(np.diff(head)))))
    estimated = 1.4826 * mad / np.sqrt(2.0)
    q = opts.gap_quantum_m
    noise = max(opts.gap_noise_m if opts.gap_noise_m is not None else estimated, q / np.sqrt(12.0))
    threshold = opts.detect_departure_m or max(3.0 * q, 6.0 * noise, 1e-9)
    dev = gap - held0

    # The sustained departure: the first sample after which the gap stays beyond the threshold.
    below = np.flatnonzero(dev <= threshold)
    if below.size == 0 or below[-1] == t.size - 1:
        return _failure(f"no release: the gap never stays more than {threshold:.3g} m beyond the held "
                        f"level {held0:.6g} m", shim, model, noise)
    first = int(below[-1]) + 1
    if first < MIN_HELD_SAMPLES:
        return _failure(f"released within the first {first} samples: no held part to fit", shim, model, noise)
    t1 = _crossing(t, dev, threshold, first - 1)
    t8 = _crossing(t, dev, 8.0 * threshold, first - 1)
    t_end = _crossing(t, dev, max(opts.fit_departure_m, 10.0 * threshold), first - 1)
    if t1 is None or t8 is None or t_end is None:
        return _failure(f"the departure never reaches {max(opts.fit_departure_m, 10 * threshold):.3g} m: "
                        "too short a segment after the release", shim, model, noise)
    tr0 = min(2.0 * t1 - t8, t1)
    tau1 = max(t1 - tr0, 1e-6)
    c0 = 6.0 * threshold / tau1**3

    lo = int(np.searchsorted(t, tr0 - opts.baseline_s, side="left"))
    hi = int(np.searchsorted(t, t_end, side="right"))
    tf, yf = t[lo:hi], gap[lo:hi]
    if np.count_nonzero(tf < tr0) < MIN_HELD_SAMPLES or tf.size < 8:
        return _failure("too few held samples before the release to fit the departure", shim, model, noise)

    n_free = 4 if model == "linearised" else 3  # "cubic": w = 0
    scale = np.array([max(noise, 1e-7), max(tau1, float(np.median(np.diff(tf)))), c0, 1e4])

    def residual(p: FloatArray) -> FloatArray:  # p = (held gap, t_r, c, w^2): w^2 keeps d/dp at w = 0
        omega2 = float(p[3]) if n_free == 4 else 0.0
        return (p[0] + p[2] * _departure(tf - p[1], omega2) - yf) / scale[0]

    omega2_0 = min(2.0 * 9.8 / shim, 0.25 * MAX_OMEGA_RAD_S**2)  # w^2 = 2 g / (g + x0) with x0 = 0 to start
    p0 = np.array([held0, tr0, c0, omega2_0])[:n_free]
    lower = np.array([held0 - 10 * threshold, tf[0], c0 * 1e-3, 0.0])[:n_free]
    upper = np.array([held0 + 10 * threshold, tf[-1], c0 * 1e3, MAX_OMEGA_RAD_S**2])[:n_free]
    try:
        fit = optimize.least_squares(residual, p0, bounds=(lower, upper), x_scale=scale[:n_free], method="trf")
    except (ValueError, np.linalg.LinAlgError) as exc:
        return _failure(f"departure fit failed: {exc}", shim, model, noise)
    if not fit.success:
        return _failure(f"departure fit did not converge: {fit.message}", shim, model, noise)
    p = fit.x
    held, tr, c = float(p[0]), float(p[1]), float(p[2])
    omega = float(np.sqrt(p[3])) if n_free == 4 else 0.0
    dof = tf.size - p.size
    rss = float(np.sum((fit.fun * scale[0]) ** 2))
    jac = fit.jac * scale[0]
    # White part: the residual variance, floored at the sensor's noise (the held samples of an
    # undithered quantised gap fit exactly and would dilute it). Correlated part: the held level
    # read through the quantiser is off by one unknown value within +-q/2 (variance q^2/12,
    # averaged away by noise as exp(-2 pi^2 sigma^2 / q^2)), propagated by the Gauss-Newton map.
    white = max(rss / max(dof, 1), noise**2)
    sigma = opts.gap_noise_m if opts.gap_noise_m is not None else estimated
    offset_var = q * q / 12.0 * np.exp(-2.0 * np.pi**2 * sigma**2 / q**2) if q else 0.0
    norms = np.linalg.norm(jac, axis=0)
    if not (np.isfinite(norms).all() and (norms > 0).all()):
        return _failure("departure fit: a parameter does not affect the fit (singular Jacobian)", shim, model, noise)
    try:  # the columns differ by ten orders of magnitude: invert the column-normalised matrix
        jn = jac / norms
        jtj_inv = np.linalg.inv(jn.T @ jn) / np.outer(norms, norms)
    except np.linalg.LinAlgError:
        return _failure("departure fit: singular Jacobian", shim, model, noise)
    held_rows = (tf < tr).astype(float)
    shift = jtj_inv @ (jac.T @ held_rows)  # parameter change per unit offset of the held samples
    tr_se = float(np.sqrt(max(white * jtj_inv[1, 1], 0.0) + offset_var * shift[1] ** 2))

    # The current at t_r: a straight line over the window ending at t_r.
    if np.count_nonzero(t < tr) < MIN_HELD_SAMPLES:
        return _failure(f"released within the first {np.count_nonzero(t < tr)} samples: no held part to fit",
                        shim, model, noise)
    if tr - float(t[0]) < opts.current_window_s:
        return _failure(f"only {tr - float(t[0]):.3g} s of record before the release, shorter than "
                        f"current_window_s = {opts.current_window_s} s", shim, model, noise)
    win = (t >= tr - opts.current_window_s) & (t <= tr)
    if np.count_nonzero(win) < 3:
        return _failure(f"fewer than 3 current samples in the {opts.current_window_s} s before the release",
                        shim, model, noise)
    X = np.column_stack([np.ones(np.count_nonzero(win)), t[win] - tr])
    coef, *_ = np.linalg.lstsq(X, cur[win], rcond=None)
    res = cur[win] - X @ coef
    s2 = float(res @ res) / max(X.shape[0] - 2, 1)
    cov_i = s2 * np.linalg.inv(X.T @ X)
    i_r, slope = float(coef[0]), float(coef[1])
    i_se = float(np.sqrt(cov_i[0, 0] + (slope * tr_se) ** 2))
    q_t = _t_quantile(opts.confidence, max(X.shape[0] - 2, 1))
    return DropOffResult(
        success=True,
        message=f"released at {tr:.6g} s ({model} departure fit over {tf.size} samples)",
        shim_gap_m=shim,
        drop_current_a=i_r,
        drop_current_a_se=i_se,
        drop_current_a_ci=_interval(i_r, i_se, q_t),
        release_time_s=tr,
        release_time_s_se=tr_se,
        ramp_rate_a_per_s=-slope,
        held_gap_m=held,
        departure_m_per_s3=c,
        omega_rad_s=omega,
        departure_model=model,
        gap_noise_m=float(noise),
        fit_rms_m=float(np.sqrt(rss / tf.size)),
        n_fit_samples=int(tf.size),
    )
