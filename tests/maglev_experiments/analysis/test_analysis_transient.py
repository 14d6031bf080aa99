"""Impulse/step metrics against closed forms (exponential decay: settling time tau ln(A / band))."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_experiments.analysis import AnalysisInputError, TransientOptions, transient_metrics

DT = 1e-3


def decay(a_m=1e-3, tau_s=0.1, target_m=5e-3, t_event_s=1.0, t_end_s=4.0):
    t = np.arange(0.0, t_end_s, DT)
    y = np.where(t < t_event_s, target_m, target_m + a_m * np.exp(-(t - t_event_s) / tau_s))
    return t, y


def test_exponential_decay_settling_time_closed_form():
    """1 mm impulse amplitude as in Hasegawa et al. Sec. 6.3; 2 % band -> tau ln 50."""
    t, y = decay()
    m = transient_metrics(t, y, t_event_s=1.0, target_m=5e-3, options=TransientOptions(band_fraction=0.02))
    assert m.peak_deviation_m == pytest.approx(1e-3, rel=1e-9)
    assert m.peak_time_s == pytest.approx(0.0)
    assert m.settled and m.settling_time_s == pytest.approx(0.1 * np.log(50), abs=DT)
    assert m.band_m == pytest.approx(2e-5)
    assert m.steady_state_error_m == pytest.approx(0.0, abs=1e-12)


def test_absolute_band_and_steady_state_error():
    """Hata Table 8.2.1: setpoint 4.10 mm, average 4.02 mm -> error -0.08 mm."""
    t, y = decay(a_m=-0.5e-3, tau_s=0.05, target_m=4.02e-3)
    rng = np.random.default_rng(0)
    y = y + rng.normal(0, 1e-6, y.shape)
    m = transient_metrics(t, y, t_event_s=1.0, target_m=4.10e-3, options=TransientOptions(band_m=1e-5))
    assert m.peak_deviation_m == pytest.approx(-0.5e-3, abs=5e-6)
    assert m.settling_time_s == pytest.approx(0.05 * np.log(0.5e-3 / 1e-5), abs=0.01)
    assert m.steady_state_error_m == pytest.approx(-0.08e-3, abs=1e-6)
    assert m.mean_abs_error_m == pytest.approx(0.08e-3, abs=1e-6)
    assert m.steady_state_std_m == pytest.approx(1e-6, rel=0.2)


def test_sustained_oscillation_is_reported_unsettled():
    t = np.arange(0.0, 3.0, DT)
    y = 5e-3 + np.where(t > 1.0, 1e-4 * np.sin(2 * np.pi * 5 * t), 0.0)
    m = transient_metrics(t, y, t_event_s=1.0, options=TransientOptions(band_m=1e-5))
    assert not m.settled and m.settling_time_s is None and "still outside" in m.message
    assert m.steady_state_error_m is None


def test_bad_arguments_raise():
    t, y = decay()
    with pytest.raises(AnalysisInputError, match="t_event_s"):
        transient_metrics(t, y, t_event_s=10.0)
    with pytest.raises(AnalysisInputError, match="tail_s"):
        transient_metrics(t, y, t_event_s=1.0, options=TransientOptions(tail_s=3.5))
    with pytest.raises(AnalysisInputError, match="band_fraction"):
        TransientOptions(band_fraction=1.5)
