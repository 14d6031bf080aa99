"""Sine test and eq. (5.3) against the exact series R-L-r response (Hata section 5.1.3, Table 5.1.5).

Coil L0 = 0.859 H, R0 = 24.8 ohm, r = 1.30 ohm; Vin = 20.6 V bias (I = 0.789 A) + 10 V sine, its
record quantised to the 12-bit DAC step over 100 V (24.4 mV) with 10 mV dither; Vout with 10 uV
Gaussian noise; 2 s per frequency (synth_identification.rl_sine_test).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from synth_identification import L0_H, R0_OHM, R_SERIES_OHM, rl_sine_test

from maglev_experiments.identification import (
    IdentificationInputError,
    coil_parameters,
    coil_parameters_from_responses,
    sine_response,
)

FREQS_HZ = [1, 2, 3, 5, 7, 10, 15, 20, 30, 50, 70, 100, 150, 200, 250, 300]


def _l_r(resp):
    w = 2 * math.pi * resp.frequency_hz
    return (R_SERIES_OHM * math.sin(resp.phase_rad) / (w * resp.gain),
            R_SERIES_OHM * math.cos(resp.phase_rad) / resp.gain - R_SERIES_OHM)


def _zoh_ratio(f_hz, dt):
    """The exact sampled ratio of the ZOH-driven first-order lag: K (1 - a) / (e^{j w dt} - a)."""
    r_tot = R0_OHM + R_SERIES_OHM
    a = math.exp(-dt * r_tot / L0_H)
    return (R_SERIES_OHM / r_tot) * (1 - a) / (np.exp(1j * 2 * math.pi * f_hz * dt) - a)


def test_continuous_sine_test_gives_l_and_r_within_half_a_percent_at_10_khz():
    responses = []
    for f in FREQS_HZ:
        t, vin, vout = rl_sine_test(f, vin_noise_v=10e-3, seed=f)
        resp = sine_response(t, vin, vout, f, settle_s=0.5)
        assert resp.success, resp.message
        assert resp.vin_offset_v == pytest.approx(20.6, abs=0.01)
        assert resp.vin_amplitude_v == pytest.approx(10.0, rel=1e-3)
        assert resp.n_periods == math.floor(1.5 * f + 1e-9)
        ll, rr = _l_r(resp)
        assert ll == pytest.approx(L0_H, rel=5e-3), f
        assert rr == pytest.approx(R0_OHM, rel=5e-3), f
        responses.append(resp)
    params = coil_parameters_from_responses(responses, R_SERIES_OHM)
    assert params.success and params.n_nominal == 6
    assert params.inductance_h == pytest.approx(L0_H, rel=1e-3)
    assert params.resistance_ohm == pytest.approx(R0_OHM, rel=1e-3)
    assert params.inductance_h_ci[0] < params.inductance_h < params.inductance_h_ci[1]
    assert params.inductance_per_frequency_h_se is not None
    assert json.loads(json.dumps(params.to_dict()))["inductance_h"] == pytest.approx(params.inductance_h)
    assert json.loads(json.dumps(responses[0].to_dict()))["hold"] == "none"


def test_standard_errors_predict_the_error_of_r_at_high_frequency():
    """With a 16-bit ADC's noise on Vout (88 uV rms) R at 300 Hz is off by about 1 %: dR/R =
    -(w L / R) dphi, 65 dphi there. The stated standard errors account for it."""
    for f in (100, 200, 300):
        t, vin, vout = rl_sine_test(f, vout_noise_v=88e-6, seed=10 + f)
        resp = sine_response(t, vin, vout, f, settle_s=0.5)
        params = coil_parameters([1.0, 2.0, f], [resp.gain] * 3, [resp.phase_rad] * 3, R_SERIES_OHM,
                                 gain_se=[resp.gain_se] * 3, phase_rad_se=[resp.phase_rad_se] * 3)
        r_se = params.resistance_per_frequency_ohm_se
        assert r_se is not None
        assert r_se[2] == pytest.approx(R0_OHM * 2 * math.pi * f * L0_H / R0_OHM * resp.phase_rad_se, rel=0.05)
        assert abs(params.resistance_per_frequency_ohm[2] - R0_OHM) < 4 * r_se[2]


@pytest.mark.parametrize("rate_hz", [1000.0, 10000.0])
def test_zoh_record_is_the_discretised_lag_and_zoh_rl_inverts_it(rate_hz):
    """The DAC holds Vin: the sampled ratio is G(e^{j w dt}) (closed form), not H(jw). hold="none"
    reads G as is (1 kHz, 300 Hz: L -49 %, R -4600 %); "half_sample" leaves the second-order
    error; "zoh_rl" gives L and R within 0.5 %."""
    dt = 1.0 / rate_hz
    for f in (10, 100, 300):
        t, vin, vout = rl_sine_test(f, rate_hz=rate_hz, hold="zoh", seed=f)
        raw = sine_response(t, vin, vout, f, settle_s=0.5)
        g = _zoh_ratio(f, dt)
        assert raw.gain == pytest.approx(abs(g), rel=2e-3)
        assert raw.phase_rad == pytest.approx(-np.angle(g), abs=2e-3)
        half = sine_response(t, vin, vout, f, settle_s=0.5, hold="half_sample")
        assert half.phase_rad == pytest.approx(raw.phase_rad - math.pi * f * dt, abs=1e-12)
        assert half.raw_phase_rad == raw.phase_rad
        exact = sine_response(t, vin, vout, f, settle_s=0.5, hold="zoh_rl")
        ll, rr = _l_r(exact)
        assert ll == pytest.approx(L0_H, rel=5e-3)
        assert rr == pytest.approx(R0_OHM, rel=5e-3)
        assert exact.phase_rad_se > 0 and exact.gain_se > 0
    ll_raw, _ = _l_r(raw)
    ll_half, rr_half = _l_r(half)
    h = 1 / (R0_OHM + R_SERIES_OHM + 1j * 2 * math.pi * 300 * L0_H)  # the continuous admittance
    g_half = _zoh_ratio(300, dt) * np.exp(1j * math.pi * 300 * dt) / R_SERIES_OHM
    expected_half = abs(h) / abs(g_half) * math.sin(-np.angle(g_half)) / math.sin(-np.angle(h)) - 1
    assert ll_half / L0_H - 1 == pytest.approx(expected_half, abs=2e-3)
    if rate_hz == 1000.0:
        assert ll_raw / L0_H - 1 == pytest.approx(-0.488, abs=0.005)
        assert ll_half / L0_H - 1 == pytest.approx(-0.142, abs=0.005)
        assert rr_half / R0_OHM - 1 == pytest.approx(-0.43, abs=0.02)


def test_table_5_1_5_from_frequency_dependent_l_and_r():
    """Gain and phase made from L(f), R(f) spanning Table 5.1.5's ranges; L0, R0 are the means at or
    below 10 Hz, the ranges the extremes over all frequencies."""
    f = np.array([1, 2, 5, 10, 10, 20, 50, 100, 300.0])
    ll = np.array([1.09, 0.95, 0.80, 0.80, 0.77, 0.75, 0.70, 0.68, 0.652])
    rr = np.array([19.9, 24.0, 26.0, 28.0, 26.1, 27.0, 29.0, 30.0, 32.0])
    z = rr + R_SERIES_OHM + 1j * 2 * np.pi * f * ll
    gain = R_SERIES_OHM / np.abs(z)
    phase = np.angle(z)  # Vout lags Vin by arg(Z)
    p = coil_parameters(f, gain, phase, R_SERIES_OHM)
    assert p.inductance_per_frequency_h == pytest.approx(ll, rel=1e-12)
    assert p.resistance_per_frequency_ohm == pytest.approx(rr, rel=1e-12)
    assert p.n_nominal == 5
    assert p.inductance_h == pytest.approx(np.mean(ll[:5]), rel=1e-12)
    assert p.resistance_ohm == pytest.approx(np.mean(rr[:5]), rel=1e-12)
    half = 2.7764451051977987 * np.std(ll[:5], ddof=1) / math.sqrt(5)  # t_{0.975, 4}
    assert p.inductance_h_ci == pytest.approx((p.inductance_h - half, p.inductance_h + half), rel=1e-9)
    assert (p.inductance_min_h, p.inductance_max_h) == pytest.approx((0.652, 1.09))
    assert (p.resistance_min_ohm, p.resistance_max_ohm) == pytest.approx((19.9, 32.0))
    assert p.inductance_per_frequency_h_se is None
    assert p.to_dict()["n_nominal"] == 5


def test_failures_and_bad_input():
    t, vin, vout = rl_sine_test(10.0, duration_s=1.0)
    flat = sine_response(t, np.full_like(vin, 20.6), vout, 10.0)
    assert not flat.success and "no component" in flat.message
    with pytest.raises(IdentificationInputError, match="frequency_hz"):
        sine_response(t, vin, vout, 6000.0)
    with pytest.raises(IdentificationInputError, match="settle_s"):
        sine_response(t, vin, vout, 10.0, settle_s=0.95)
    with pytest.raises(IdentificationInputError, match="vout_v"):
        sine_response(t, vin, vout[:-1], 10.0)
    jitter = t + np.r_[0.0, np.full(t.size - 1, 1e-6)]
    with pytest.raises(IdentificationInputError, match="time_s"):
        sine_response(jitter, vin, vout, 10.0, hold="zoh_rl")
    with pytest.raises(IdentificationInputError, match="hold"):
        sine_response(t, vin, vout, 10.0, hold="foh")  # type: ignore[arg-type]
    with pytest.raises(IdentificationInputError, match="nominal_below_hz"):
        coil_parameters([5.0, 50.0], [0.04, 0.01], [0.3, 1.2], R_SERIES_OHM)
    with pytest.raises(IdentificationInputError, match="gain"):
        coil_parameters([1.0, 5.0], [0.04, -0.01], [0.3, 1.2], R_SERIES_OHM)
    odd = coil_parameters([1.0, 5.0, 300.0], [0.04, 0.02, 0.001], [0.2, 0.8, 1.6], R_SERIES_OHM)
    assert not odd.success and "300" in odd.message and odd.resistance_per_frequency_ohm[2] < 0
