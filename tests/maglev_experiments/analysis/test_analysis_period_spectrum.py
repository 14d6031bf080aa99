"""Period detection, w/2 line spectra, per-period maxima, phase planes on signals with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from synth_signals import FS_HZ, harmonic_signal

from maglev_experiments.analysis import (
    AnalysisInputError,
    PeriodOptions,
    detect_period,
    half_harmonic_spectrum,
    harmonic_label,
    period_maxima,
    phase_plane,
    poincare_samples,
    whole_periods,
)

F_HZ = 12.2  # Inoue Fig. 6(b): just below the period-doubling point C (12.3 Hz)


def window(n_periods: int, freq_hz: float = F_HZ) -> np.ndarray:
    return np.arange(0, n_periods / freq_hz, 1 / FS_HZ)


def test_labels_are_multiples_of_half_w():
    assert [harmonic_label(k) for k in range(8)] == ["const", "w/2", "w", "3w/2", "2w", "5w/2", "3w", "7w/2"]


def test_period2_signal_has_a_w2_line_of_known_amplitude():
    """Inoue Fig. 6: after C a w/2 component appears (here 0.12 mm beside 0.8 mm at w and 0.05 mm at 2w)."""
    t = window(40)
    lines = {0: (0.03e-3, 0.0), 1: (0.12e-3, 0.4), 2: (0.8e-3, -1.0), 4: (0.05e-3, 0.2)}
    x = harmonic_signal(t, F_HZ, lines)
    spec = half_harmonic_spectrum(t, x, F_HZ, max_multiple=6)
    got = {ln.multiple_of_half_w: ln.amplitude_m for ln in spec}
    for k in range(7):
        assert got[k] == pytest.approx(lines.get(k, (0.0, 0.0))[0], abs=1e-9)
    assert spec[1].freq_hz == pytest.approx(F_HZ / 2)
    n = whole_periods(t[0], t[-1], F_HZ)
    assert detect_period(poincare_samples(t, x, F_HZ, 0.0, n), np.ptp(x)).period == 2


@pytest.mark.parametrize(
    ("lines", "period"),
    [
        ({0: (1e-5, 0), 2: (1e-3, 0.1), 4: (2e-4, 0.5), 6: (5e-5, 0)}, 1),  # Fig. 8(a): const, w, 2w, 3w
        (
            {2: (1e-3, 0.1), 1: (2e-4, 1.0), 3: (1e-4, 0.0), 5: (5e-5, 2.0)},
            2,
        ),  # Fig. 8(b): adds w/2, 3w/2, 5w/2
        ({4: (1e-3, 0.0), 1: (1e-4, 0.3), 2: (1e-4, 0.7)}, 4),  # w/4 (k = 1/2) via 4T repetition
    ],
)
def test_detect_period_1_2_4(lines, period):
    f = 6.9 if period != 4 else 6.87 * 2
    t = window(64, f)
    # period 4: the case's lines are multiples of w/4, i.e. the signal is built at half the forcing frequency
    x = harmonic_signal(t, f / 2 if period == 4 else f, lines)
    n = whole_periods(t[0], t[-1], f)
    assert detect_period(poincare_samples(t, x, f, 0.0, n), np.ptp(x)).period == period


def test_aperiodic_is_a_result_not_an_error():
    t = window(64)
    x = 1e-3 * np.cos(2 * np.pi * F_HZ * t) + 3e-4 * np.cos(2 * np.pi * F_HZ * np.sqrt(2) * t)
    res = detect_period(poincare_samples(t, x, F_HZ, 0.0, whole_periods(t[0], t[-1], F_HZ)), np.ptp(x))
    assert res.period is None and res.success and "aperiodic" in res.message
    short = detect_period(np.zeros(2), 1e-3)
    assert not short.success and short.period is None
    with pytest.raises(AnalysisInputError, match="max_period"):
        PeriodOptions(max_period=6)


def test_period_maxima_alternate_for_period_2():
    """Inoue Fig. 5(a): a 2T solution shows two maxima per frequency.

    x = cos(wt) - 0.2 sin(wt/2) (mm); with s = sin(wt/2): x = 1 - 2 s^2 - 0.2 s, so the even periods
    (s >= 0) peak at |x(s=1)| = 1.2 mm and the odd ones (s <= 0) at x(s=-0.05) = 1.005 mm.
    """
    t = window(20)
    x = harmonic_signal(t, F_HZ, {2: (1e-3, 0.0), 1: (2e-4, np.pi / 2)})
    m = period_maxima(t, x, F_HZ, 0.0, 20)
    assert m.shape == (20,)
    np.testing.assert_allclose(m[0::2], 1.2e-3, rtol=2e-3)
    np.testing.assert_allclose(m[1::2], 1.005e-3, rtol=2e-3)


def test_phase_plane_is_an_ellipse_for_a_sinusoid():
    t = window(10)
    w = 2 * np.pi * F_HZ
    x = 1e-3 * np.sin(w * t)
    ph = phase_plane(t, x, F_HZ, 0.0, 9)
    inner = slice(2, -2)
    np.testing.assert_allclose(
        (ph.x_m[inner] / 1e-3) ** 2 + (ph.v_m_s[inner] / (w * 1e-3)) ** 2, 1.0, atol=2e-3
    )
    np.testing.assert_allclose(ph.poincare_x_m, 0.0, atol=3e-5)  # every t = nT lands on sin(2 pi n) = 0


def test_bad_signals_raise():
    with pytest.raises(AnalysisInputError, match="strictly increasing"):
        half_harmonic_spectrum(np.array([0.0, 0.0, 1.0]), np.zeros(3), 1.0, max_multiple=1)
    with pytest.raises(AnalysisInputError, match="non-finite"):
        period_maxima(np.arange(3.0), np.array([0, np.nan, 1]), 1.0, 0.0, 1)
    with pytest.raises(AnalysisInputError, match="freq_hz"):
        whole_periods(0.0, 1.0, 0.0)
