"""HarmonicProtocol: exact sample averages of f0 cos(wt) (Inoue eq. 5), windows, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from maglev_experiments.protocols import HarmonicProtocol, ProtocolError


def _forces(protocol: HarmonicProtocol, dt_s: float, n: int) -> np.ndarray:
    return np.array([protocol.excitation(k * dt_s, dt_s).force_n for k in range(n)])


@pytest.mark.parametrize("dt_s", [1e-3, 1.0 / 997.0, 1.0 / 5000.0])
def test_sample_value_is_the_closed_form_period_average(dt_s: float) -> None:
    f0, freq_hz = 0.98, 12.3  # Inoue Fig. 3 amplitude, Fig. 6 frequency
    protocol = HarmonicProtocol(freq_hz=freq_hz, amplitude_n=f0, duration_s=1.0)
    w = 2 * math.pi * freq_hz
    t = np.arange(int(0.9 / dt_s)) * dt_s
    expected = f0 / (w * dt_s) * (np.sin(w * (t + dt_s)) - np.sin(w * t))
    np.testing.assert_allclose(_forces(protocol, dt_s, t.size), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("dt_s", [1e-3, 1.0 / 997.0, 1.0 / 3001.0])
def test_delivered_impulse_equals_the_continuous_integral_at_any_rate(dt_s: float) -> None:
    f0, freq_hz, start_s = 1.5, 12.3, 0.1234
    protocol = HarmonicProtocol(freq_hz=freq_hz, amplitude_n=f0, duration_s=1.0, start_s=start_s)
    w = 2 * math.pi * freq_hz
    n = int(1.0 / dt_s)
    impulse = np.cumsum(_forces(protocol, dt_s, n)) * dt_s
    t_end = (np.arange(n) + 1) * dt_s
    # antiderivative of the windowed force, 0 before start_s
    expected = np.where(t_end > start_s, f0 / w * np.sin(w * (np.minimum(t_end, 1.0) - start_s)), 0.0)
    np.testing.assert_allclose(impulse, expected, rtol=0, atol=1e-13)


def test_one_whole_period_sums_to_zero() -> None:
    protocol = HarmonicProtocol(freq_hz=10.0, amplitude_n=0.98, n_periods=3)
    forces = _forces(protocol, 1e-3, 300)  # 100 samples per period
    assert abs(forces[:100].sum()) < 1e-12
    assert abs(forces.sum()) < 1e-12
    assert forces.max() > 0.97  # f0 times the sinc factor of a 1-ms hold, nearly f0


def test_zero_outside_the_window_and_no_sliver_at_the_edges() -> None:
    dt_s = 1e-3
    for start_s in (0.3, 0.7, 1.1):
        protocol = HarmonicProtocol(freq_hz=7.0, n_periods=4, start_s=start_s)
        k0 = round(start_s / dt_s)
        assert protocol.excitation((k0 - 1) * dt_s, dt_s).force_n == 0.0
        assert protocol.excitation(k0 * dt_s, dt_s).force_n > 0.9  # positive: opens the gap (eq. 5)
        assert protocol.excitation(protocol.total_duration_s + dt_s, dt_s).force_n == 0.0
    assert protocol.total_duration_s == pytest.approx(1.1 + 4 / 7.0)


def test_partial_first_sample_gets_its_part_of_the_integral() -> None:
    dt_s, start_s, f0 = 1e-3, 0.0104, 2.0
    protocol = HarmonicProtocol(freq_hz=5.0, amplitude_n=f0, duration_s=1.0, start_s=start_s)
    w = 2 * math.pi * 5.0
    value = protocol.excitation(0.010, dt_s).force_n
    assert value * dt_s == pytest.approx(f0 / w * math.sin(w * (0.011 - start_s)), rel=1e-12)


def test_current_amplitude_with_force_constant() -> None:
    by_current = HarmonicProtocol(freq_hz=18.0, amplitude_a=1.5, force_constant_n_per_a=2.0, duration_s=1.0)
    by_force = HarmonicProtocol(freq_hz=18.0, amplitude_n=3.0, duration_s=1.0)
    assert by_current.force_amplitude_n == 3.0
    assert by_current.excitation(0.01, 1e-3) == by_force.excitation(0.01, 1e-3)
    assert HarmonicProtocol(freq_hz=1.0, duration_s=1.0).force_amplitude_n == 0.98  # default: N, Inoue (10)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"freq_hz": -12.0, "duration_s": 1.0}, "freq_hz"),
        ({"freq_hz": 0.0, "duration_s": 1.0}, "freq_hz"),
        ({"freq_hz": 12.0, "duration_s": 1.0, "n_periods": 10}, "duration_s"),
        ({"freq_hz": 12.0}, "duration_s"),
        ({"freq_hz": 12.0, "n_periods": 2.5}, "n_periods"),
        ({"freq_hz": 12.0, "n_periods": 0}, "n_periods"),
        ({"freq_hz": 12.0, "duration_s": 0.5, "start_s": 0.5}, "duration_s"),
        ({"freq_hz": 12.0, "duration_s": 1.0, "amplitude_n": math.nan}, "amplitude_n"),
        ({"freq_hz": 12.0, "duration_s": 1.0, "amplitude_a": 1.0}, "force_constant_n_per_a"),
        ({"freq_hz": 12.0, "duration_s": 1.0, "force_constant_n_per_a": 2.0}, "force_constant_n_per_a"),
        ({"freq_hz": 12.0, "duration_s": 1.0, "amplitude_n": 1.0, "amplitude_a": 1.0}, "amplitude_a"),
        ({"freq_hz": 12.0, "duration_s": 1.0, "amplitude_a": 1.0, "force_constant_n_per_a": 0.0},
         "force_constant_n_per_a"),
    ],
)
def test_validation_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ProtocolError, match=f"^{field}:") as info:
        HarmonicProtocol(**kwargs)
    assert info.value.field == field
