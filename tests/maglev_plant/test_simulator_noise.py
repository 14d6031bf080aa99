"""Seeded measurement noise: the stated rms, reproducible to the bit, the truth untouched, and none at all
(the noise-free method itself) when the rms values are zero."""

from __future__ import annotations

import math

import numpy as np
import pytest

from maglev_plant import ParameterError, load_model
from maglev_plant.simulator import NOISE_BLOCK_SAMPLES, MeasurementNoise, PlantSimulator

GAP_RMS_M = 20e-6
CURRENT_RMS_A = 2e-3
N_SAMPLES = 20_000  # the sample std of N normals is within 3 % of the rms with p > 0.9999 (sd 0.5 %)


def _readings(sim: PlantSimulator, n: int, command: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gaps, currents and truth states of ``n`` samples, the command held at ``command`` (default: the
    equilibrium's)."""
    u = sim.command_eq if command is None else np.array([command])
    gaps, currents, states = [], [], []
    for _ in range(n):
        s = sim.sample()
        gaps.append(s.gap_measured_m.copy())
        currents.append(s.current_a.copy())
        states.append(s.state)
        sim.advance(u)
    return np.array(gaps)[:, 0], np.array(currents)[:, 0], np.array(states)


def _clamped_hata(noise: MeasurementNoise | None) -> PlantSimulator:
    """ball_hata clamped at 5 mm: the true gap stays constant."""
    sim = PlantSimulator(load_model("ball_hata"), 1000.0, noise=noise)
    sim.set_fixture(5.0e-3, 0.0)
    return sim


def test_the_noise_has_the_stated_rms_and_zero_mean_and_the_truth_is_untouched():
    """16-bit ADC over 20 mm: 0.31 um steps, whose rounding adds step^2/12 (0.012 % of the variance
    at 20 um rms)."""
    sim = _clamped_hata(MeasurementNoise(gap_m=GAP_RMS_M, current_a=CURRENT_RMS_A, seed=15))
    gaps, currents, states = _readings(sim, N_SAMPLES)
    true_gap, true_current = states[:, 0], states[:, 2]
    assert np.all(true_gap == 5.0e-3)  # the truth has no noise (its current settles at the DAC's voltage)
    gap_error, current_error = gaps - true_gap, currents - true_current
    assert np.std(gap_error) == pytest.approx(GAP_RMS_M, rel=0.03)
    assert np.std(current_error) == pytest.approx(CURRENT_RMS_A, rel=0.03)
    assert abs(np.mean(gap_error)) < 4 * GAP_RMS_M / math.sqrt(N_SAMPLES)
    assert abs(np.mean(current_error)) < 4 * CURRENT_RMS_A / math.sqrt(N_SAMPLES)
    step_m = 0.02 / 2**16
    assert np.allclose(np.round(gaps / step_m) * step_m, gaps, rtol=0, atol=1e-15)  # quantised with the noise
    assert abs(np.corrcoef(gap_error[:-1], gap_error[1:])[0, 1]) < 0.05  # white
    assert abs(np.corrcoef(gap_error, current_error)[0, 1]) < 0.05  # independent


def test_the_same_seed_gives_the_same_samples_to_the_bit_and_another_seed_others():
    n = NOISE_BLOCK_SAMPLES + 100  # across a block boundary
    noise = MeasurementNoise(gap_m=GAP_RMS_M, current_a=CURRENT_RMS_A, seed=7)
    first = _readings(_clamped_hata(noise), n)
    again = _readings(_clamped_hata(MeasurementNoise(gap_m=GAP_RMS_M, current_a=CURRENT_RMS_A, seed=7)), n)
    other = _readings(_clamped_hata(MeasurementNoise(gap_m=GAP_RMS_M, current_a=CURRENT_RMS_A, seed=8)), n)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not np.array_equal(first[0], other[0]) and not np.array_equal(first[1], other[1])


def test_a_samples_noise_depends_on_its_index_only():
    """A lock-step plant re-sends a stalled sample: the re-sent reading is the same; and a caller that
    reads only some samples sees at those what one reading every sample sees."""
    noise = MeasurementNoise(gap_m=GAP_RMS_M, current_a=CURRENT_RMS_A, seed=3)
    every, sparse = _clamped_hata(noise), _clamped_hata(noise)
    for k in range(2 * NOISE_BLOCK_SAMPLES + 10):
        a = every.sample()
        if k % 997 == 0:
            b, b_again = sparse.sample(), sparse.sample()
            assert a.gap_measured_m[0] == b.gap_measured_m[0] == b_again.gap_measured_m[0]
            assert a.current_a[0] == b.current_a[0] == b_again.current_a[0]
        every.advance(every.command_eq)
        sparse.advance(sparse.command_eq)


def test_only_the_gap_or_only_the_current_can_be_noisy():
    gap_only = _readings(_clamped_hata(MeasurementNoise(gap_m=GAP_RMS_M, seed=1)), 500)
    current_only = _readings(_clamped_hata(MeasurementNoise(current_a=CURRENT_RMS_A, seed=1)), 500)
    exact = _readings(_clamped_hata(None), 500)
    assert np.array_equal(gap_only[1], exact[1]) and not np.array_equal(gap_only[0], exact[0])
    assert np.array_equal(current_only[0], exact[0]) and not np.array_equal(current_only[1], exact[1])


def test_zero_noise_is_the_noise_free_method_and_gives_exactly_the_old_samples():
    """A free body under a voltage ramp, through contact and drop events: the same samples to the bit
    with no noise object, zero rms with a seed, and the kernels' own sensor applied to the state."""
    model = load_model("ball_hata")
    runs = []
    for noise in (None, MeasurementNoise(), MeasurementNoise(0.0, 0.0, seed=99)):
        sim = PlantSimulator(model, 10_000.0, noise=noise)
        assert sim.sample.__func__ is PlantSimulator._noise_free_sample  # no work per sample for noise
        samples = []
        for k in range(3000):
            s = sim.sample()
            samples.append((s.gap_measured_m.copy(), s.in_range.copy(), s.current_a.copy(), s.state))
            sim.advance(np.array([25.0 - 0.01 * k]))
        runs.append(samples)
    kern = model.kernels()
    for sample in runs[0]:
        gaps, in_range = kern.sense(sample[3], kern.params)
        assert np.array_equal(gaps, sample[0]) and np.array_equal(in_range, sample[1])
        assert sample[2][0] == sample[3][2]
    for other in runs[1:]:
        for a, b in zip(runs[0], other, strict=True):
            assert all(np.array_equal(u, v) for u, v in zip(a, b, strict=True))


@pytest.mark.parametrize(
    ("values", "field"),
    [({"gap_m": -1e-6}, "gap_m"), ({"current_a": math.nan}, "current_a"), ({"gap_m": math.inf}, "gap_m"),
     ({"seed": -1}, "seed"), ({"seed": 1.5}, "seed"), ({"seed": True}, "seed")],
)
def test_bad_noise_is_refused_naming_the_field(values, field):
    with pytest.raises(ParameterError, match=f"^{field}: ") as info:
        MeasurementNoise(**values)
    assert info.value.field == field


def test_the_plate_takes_gap_noise_on_every_sensor():
    model = load_model("plate_hasegawa")
    noise = MeasurementNoise(gap_m=5e-6, seed=2)
    noisy, exact = PlantSimulator(model, 1000.0, noise=noise).sample(), PlantSimulator(model, 1000.0).sample()
    errors = noisy.gap_measured_m - exact.gap_measured_m
    assert errors.shape == (5,) and np.all(errors != 0.0) and np.all(np.abs(errors) < 6 * 5e-6)
    assert np.array_equal(noisy.state, exact.state) and np.array_equal(noisy.current_a, exact.current_a)
