"""The coil's L and R from a sine test through a series resistor (Hata 1998, section 5.1.3).

The coil in series with a small resistor ``r`` (1.30 ohm) is driven by a voltage sine ``Vin`` on a
DC bias; ``Vout = r i`` across ``r``. At each frequency the gain ``A = |Vout| / |Vin|`` and the lag
``phi`` of ``Vout`` behind ``Vin`` (0 < phi < pi/2 for an R-L coil) give eq. (5.3):

    L = r sin(phi) / (w A),     R = r cos(phi) / A - r.

``R`` is ill-conditioned at high frequency: with ``phi`` near pi/2, ``dR / R = -(w L / R) dphi``
(65 at 300 Hz for Hata's coil), so a phase error of 1e-4 rad is 0.65 % of R there.

Sampling. ``hold="none"``: both signals are samples of continuous signals at the same instants
(an analogue generator, as Hata's). When the rig's own DAC applies ``Vin`` (``vin_v[k]`` held from
``time_s[k]`` to ``time_s[k+1]``, ``vout_v[k]`` sampled at ``time_s[k]`` before ``vin_v[k]`` acts),
the sampled ratio is the zero-order-hold discretisation ``G(z) = (1 - 1/z) Z{H(s)/s}``, which lags
the continuous ``H(jw)`` by about half a sample, ``w dt / 2``: uncorrected, at 300 Hz sampled at
1 kHz (0.94 rad) L comes out 49 % and R 4600 % low (R negative); at 10 kHz (94 mrad) L 0.4 % and R
614 % low. ``hold="half_sample"`` removes that delay (any plant; exact to first order in ``w dt``;
what is left at 300 Hz: L -14 %, R -43 % at 1 kHz, L -0.15 %, R -0.3 % at 10 kHz);
``hold="zoh_rl"`` inverts the ZOH map of a first-order lag exactly: with
``G = K (1 - a) / (e^{j w dt} - a)``, ``K (1 - a) = sin(w dt) / Im(1/G)``,
``a = cos(w dt) - K (1 - a) Re(1/G)``, and ``H = K / (1 + j w tau)``, ``tau = -dt / ln a``: per
frequency, the R-L circuit whose sampled response is the measured one (eq. (5.3)'s own reading).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._common import (
    FloatArray,
    check_confidence,
    increasing,
    interval,
    nonnegative,
    plain,
    positive,
    same_length,
    t_quantile,
    vector,
)
from .errors import IdentificationInputError

__all__ = ["CoilParameters", "SineResponse", "coil_parameters", "coil_parameters_from_responses", "sine_response"]

HOLDS = ("none", "half_sample", "zoh_rl")
MAX_RELATIVE_SE = 0.3  # an input amplitude less certain than this is no sine test


@dataclass(frozen=True)
class SineResponse:
    """Result of :func:`sine_response` at ``frequency_hz``.

    ``gain`` (``|Vout| / |Vin|``) and ``phase_rad`` (Vout's lag) after the ``hold`` correction,
    ``raw_gain``/``raw_phase_rad`` before it; ``*_se`` are standard errors from the fit residuals
    (white-noise assumption). Amplitudes and offsets in V; the fit used ``n_periods`` whole periods
    (``n_samples`` samples) after the settling time. ``success`` False (``message`` says why): no
    usable input amplitude, or a response the ``zoh_rl`` inversion cannot read as a first-order lag.
    """

    success: bool
    message: str
    frequency_hz: float
    gain: float
    gain_se: float
    phase_rad: float
    phase_rad_se: float
    raw_gain: float
    raw_phase_rad: float
    hold: str
    vin_amplitude_v: float
    vout_amplitude_v: float
    vin_offset_v: float
    vout_offset_v: float
    vin_residual_rms_v: float
    vout_residual_rms_v: float
    n_periods: int
    n_samples: int

    def to_dict(self) -> dict[str, object]:
        """JSON-able form."""
        out: dict[str, object] = plain(self)
        return out


def _phasor(t: FloatArray, v: FloatArray, omega: float) -> tuple[complex, float, float, float, float]:
    """``v ~ c0 + Re(P e^{jwt})`` by least squares: ``P``, ``var(ln|P|)``, ``var(arg P)``, ``c0``, rms."""
    design = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    coef, *_ = np.linalg.lstsq(design, v, rcond=None)
    res = v - design @ coef
    s2 = float(res @ res) / max(t.size - 3, 1)
    cov = s2 * np.linalg.inv(design.T @ design)
    a, b = float(coef[1]), float(coef[2])
    m2 = a * a + b * b
    if m2 == 0.0:
        return 0j, math.inf, math.inf, float(coef[0]), float(np.sqrt(np.mean(res**2)))
    var_ln = (a * a * cov[1, 1] + b * b * cov[2, 2] + 2 * a * b * cov[1, 2]) / (m2 * m2)
    var_arg = (b * b * cov[1, 1] + a * a * cov[2, 2] - 2 * a * b * cov[1, 2]) / (m2 * m2)
    return complex(a, -b), float(var_ln), float(var_arg), float(coef[0]), float(np.sqrt(np.mean(res**2)))


def _zoh_rl(ratio: complex, theta: float, omega: float, dt: float) -> complex | None:
    """The continuous first-order response whose ZOH-sampled ratio is ``ratio`` (None: no such lag)."""
    inv = 1.0 / ratio
    if inv.imag <= 0 or not 0 < theta < math.pi:
        return None
    beta = math.sin(theta) / inv.imag
    a = math.cos(theta) - beta * inv.real
    if not 0.0 < a < 1.0:
        return None
    tau = -dt / math.log(a)
    return (beta / (1.0 - a)) / (1.0 + 1j * omega * tau)


def _correct(ratio: complex, hold: str, theta: float, omega: float, dt: float) -> complex | None:
    if hold == "half_sample":
        return ratio * complex(math.cos(theta / 2), math.sin(theta / 2))
    if hold == "zoh_rl":
        return _zoh_rl(ratio, theta, omega, dt)
    return ratio


def sine_response(
    time_s: FloatArray,
    vin_v: FloatArray,
    vout_v: FloatArray,
    frequency_hz: float,
    *,
    settle_s: float = 0.0,
    hold: Literal["none", "half_sample", "zoh_rl"] = "none",
) -> SineResponse:
    """Gain and phase lag of ``vout_v`` against ``vin_v`` at ``frequency_hz``.

    Each signal is fitted by linear least squares on ``[1, cos wt, sin wt]`` (the DC bias is the
    first column) over the whole periods that fit after ``time_s[0] + settle_s``.

    Parameters
    ----------
    time_s, vin_v, vout_v : ndarray, shape (n,)
        Strictly increasing time (s; uniform for a ``hold`` correction), input and output voltage (V).
    frequency_hz : float
        The sine's frequency, below the Nyquist frequency of the record.
    settle_s : float
        Record skipped at the start (the transient of the bias and the sine), s.
    hold : {"none", "half_sample", "zoh_rl"}
        How ``vin_v`` reached the coil (module docstring).

    Raises
    ------
    IdentificationInputError
        Bad arrays, a frequency at or above Nyquist, no whole period after ``settle_s``, a
        non-uniform time axis with a ``hold`` correction, an unknown ``hold``.
    """
    t = vector(time_s, "time_s", min_length=8)
    vin = vector(vin_v, "vin_v")
    vout = vector(vout_v, "vout_v")
    same_length(t, "time_s", vin, "vin_v")
    same_length(t, "time_s", vout, "vout_v")
    increasing(t)
    f = positive(frequency_hz, "frequency_hz")
    settle = nonnegative(settle_s, "settle_s")
    if hold not in HOLDS:
        raise IdentificationInputError("hold", f"must be one of {HOLDS}, not {hold!r}")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if hold != "none" and float(np.max(np.abs(steps - dt))) > 1e-6 * dt:
        raise IdentificationInputError("time_s", f"hold={hold!r} needs uniform sampling")
    if not f < 0.5 / dt:
        raise IdentificationInputError("frequency_hz", f"{f} Hz is not below the Nyquist frequency {0.5 / dt:.6g} Hz")
    t0 = float(t[0]) + settle
    n_periods = math.floor((float(t[-1]) + dt - t0) * f + 1e-9)
    window = (t >= t0 - 1e-9 * dt) & (t < t0 + n_periods / f - 1e-9 * dt)
    if n_periods < 1 or np.count_nonzero(window) < 8:
        raise IdentificationInputError("settle_s", f"leaves no whole period of {f} Hz (8+ samples) in the record")
    tw = t[window] - t0
    omega = 2.0 * math.pi * f
    p_in, vln_in, varg_in, dc_in, rms_in = _phasor(tw, vin[window], omega)
    p_out, vln_out, varg_out, dc_out, rms_out = _phasor(tw, vout[window], omega)
    nan = float("nan")

    def result(ok: bool, message: str, ratio: complex | None, raw: complex | None,
               se_ln: float, se_arg: float) -> SineResponse:
        gain = abs(ratio) if ratio is not None else nan
        return SineResponse(
            success=ok, message=message, frequency_hz=f, gain=gain, gain_se=gain * se_ln,
            phase_rad=-float(np.angle(ratio)) if ratio is not None else nan, phase_rad_se=se_arg,
            raw_gain=abs(raw) if raw is not None else nan,
            raw_phase_rad=-float(np.angle(raw)) if raw is not None else nan, hold=hold,
            vin_amplitude_v=abs(p_in), vout_amplitude_v=abs(p_out), vin_offset_v=dc_in, vout_offset_v=dc_out,
            vin_residual_rms_v=rms_in, vout_residual_rms_v=rms_out, n_periods=int(n_periods),
            n_samples=int(tw.size),
        )

    scale_in = abs(dc_in) + float(np.max(np.abs(vin[window] - dc_in)))
    if abs(p_in) <= 1e-9 * scale_in or not math.isfinite(vln_in) or vln_in > MAX_RELATIVE_SE**2:
        return result(False, f"vin_v has no component at {f} Hz (amplitude {abs(p_in):.3g} V, relative "
                      f"standard error {math.sqrt(vln_in):.3g})", None, None, nan, nan)
    raw = p_out / p_in
    theta = omega * dt
    corrected = _correct(raw, hold, theta, omega, dt)
    if corrected is None:
        return result(False, f"at {f} Hz the sampled response is not that of a first-order lag (zoh_rl)",
                      None, raw, nan, nan)
    se_ln, se_arg = math.sqrt(vln_in + vln_out), math.sqrt(varg_in + varg_out)
    if hold == "zoh_rl":  # propagate (ln|G|, arg G) -> (ln|H|, arg H) by central differences
        jac = np.empty((2, 2))
        for j, (dl, da) in enumerate(((1e-6, 0.0), (0.0, 1e-6))):
            hi = _correct(raw * np.exp(dl + 1j * da), hold, theta, omega, dt)
            lo = _correct(raw * np.exp(-dl - 1j * da), hold, theta, omega, dt)
            if hi is None or lo is None:
                return result(False, f"at {f} Hz the zoh_rl inversion is at its edge", None, raw, nan, nan)
            jac[:, j] = [(math.log(abs(hi)) - math.log(abs(lo))) / 2e-6,
                         float(np.angle(hi / lo)) / 2e-6]
        cov = jac @ np.diag([se_ln**2, se_arg**2]) @ jac.T
        se_ln, se_arg = math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])
    return result(True, f"{n_periods} periods, {tw.size} samples, hold {hold}", corrected, raw, se_ln, se_arg)


@dataclass(frozen=True, eq=False)
class CoilParameters:
    """Result of :func:`coil_parameters` (Hata Table 5.1.5).

    Per frequency: ``inductance_per_frequency_h``, ``resistance_per_frequency_ohm`` (and their
    standard errors if the gain's and phase's were given, else ``None``). Nominal values
    ``inductance_h`` (L0) and ``resistance_ohm`` (R0): the means over the ``n_nominal`` points at or
    below ``nominal_below_hz``, with Student-t intervals from their spread; ``*_min``/``*_max`` over
    every frequency. ``success`` False: some phase lies outside (0, pi/2), so that point is no R-L
    coil (its L or R is negative); ``message`` names the frequencies; the values are still given.
    """

    success: bool
    message: str
    frequency_hz: FloatArray
    series_resistor_ohm: float
    nominal_below_hz: float
    confidence: float
    inductance_per_frequency_h: FloatArray
    resistance_per_frequency_ohm: FloatArray
    inductance_per_frequency_h_se: FloatArray | None
    resistance_per_frequency_ohm_se: FloatArray | None
    inductance_h: float
    inductance_h_ci: tuple[float, float]
    resistance_ohm: float
    resistance_ohm_ci: tuple[float, float]
    n_nominal: int
    inductance_min_h: float
    inductance_max_h: float
    resistance_min_ohm: float
    resistance_max_ohm: float

    def to_dict(self) -> dict[str, object]:
        """JSON-able form."""
        out: dict[str, object] = plain(self)
        return out


def coil_parameters(
    frequency_hz: FloatArray,
    gain: FloatArray,
    phase_rad: FloatArray,
    series_resistor_ohm: float,
    nominal_below_hz: float = 10.0,
    *,
    gain_se: FloatArray | None = None,
    phase_rad_se: FloatArray | None = None,
    confidence: float = 0.95,
) -> CoilParameters:
    """L and R per frequency by eq. (5.3), the nominal L0, R0 and the ranges (Table 5.1.5).

    ``frequency_hz``, ``gain``, ``phase_rad`` (shape (n,), repeated frequencies allowed: Hata ran 23
    frequencies 10 times); at least 2 points at or below ``nominal_below_hz`` (Hata: 10 Hz, the
    band the levitated ball lives in). ``gain_se``/``phase_rad_se`` give per-point standard errors
    of L and R (delta method).
    """
    fr = vector(frequency_hz, "frequency_hz")
    a = vector(gain, "gain")
    phi = vector(phase_rad, "phase_rad")
    same_length(fr, "frequency_hz", a, "gain")
    same_length(fr, "frequency_hz", phi, "phase_rad")
    if not (fr > 0).all():
        raise IdentificationInputError("frequency_hz", "must be positive")
    if not (a > 0).all():
        raise IdentificationInputError("gain", "must be positive")
    r = positive(series_resistor_ohm, "series_resistor_ohm")
    below = positive(nominal_below_hz, "nominal_below_hz")
    conf = check_confidence(confidence)
    nominal = fr <= below
    n_nom = int(np.count_nonzero(nominal))
    if n_nom < 2:
        raise IdentificationInputError("nominal_below_hz", f"{n_nom} point(s) at or below {below} Hz: need 2")
    w = 2.0 * math.pi * fr
    ind = r * np.sin(phi) / (w * a)
    res = r * np.cos(phi) / a - r
    ind_se = res_se = None
    if gain_se is not None or phase_rad_se is not None:
        sa = np.zeros_like(a) if gain_se is None else vector(gain_se, "gain_se")
        sp = np.zeros_like(a) if phase_rad_se is None else vector(phase_rad_se, "phase_rad_se")
        same_length(fr, "frequency_hz", sa, "gain_se")
        same_length(fr, "frequency_hz", sp, "phase_rad_se")
        rel_a = sa / a  # dL/L = -dA/A + cot(phi) dphi ; dR = -(R + r) dA/A - r sin(phi)/A dphi
        ind_se = np.abs(ind) * np.sqrt(rel_a**2 + (sp / np.tan(phi)) ** 2)
        res_se = np.sqrt(((res + r) * rel_a) ** 2 + (r * np.sin(phi) / a * sp) ** 2)
    q = t_quantile(conf, n_nom - 1)

    def mean_ci(v: FloatArray) -> tuple[float, tuple[float, float]]:
        m = float(np.mean(v))
        return m, interval(m, float(np.std(v, ddof=1)) / math.sqrt(v.size), q)

    l0, l0_ci = mean_ci(ind[nominal])
    r0, r0_ci = mean_ci(res[nominal])
    bad = fr[(phi <= 0) | (phi >= math.pi / 2)]
    message = (f"L0, R0 from {n_nom} points at or below {below} Hz" if bad.size == 0 else
               f"phase outside (0, pi/2) (no R-L coil) at {', '.join(f'{v:g}' for v in bad)} Hz")
    return CoilParameters(
        success=bad.size == 0, message=message, frequency_hz=fr, series_resistor_ohm=r, nominal_below_hz=below,
        confidence=conf, inductance_per_frequency_h=ind, resistance_per_frequency_ohm=res,
        inductance_per_frequency_h_se=ind_se, resistance_per_frequency_ohm_se=res_se,
        inductance_h=l0, inductance_h_ci=l0_ci, resistance_ohm=r0, resistance_ohm_ci=r0_ci, n_nominal=n_nom,
        inductance_min_h=float(ind.min()), inductance_max_h=float(ind.max()),
        resistance_min_ohm=float(res.min()), resistance_max_ohm=float(res.max()),
    )


def coil_parameters_from_responses(
    responses: Sequence[SineResponse], series_resistor_ohm: float, nominal_below_hz: float = 10.0,
    *, confidence: float = 0.95,
) -> CoilParameters:
    """:func:`coil_parameters` of the successful :func:`sine_response` results (with their errors)."""
    ok = [s for s in responses if s.success]
    if not ok:
        raise IdentificationInputError("responses", "holds no successful sine response")
    return coil_parameters(
        np.array([s.frequency_hz for s in ok]), np.array([s.gain for s in ok]), np.array([s.phase_rad for s in ok]),
        series_resistor_ohm, nominal_below_hz, gain_se=np.array([s.gain_se for s in ok]),
        phase_rad_se=np.array([s.phase_rad_se for s in ok]), confidence=confidence,
    )
