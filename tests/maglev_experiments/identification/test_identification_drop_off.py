"""Drop-off current of a shim segment against synthetic releases with a known answer.

The truth is ``i* = (g + x0) sqrt(M g / k)`` (Hata Table 5.1.1 values, synth_identification); the
records come from the nonlinear fall at 1 kHz, the gap quantised to the hata1998 ADC count
(0.305 um), the current with 1 mA Gaussian noise. The requirement: the error well below 0.3 % of i*.
"""

from __future__ import annotations

import numpy as np
import pytest
from synth_identification import GAP_QUANTUM_M, shim_release

from maglev_experiments.identification import DropOffOptions, IdentificationInputError, drop_off_current

SHIMS_M = np.linspace(3.0e-3, 8.8e-3, 6)  # i* from 0.30 to 1.72 A
SEEDS = range(5)


def _run(shim_m, seed, *, gap_noise_m=0.0, ramp=0.1, model="linearised"):
    t, gap, cur, t_r, i_star = shim_release(shim_m, ramp_a_per_s=ramp, seed=seed, gap_noise_m=gap_noise_m)
    opts = DropOffOptions(gap_quantum_m=GAP_QUANTUM_M, gap_noise_m=gap_noise_m, departure_model=model)
    return drop_off_current(t, gap, cur, shim_m, options=opts), t_r, i_star, (t, gap, cur)


@pytest.mark.parametrize("gap_noise_m, bound", [(0.0, 1.0e-3), (1.0e-6, 2.0e-3)])
def test_drop_current_error_well_below_0p3_percent(gap_noise_m, bound):
    """0.1 A/s ramps; measured max 0.076 % (quantised only) and 0.14 % (plus 1 um noise): the current
    noise through the 0.5 s line (2 sigma / sqrt(N) = 9e-5 A) dominates, not the release time."""
    errors, z, covered = [], [], 0
    for shim in SHIMS_M:
        for seed in SEEDS:
            res, _, i_star, _ = _run(shim, seed, gap_noise_m=gap_noise_m)
            assert res.success, res.message
            assert res.shim_gap_m == shim
            assert res.held_gap_m == pytest.approx(shim, abs=GAP_QUANTUM_M + 5 * gap_noise_m)
            assert res.ramp_rate_a_per_s == pytest.approx(0.1, rel=0.02)
            errors.append((res.drop_current_a - i_star) / i_star)
            z.append((res.drop_current_a - i_star) / res.drop_current_a_se)
            covered += res.drop_current_a_ci[0] <= i_star <= res.drop_current_a_ci[1]
    assert np.max(np.abs(errors)) < bound
    assert np.sqrt(np.mean(np.square(z))) < 1.6  # the stated standard error is honest
    assert covered >= 25  # of 30 at 95 %


def test_fit_beats_a_threshold_detector():
    """The first sample 3 counts off the held level is late by (6 d / c)^(1/3), 13 ms at 0.8 A and
    0.1 A/s: the current read there is low by about 0.2 %; the departure fit removes that bias."""
    fit_err, naive_err = [], []
    for shim in SHIMS_M:
        for seed in SEEDS:
            res, _, i_star, (_, gap, cur) = _run(shim, seed)
            j = int(np.flatnonzero(gap - gap[0] > 3 * GAP_QUANTUM_M)[0])
            naive_err.append((cur[j] - i_star) / i_star)
            fit_err.append((res.drop_current_a - i_star) / i_star)
    assert np.mean(naive_err) < -1e-3  # late, so low
    assert abs(np.mean(fit_err)) < 2e-4
    assert np.mean(np.abs(naive_err)) > 4 * np.mean(np.abs(fit_err))


def test_release_time_without_quantisation_is_the_model_bias():
    """Unquantised, noise-free: what is left is the linearisation over 20 um (<= 0.06 ms measured)."""
    for shim in (2.5e-3, 5.0e-3, 8.8e-3):
        t, gap, cur, t_r, i_star = shim_release(shim, ramp_a_per_s=0.05, quantum_m=0.0, current_noise_a=0.0)
        res = drop_off_current(t, gap, cur, shim, options=DropOffOptions(gap_noise_m=1e-9))
        assert res.success
        assert res.release_time_s == pytest.approx(t_r, abs=1e-4)
        assert res.drop_current_a == pytest.approx(i_star, rel=2e-5)
        # w^2 = Kx / M = 2 g / (g + x0) of the linearised departure
        assert res.omega_rad_s == pytest.approx(np.sqrt(2 * 9.8 / (shim - 1.76e-3)), rel=0.05)


def test_cubic_departure_is_late_the_linearised_is_not():
    """Over a 20 um window the magnet's negative stiffness steepens the departure: a pure cubic puts
    t_r 1-6 ms late (measured), the sinh form of the linearised model does not."""
    late_cubic, late_lin = [], []
    for seed in SEEDS:
        cubic, t_r, _, _ = _run(5.0e-3, seed, ramp=0.05, model="cubic")
        lin, _, _, _ = _run(5.0e-3, seed, ramp=0.05)
        assert cubic.omega_rad_s == 0.0 and cubic.departure_model == "cubic"
        late_cubic.append(cubic.release_time_s - t_r)
        late_lin.append(lin.release_time_s - t_r)
    assert np.mean(late_cubic) > 2e-3
    assert abs(np.mean(late_lin)) < 1e-3


def test_segment_without_release_is_an_unsuccessful_result():
    t, gap, cur, _, _ = shim_release(5e-3, release=False)
    res = drop_off_current(t, gap, cur, 5e-3, options=DropOffOptions(gap_quantum_m=GAP_QUANTUM_M))
    assert not res.success and "no release" in res.message
    assert np.isnan(res.drop_current_a) and np.isnan(res.release_time_s)
    assert res.to_dict()["success"] is False


def test_release_without_a_held_part_is_an_unsuccessful_result():
    t, gap, cur, _, _ = shim_release(5e-3, held_s=0.002)
    res = drop_off_current(t, gap, cur, 5e-3, options=DropOffOptions(gap_quantum_m=GAP_QUANTUM_M))
    assert not res.success and "first" in res.message
    t, gap, cur, _, _ = shim_release(5e-3, held_s=0.3)  # held, but shorter than the current window
    res = drop_off_current(t, gap, cur, 5e-3, options=DropOffOptions(gap_quantum_m=GAP_QUANTUM_M))
    assert not res.success and "current_window_s" in res.message
    res = drop_off_current(t, gap, cur, 5e-3, options=DropOffOptions(gap_quantum_m=GAP_QUANTUM_M,
                                                                     current_window_s=0.25))
    assert res.success


def test_bad_input_names_the_argument():
    t, gap, cur, _, _ = shim_release(5e-3)
    bad = gap.copy()
    bad[7] = np.nan
    with pytest.raises(IdentificationInputError, match="gap_m"):
        drop_off_current(t, bad, cur, 5e-3)
    with pytest.raises(IdentificationInputError, match="current_a"):
        drop_off_current(t, gap, cur[:-1], 5e-3)
    with pytest.raises(IdentificationInputError, match="time_s"):
        drop_off_current(t[:10], gap[:10], cur[:10], 5e-3)
    with pytest.raises(IdentificationInputError, match="time_s"):
        drop_off_current(t[::-1], gap, cur, 5e-3)
    with pytest.raises(IdentificationInputError, match="shim_gap_m"):
        drop_off_current(t, gap, cur, -5e-3)
    with pytest.raises(IdentificationInputError, match="fit_departure_m"):
        DropOffOptions(fit_departure_m=0.0)
    with pytest.raises(IdentificationInputError, match="departure_model"):
        DropOffOptions(departure_model="quartic")  # type: ignore[arg-type]
